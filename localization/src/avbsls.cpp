#include "touchline/localization/avbsls.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <toml++/toml.h>

namespace touchline::localization {

// --- tables ---------------------------------------------------------------------------

double LookupTable1D::at(double q) const {
  if (kind == Kind::step) {
    // Band i is [x[i], x[i+1]); the outer bands extend outwards.
    const auto it = std::upper_bound(x.begin() + 1, x.end() - 1, q);
    return value[static_cast<std::size_t>(it - (x.begin() + 1))];
  }
  if (q <= x.front()) return value.front();
  if (q >= x.back()) return value.back();
  const auto it = std::upper_bound(x.begin(), x.end(), q);
  const auto i = static_cast<std::size_t>(it - x.begin()) - 1;
  const double t = (q - x[i]) / (x[i + 1] - x[i]);
  return value[i] + t * (value[i + 1] - value[i]);
}

double LookupTable1D::slope(double q) const {
  if (kind == Kind::step || x.size() < 2 || q <= x.front() || q >= x.back()) return 0.0;
  const auto it = std::upper_bound(x.begin(), x.end(), q);
  const auto i = static_cast<std::size_t>(it - x.begin()) - 1;
  return (value[i + 1] - value[i]) / (x[i + 1] - x[i]);
}

bool LookupTable1D::consistent() const {
  const std::size_t want = kind == Kind::step ? x.size() - 1 : x.size();
  if (x.empty() || (kind == Kind::step && x.size() < 2) || value.size() != want) return false;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]) || (i > 0 && !(x[i] > x[i - 1]))) return false;
  return std::all_of(value.begin(), value.end(), [](double v) { return std::isfinite(v); });
}

double SizeCalibration::apply(double f_px, double x_c_px) const {
  double subtract = 0.0;
  for (const auto& r : rules) {
    if (!(f_px >= r.f_lo && f_px < r.f_hi)) continue;
    const bool in_band = std::any_of(r.x_c.begin(), r.x_c.end(),
                                     [&](const std::array<double, 2>& b) { return x_c_px >= b[0] && x_c_px < b[1]; });
    if (in_band) {
      subtract = r.subtract;
      break;
    }
  }
  return f_px * scale.at(x_c_px) - subtract;
}

const char* to_string(AvbslsMode m) {
  switch (m) {
    case AvbslsMode::near: return "near";
    case AvbslsMode::mid: return "mid";
    case AvbslsMode::far: return "far";
  }
  return "?";
}

// --- the file -------------------------------------------------------------------------

namespace {

class TableReader {
 public:
  explicit TableReader(std::filesystem::path path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const toml::node* at, const std::string& what) const {
    const auto line = at != nullptr ? at->source().begin.line : 0;
    throw std::runtime_error(path_.string() + ":" + std::to_string(line) + ": " + what);
  }

  static std::string found(const toml::node* n) {
    if (n == nullptr) return "nothing";
    if (n->is_string()) return "the string \"" + std::string(*n->value<std::string_view>()) + "\"";
    if (n->is_boolean()) return "a boolean";
    if (n->is_table()) return "a table";
    if (n->is_array()) return "an array of " + std::to_string(n->as_array()->size());
    if (const auto v = n->value<double>()) return std::to_string(*v);
    return "another type";
  }

