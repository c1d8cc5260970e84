// The radial distance fits as TOML: written by `touchline calibrate omni --out`, read by a
// board's ERSOW method ([localization] ersow_range_file).

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <toml++/toml.h>

#include "touchline/vision/radial_distance_fit.hpp"

namespace touchline::vision {

namespace {

void write_curve_keys(std::ostream& out, const RadialCurve& c) {
  out << "formula = \"" << c.describe() << "\"\nheldout_rmse_m = " << c.heldout_rmse_m
      << "\nmin_radius_px = " << c.min_radius_px << "\nmax_radius_px = " << c.max_radius_px;
}

}  // namespace

std::string radial_fit_toml(const RadialDistanceFit& fit, const std::string& header) {
  std::ostringstream out;
  out.precision(17);  // read back to the same double
  out << "# " << header << "\n";
  for (const auto& c : fit.curves()) {
    out << "# " << radial_form_name(c.form) << ": held-out RMSE " << c.heldout_rmse_m << " m\n";
  }
  const auto& best = fit.best();
  out << "[omni_range]\nform = \"" << radial_form_name(best.form) << "\"\n";
  write_curve_keys(out, best);
  out << '\n';
  // The chosen form's coefficients in its own terms, as the file has always had them.
  switch (best.form) {
    case RadialForm::linear:
    case RadialForm::polynomial:
      out << "degree = " << best.degree << "\nx_mid_px = " << best.x_mid_px << "\nx_half_px = " << best.x_half_px
          << "\ncoefficients = [";  // of x^0, x^1, ...
      for (int k = 0; k <= best.degree; ++k) out << (k ? ", " : "") << best.c[static_cast<std::size_t>(k)];
      out << "]\n";
      break;
    case RadialForm::exponential:
      out << "x_mid_px = " << best.x_mid_px << "\nx_half_px = " << best.x_half_px << "\na = " << best.c[0]
          << "\nb = " << best.c[1] << "\nc = " << best.c[2] << '\n';
      break;
    case RadialForm::model_height:
    case RadialForm::model_height_scale:
      out << "viewpoint_height_m = " << best.c[0] << "\nradial_scale = " << best.c[1] << '\n';
      break;
  }
  // Every form, the same keys for each: coefficients in c's order (RadialCurve::c).
  for (const auto& c : fit.curves()) {
    out << "\n[omni_range." << radial_form_name(c.form) << "]\n";
    write_curve_keys(out, c);
    out << "\ndegree = " << c.degree << "\nx_mid_px = " << c.x_mid_px << "\nx_half_px = " << c.x_half_px
        << "\ncoefficients = [";
    for (int k = 0; k < c.parameters(); ++k) out << (k ? ", " : "") << c.c[static_cast<std::size_t>(k)];
    out << "]\n";
  }
  return out.str();
}

RadialCurve read_radial_curve(const std::filesystem::path& path, std::string_view form,
                              std::shared_ptr<const OmniGroundModel> nominal_mirror) {
  toml::table root;
  try {
    root = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(path.string() + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " +
                             std::string(e.description()));
  }
  const auto line_of = [&](const toml::node* n) { return n ? static_cast<int>(n->source().begin.line) : 1; };
  const auto fail = [&](const toml::node* n, const std::string& what) {
    return std::runtime_error(path.string() + ":" + std::to_string(line_of(n)) + ": " + what);
  };
  const toml::table* range = root["omni_range"].as_table();
  if (range == nullptr) throw fail(nullptr, "no [omni_range] table (expected what `touchline calibrate omni --out` writes)");
  std::string name(form);
  if (name == "best") {
    const auto best = range->get("form") ? range->get("form")->value<std::string>() : std::nullopt;
    if (!best) throw fail(range, "[omni_range] has no form (a string naming the chosen fit)");
    name = *best;
  }
  std::optional<RadialForm> kind;
  for (const RadialForm f : {RadialForm::linear, RadialForm::polynomial, RadialForm::exponential,
                             RadialForm::model_height, RadialForm::model_height_scale}) {
    if (radial_form_name(f) == name) kind = f;
  }
  if (!kind) {
    throw fail(range, "'" + name + "' is no fit's form: expected linear, polynomial, exponential, model_height, "
                      "model_height_scale or best");
  }
  const toml::table* t = range->get_as<toml::table>(name);
  if (t == nullptr) {
    throw fail(range, "no [omni_range." + name + "] table: the file was written before every form was kept, or the "
                      "fit skipped that form (write it again with `touchline calibrate omni --out`)");
  }
  const auto number = [&](const char* key) {
    const toml::node* n = t->get(key);
    const auto v = n ? n->value<double>() : std::nullopt;
    if (!v || !std::isfinite(*v)) {
      throw fail(n ? n : t, "[omni_range." + name + "] " + key + ": expected a finite number");
    }
    return *v;
  };
  RadialCurve c;
  c.form = *kind;
  c.degree = static_cast<int>(number("degree"));
  c.x_mid_px = number("x_mid_px");
  c.x_half_px = number("x_half_px");
  c.min_radius_px = number("min_radius_px");
  c.max_radius_px = number("max_radius_px");
  c.heldout_rmse_m = number("heldout_rmse_m");
  if (!(c.x_half_px > 0.0) || !(c.max_radius_px > c.min_radius_px) || c.degree < 1 || c.degree > 7) {
    throw fail(t, "[omni_range." + name + "]: expected x_half_px > 0, max_radius_px > min_radius_px and degree 1 to 7");
  }
  const toml::array* coefficients = t->get_as<toml::array>("coefficients");
  if (coefficients == nullptr || static_cast<int>(coefficients->size()) != c.parameters()) {
    throw fail(coefficients ? static_cast<const toml::node*>(coefficients) : t,
               "[omni_range." + name + "] coefficients: expected an array of " + std::to_string(c.parameters()) +
                   " numbers");
  }
  for (std::size_t k = 0; k < coefficients->size(); ++k) {
    const auto v = (*coefficients)[k].value<double>();
    if (!v || !std::isfinite(*v)) throw fail(coefficients, "[omni_range." + name + "] coefficients: not a finite number");
    c.c[k] = *v;
  }
  if (c.form == RadialForm::model_height || c.form == RadialForm::model_height_scale) {
    if (!nominal_mirror) throw fail(t, "the " + name + " fit needs the nominal mirror it was fitted with");
    c.mirror = std::move(nominal_mirror);
    if (c.form == RadialForm::model_height) c.c[1] = 1.0;  // no scale
  }
  return c;
}

}  // namespace touchline::vision