  double number(const toml::table& t, const char* key, const std::string& where, std::optional<double> fallback) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (fallback) return *fallback;
      fail(&t, where + ": no " + key + " (expected a number)");
    }
    const auto v = n->value<double>();
    if (!v || !std::isfinite(*v)) fail(n, where + "." + key + ": expected a finite number, found " + found(n));
    return *v;
  }

  std::vector<double> numbers(const toml::table& t, const char* key, const std::string& where) const {
    const toml::node* n = t.get(key);
    const toml::array* a = n != nullptr ? n->as_array() : nullptr;
    if (a == nullptr) fail(n != nullptr ? n : &t, where + "." + key + ": expected an array of numbers, found " + found(n));
    std::vector<double> out;
    for (const auto& e : *a) {
      const auto v = e.value<double>();
      if (!v || !std::isfinite(*v))
        fail(&e, where + "." + key + "[" + std::to_string(out.size()) + "]: expected a finite number, found " + found(&e));
      out.push_back(*v);
    }
    return out;
  }

  LookupTable1D table(const toml::table& t, const std::string& where, const char* value_key) const {
    LookupTable1D out;
    const toml::node* kind = t.get("interpolation");
    const auto k = kind != nullptr ? kind->value<std::string_view>() : std::nullopt;
    if (k == "step") {
      out.kind = LookupTable1D::Kind::step;
    } else if (k == "linear") {
      out.kind = LookupTable1D::Kind::linear;
    } else {
      fail(kind != nullptr ? kind : &t, where + ".interpolation: expected \"step\" or \"linear\", found " + found(kind));
    }
    out.x = numbers(t, "x_c", where);
    out.value = numbers(t, value_key, where);
    const std::size_t want = out.kind == LookupTable1D::Kind::step ? out.x.size() - 1 : out.x.size();
    if (out.x.empty() || (out.kind == LookupTable1D::Kind::step && out.x.size() < 2))
      fail(t.get("x_c"), where + ".x_c: expected " +
                             std::string(out.kind == LookupTable1D::Kind::step ? "at least two band edges" : "at least one point") +
                             ", found " + std::to_string(out.x.size()));
    for (std::size_t i = 1; i < out.x.size(); ++i)
      if (!(out.x[i] > out.x[i - 1]))
        fail(t.get("x_c"), where + ".x_c: expected increasing values, found " + std::to_string(out.x[i]) + " after " +
                               std::to_string(out.x[i - 1]) + " at index " + std::to_string(i));
    if (out.value.size() != want)
      fail(t.get(value_key), where + "." + value_key + ": expected " + std::to_string(want) + " values (" +
                                 (out.kind == LookupTable1D::Kind::step ? "one per band" : "one per point") + "), found " +
                                 std::to_string(out.value.size()));
    return out;
  }

  SizeCalibration calibration(const toml::table& root, const char* name) const {
    SizeCalibration out;
    const toml::node* n = root.get(name);
    if (n == nullptr) return out;  // no correction
    const toml::table* t = n->as_table();
    if (t == nullptr) fail(n, std::string("[") + name + "]: expected a table, found " + found(n));
    if (const toml::node* s = t->get("scale")) {
      const toml::table* st = s->as_table();
      if (st == nullptr) fail(s, std::string(name) + ".scale: expected a table, found " + found(s));
      out.scale = table(*st, std::string(name) + ".scale", "value");
      for (double v : out.scale.value)
        if (!(v > 0.0)) fail(st->get("value"), std::string(name) + ".scale.value: expected positive factors, found " + std::to_string(v));
    }
    if (const toml::node* r = t->get("rule")) {
      const toml::array* rules = r->as_array();
      if (rules == nullptr || !rules->is_array_of_tables())
        fail(r, std::string(name) + ".rule: expected [[" + name + ".rule]] tables, found " + found(r));
      for (std::size_t i = 0; i < rules->size(); ++i) {
        const toml::table& rt = *rules->get(i)->as_table();
        const std::string where = std::string(name) + ".rule[" + std::to_string(i) + "]";
        SizeRule rule;
        const toml::node* bands = rt.get("x_c");
        const toml::array* ba = bands != nullptr ? bands->as_array() : nullptr;
        if (ba == nullptr || ba->empty())
          fail(bands != nullptr ? bands : &rt, where + ".x_c: expected [[lo, hi], ...], found " + found(bands));
        for (const auto& b : *ba) {
          const toml::array* pair = b.as_array();
          const auto lo = pair != nullptr && pair->size() == 2 ? pair->get(0)->value<double>() : std::nullopt;
          const auto hi = pair != nullptr && pair->size() == 2 ? pair->get(1)->value<double>() : std::nullopt;
          if (!lo || !hi || !(*hi > *lo))
            fail(&b, where + ".x_c: expected a range [lo, hi] with lo < hi, found " + found(&b));
          rule.x_c.push_back({*lo, *hi});
        }
        const auto f = numbers(rt, "f", where);
        if (f.size() != 2 || !(f[1] > f[0]))
          fail(rt.get("f"), where + ".f: expected a range [lo, hi] with lo < hi, found " + found(rt.get("f")));
        rule.f_lo = f[0];
        rule.f_hi = f[1];
        rule.subtract = number(rt, "subtract", where, std::nullopt);
        out.rules.push_back(std::move(rule));
      }
    }
    return out;
  }

 private:
  std::filesystem::path path_;
};

toml::table parse_table_file(const std::filesystem::path& path) {
  try {
    return toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(path.string() + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " +
                             std::string(e.description()));
  }
}

}  // namespace

AvbslsTables load_avbsls_tables(const std::filesystem::path& path) {
  const toml::table root = parse_table_file(path);
  const TableReader r(path);
  AvbslsTables out;
  if (const toml::node* m = root.get("modes")) {
    const toml::table* mt = m->as_table();
    if (mt == nullptr) r.fail(m, "[modes]: expected a table, found " + TableReader::found(m));
    out.near_max_cm = r.number(*mt, "near_max_cm", "modes", 190.0);
    out.mid_max_cm = r.number(*mt, "mid_max_cm", "modes", 400.0);
    if (!(out.near_max_cm > 0.0 && out.mid_max_cm > out.near_max_cm))
      r.fail(mt, "[modes]: expected 0 < near_max_cm < mid_max_cm, found " + std::to_string(out.near_max_cm) + " and " +
                     std::to_string(out.mid_max_cm));
  }
  const toml::node* pan = root.get("pan_offset");
  const toml::table* pt = pan != nullptr ? pan->as_table() : nullptr;
  if (pt == nullptr)
    r.fail(pan != nullptr ? pan : &root, "[pan_offset]: expected the table of eq 20, found " + TableReader::found(pan));
  out.pan_offset_deg = r.table(*pt, "pan_offset", "offset_deg");
  out.pan_offset_std_deg = r.number(*pt, "std_deg", "pan_offset", 0.0);
  if (!(out.pan_offset_std_deg >= 0.0))
    r.fail(pt->get("std_deg"), "pan_offset.std_deg: expected a standard deviation >= 0, found " +
                                   std::to_string(out.pan_offset_std_deg));
  out.f_h = r.calibration(root, "f_h");
  out.f_v = r.calibration(root, "f_v");
  return out;
}

AvbslsCamera load_avbsls_camera(const std::filesystem::path& path, IbdmsLines lines, double forward_m) {
  const toml::table root = parse_table_file(path);
  const TableReader r(path);
  const toml::node* n = root.get("ibdms");
  const toml::table* t = n != nullptr ? n->as_table() : nullptr;
  if (t == nullptr) r.fail(n != nullptr ? n : &root, "[ibdms]: expected the camera's IBDMS table, found " + TableReader::found(n));
  const auto frame = r.numbers(*t, "frame", "ibdms");
  if (frame.size() != 2 || !(frame[0] > 0.0) || !(frame[1] > 0.0))
    r.fail(t->get("frame"), "ibdms.frame: expected [width, height] in pixels, both positive");
  const double width_cm = r.number(*t, "width_cm", "ibdms", std::nullopt);
  const double height_cm = r.number(*t, "height_cm", "ibdms", std::nullopt);
  if (!(width_cm > 0.0) || !(height_cm > 0.0))
    r.fail(t, "[ibdms]: expected width_cm and height_cm > 0, found " + std::to_string(width_cm) + " and " +
                  std::to_string(height_cm));
  const bool fit = lines == IbdmsLines::least_squares;
  const auto axis = [&](const char* cot_key, const char* d_op_key, double frame_px, double object_cm) {
    vision::IbdmsAxis a;
    a.cot_half_angle = r.number(*t, cot_key, "ibdms", std::nullopt);
    a.d_op_cm = r.number(*t, d_op_key, "ibdms", std::nullopt);
    if (!(a.cot_half_angle > 0.0)) r.fail(t->get(cot_key), std::string("ibdms.") + cot_key + ": expected cot(theta / 2) > 0");
    a.angle_rad = 2.0 * std::atan(1.0 / a.cot_half_angle);
    a.frame_px = frame_px;
    a.object_cm = object_cm;
    return a;
  };
  AvbslsCamera c;
  c.horizontal = axis(fit ? "fit_cot_half_theta_h" : "cot_half_theta_h", fit ? "fit_d_op_h_cm" : "d_op_cm", frame[0], width_cm);
  c.vertical = axis(fit ? "fit_cot_half_theta_v" : "cot_half_theta_v", fit ? "fit_d_op_v_cm" : "d_op_cm", frame[1], height_cm);
  c.forward_m = forward_m;
  return c;
}

std::optional<AvbslsInput> avbsls_input(const vision::PoleObservation& pole, double pan_rad, field::Point2 landmark,
                                        double heading_rad, double heading_std_rad) {
  if (!pole.found || !pole.f_h_measured) return std::nullopt;
  AvbslsInput in;
  in.f_h_px = pole.f_h;
  in.f_v_measured = pole.f_v_measured;
  in.f_v_px = pole.f_v_measured ? pole.f_v : 0.0;
  in.x_c_px = pole.complete ? pole.centre.x : 0.5 * (pole.box_u0 + pole.box_u1);
  in.pan_rad = pan_rad;
  in.landmark = landmark;
  in.heading_rad = heading_rad;
  in.heading_std_rad = heading_std_rad;
  return in;
}

// --- the fix --------------------------------------------------------------------------

Avbsls::Avbsls(AvbslsTables tables, AvbslsCamera camera, AvbslsNoise noise)
    : tables_(std::move(tables)), camera_(camera), noise_(noise) {
  for (const auto* axis : {&camera_.horizontal, &camera_.vertical})
    if (!(axis->cot_half_angle > 0.0 && axis->frame_px > 0.0 && axis->object_cm > 0.0))
      throw std::invalid_argument("Avbsls: an IBDMS axis is not calibrated (expected cot(theta/2), F_max and D_S > 0)");
  if (!(noise_.length_px > 0.0 && noise_.x_c_px > 0.0 && noise_.pan_rad > 0.0))
    throw std::invalid_argument("Avbsls: expected positive noise for the lengths, X_C and the pan angle");
  if (!tables_.pan_offset_deg.consistent())
    throw std::invalid_argument("Avbsls: the pan-offset table (eq 20) is empty or inconsistent");
  if (!tables_.f_h.scale.consistent() || !tables_.f_v.scale.consistent())
    throw std::invalid_argument("Avbsls: an F_H or F_V scale table (eqs 18, 19) is inconsistent");
  if (!(tables_.near_max_cm > 0.0 && tables_.mid_max_cm > tables_.near_max_cm) || !(tables_.pan_offset_std_deg >= 0.0))
    throw std::invalid_argument("Avbsls: expected 0 < near_max_cm < mid_max_cm and pan_offset_std_deg >= 0");
}

AvbslsFix Avbsls::locate(const AvbslsInput& in) const {
  AvbslsFix fix;
  const bool finite = std::isfinite(in.f_h_px) && std::isfinite(in.x_c_px) && std::isfinite(in.pan_rad) &&
                      std::isfinite(in.heading_rad) && std::isfinite(in.heading_std_rad) &&
                      std::isfinite(in.landmark[0]) && std::isfinite(in.landmark[1]);
  if (!finite || !(in.f_h_px > 0.0) || !(in.heading_std_rad >= 0.0)) {
    fix.reason = "no F_H, or an input not finite, or a negative heading sigma";
    fix.status = FixStatus::bad_measurement;
    return fix;
  }
  // Sec. 3.3 / 4.3: the first estimate from the uncalibrated F_H picks the mode.
  fix.first_estimate_cm = camera_.horizontal.distance_cm(in.f_h_px, camera_.horizontal.d_op_cm);
  const bool near = fix.first_estimate_cm <= tables_.near_max_cm;
  fix.mode = near ? AvbslsMode::near : AvbslsMode::mid;
  if (!near && !(in.f_v_measured && in.f_v_px > 0.0 && std::isfinite(in.f_v_px))) {
    fix.reason = "mid range but F_V not measured";
    fix.status = FixStatus::feature_not_measured;
    return fix;
  }
  // Eqs 18, 19: the length brought to its value at the frame's centre; then eqs 8-11.
  const SizeCalibration& cal = near ? tables_.f_h : tables_.f_v;
  const vision::IbdmsAxis& axis = near ? camera_.horizontal : camera_.vertical;
  const double f_raw = near ? in.f_h_px : in.f_v_px;
  const double f = cal.apply(f_raw, in.x_c_px);
  if (!(f > 0.0)) {
    fix.reason = "calibrated length not positive";
    fix.status = FixStatus::outside_range_model;
    return fix;
  }
  fix.distance_cm = axis.distance_cm(f, axis.d_op_cm);
  // D_K + D_OP = F_max D_S cot(theta/2) / (2 F'), so dD_K/dF' = -(D_K + D_OP) / F'.
  double dd_df_cal = -(fix.distance_cm + axis.d_op_cm) / f;  // cm per px
  if (const auto& bpn = near ? bpns_.near : bpns_.mid) {
    const auto g = bpn->gradient(f, fix.distance_cm);  // sec. 3.6: inputs F and the approximate D_K
    dd_df_cal = g[0] + g[1] * dd_df_cal;
    fix.distance_cm = bpn->refine(f, fix.distance_cm);
  }
  if (!near && fix.distance_cm > tables_.mid_max_cm) {
    fix.mode = AvbslsMode::far;
    fix.reason = "far mode (beyond mid_max_cm): no fix";
    fix.status = FixStatus::outside_range_model;
    return fix;
  }
  if (!(fix.distance_cm > 0.0)) {
    fix.reason = "distance not positive";
    fix.status = FixStatus::outside_range_model;
    return fix;
  }
  // Eq 20 / Table 1: alpha' = alpha + offset(X_C), both right positive in the paper; left
  // positive here, so the offset is subtracted.
  fix.bearing_rad = hal::wrap_angle(in.pan_rad - hal::deg_to_rad(tables_.pan_offset_deg.at(in.x_c_px)));

  // Eq 17, x' = x + r cos(beta), y' = y - r sin(beta), -90 <= beta <= 90: the robot is r
  // from the landmark (x, y) at the angle beta. The figure that defines beta (Fig. 17) did
  // not survive extraction; from the geometry, beta is the direction from the landmark back
  // to the camera, measured clockwise (hence -sin), limited to +-90 degrees because the
  // paper only localizes on one half of the field. Rebuilt here for any direction, anticlockwise:
  // the pole lies at phi = heading + alpha' from the camera, so the camera is at
  //   c = L - r (cos phi, sin phi)   (beta = phi + 180 degrees, anticlockwise)
  // and the robot's centre forward_m behind the camera along the heading.
  const double r = fix.distance_cm / 100.0;
  const double phi = in.heading_rad + fix.bearing_rad;
  const double cp = std::cos(phi), sp = std::sin(phi);
  const double ch = std::cos(in.heading_rad), sh = std::sin(in.heading_rad);
  fix.estimate.pose = {in.landmark[0] - r * cp - camera_.forward_m * ch, in.landmark[1] - r * sp - camera_.forward_m * sh,
                       hal::wrap_angle(in.heading_rad)};

  // Covariance by J diag(sigma^2) J^T over u = (F, X_C, alpha, heading).
  const double dr_df_cal = dd_df_cal / 100.0;  // m per px
  const double dr_df = dr_df_cal * cal.d_df(in.x_c_px);
  const double dr_dxc = dr_df_cal * cal.d_dxc(f_raw, in.x_c_px);
  const double dphi_dxc = -hal::deg_to_rad(tables_.pan_offset_deg.slope(in.x_c_px));
  // Rows x, y, theta; columns F, X_C, alpha, heading.
  const double j[3][4] = {
      {-cp * dr_df, -cp * dr_dxc + r * sp * dphi_dxc, r * sp, r * sp + camera_.forward_m * sh},
      {-sp * dr_df, -sp * dr_dxc - r * cp * dphi_dxc, -r * cp, -r * cp - camera_.forward_m * ch},
      {0.0, 0.0, 0.0, 1.0},
  };
  fix.distance_std_m = std::hypot(dr_df * noise_.length_px, dr_dxc * noise_.x_c_px);
  // The pan-offset table's own error enters the bearing like the pan angle's (d phi / d offset = -1).
  const double table_std = hal::deg_to_rad(tables_.pan_offset_std_deg);
  const double var[4] = {noise_.length_px * noise_.length_px, noise_.x_c_px * noise_.x_c_px,
                         noise_.pan_rad * noise_.pan_rad + table_std * table_std,
                         in.heading_std_rad * in.heading_std_rad};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += j[a][k] * var[k] * j[b][k];
      fix.estimate.covariance[static_cast<std::size_t>(a * 3 + b)] = s;
    }
  fix.valid = true;
  fix.status = FixStatus::ok;
  return fix;
}

PoseFix AvbslsFix::pose_fix(hal::Timestamp stamp) const {
  if (!valid) return invalid_fix(FixMethod::avbsls, status, stamp, 1);
  PoseFix f;
  f.estimate = estimate;
  f.method = FixMethod::avbsls;
  f.status = FixStatus::ok;
  f.landmarks = 1;
  f.stamp = stamp;
  return f;
}

double grid_block_accuracy(const field::Field& field, std::span<const hal::Pose2> estimates,
                           std::span<const hal::Pose2> truths) {
  if (!field.grid) throw std::invalid_argument("grid_block_accuracy: field " + field.name + " has no [grid]");
  if (estimates.size() != truths.size())
    throw std::invalid_argument("grid_block_accuracy: " + std::to_string(estimates.size()) + " estimates but " +
                                std::to_string(truths.size()) + " truths");
  if (estimates.empty()) return 0.0;
  std::size_t right = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const auto e = field::grid_block(field, estimates[i].x_m, estimates[i].y_m);
    const auto t = field::grid_block(field, truths[i].x_m, truths[i].y_m);
    if (e && t && *e == *t) ++right;
  }
  return static_cast<double>(right) / static_cast<double>(estimates.size());
}

}  // namespace touchline::localization
