#pragma once
// The omnidirectional camera's distance function fitted to calibration samples: pixel
// radii of floor features at measured distances, what a team has on a real robot whose
// mirror parameters it does not know. Five forms, each scored by its held-out error (the
// samples at each measured distance predicted by the form fitted to the other distances':
// leave-one-distance-out, which is leave-one-out when every sample has its own distance),
// the best chosen by that held-out RMSE:
//
//   linear              d = a + b r                      the ERSOW paper's eq. (3)
//   polynomial          d = sum_k c_k x^k                degree 2..max chosen by held-out RMSE
//   exponential         d = a exp(b x) + c               the "ab-exponential" regression the
//                                                        paper's conclusion suggests, with an offset
//   model_height        d = h tan(theta(r))              a nominal mirror model (OmniGroundModel),
//                                                        the viewpoint's height h fitted
//   model_height_scale  d = h tan(theta(s r))            and the image's radial scale s (a crop,
//                                                        zoom or focal length other than nominal)
//
// x is the radius normalised over the samples' span to [-1, 1] (for the polynomial's
// conditioning and so that b is dimensionless). The model forms need a nominal mirror; the
// others need nothing but the samples. The degree's selection and the best form's use the
// same held-out errors that are reported, so the chosen form's error is slightly optimistic;
// with one form per family and a handful of degrees the bias is small.
//
// Fitting allocates and runs at set-up. A fitted curve's distance_m() does not allocate.

#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "touchline/vision/omni_ground_model.hpp"

namespace touchline::vision {

struct RadialSample {
  double radius_px = 0.0;   // from the image centre
  double distance_m = 0.0;  // measured on the floor, from the point below the viewpoint
};

enum class RadialForm : unsigned char { linear, polynomial, exponential, model_height, model_height_scale };
std::string_view radial_form_name(RadialForm form);

class RadialCurve {
 public:
  RadialForm form = RadialForm::linear;
  int degree = 1;                 // the polynomial's (1 for the linear form)
  std::array<double, 8> c{};      // the coefficients, per form (see describe())
  double x_mid_px = 0.0;          // x = (r - x_mid_px) / x_half_px
  double x_half_px = 1.0;
  double min_radius_px = 0.0;     // where distance_m() answers: the samples' span for the
  double max_radius_px = 0.0;     // empirical forms, the nominal ring (scaled) for the model's
  std::shared_ptr<const OmniGroundModel> mirror;  // the model forms' nominal mirror

  double fit_rmse_m = 0.0;        // over the samples it was fitted to
  double heldout_rmse_m = 0.0;    // leave-one-distance-out
  double heldout_max_m = 0.0;

  int parameters() const;
  // The distance at a radius; nullopt outside [min_radius_px, max_radius_px] (an empirical
  // form extrapolated is a guess) or where the model's ray misses the floor.
  std::optional<double> distance_m(double radius_px) const;
  // The same formula without the range check (the held-out scoring predicts one sample
  // past the others' span); nullopt only where the formula has no value.
  std::optional<double> formula_m(double radius_px) const;
  std::string describe() const;   // the formula with its numbers
};

struct RadialFitConfig {
  int max_polynomial_degree = 5;
  // Measurement noise allowed against monotony: a farther sample may be seen this much
  // nearer the centre than a nearer one (two bearings of one station, noise in the radius).
  double radius_tolerance_px = 2.0;
  double max_radial_scale = 1.3;  // model_height_scale searches s in [1 / this, this]
};

class RadialDistanceFit {
 public:
  // Throws std::invalid_argument naming the sample for a radius or distance that is not
  // positive and finite, or for data that run backwards (a farther sample seen more than
  // radius_tolerance_px nearer the centre than a nearer one, naming both); and for fewer
  // than 4 distinct distances or all samples at one radius. A form that needs more
  // distances than there are is skipped, with the reason. `nominal_mirror` may be null:
  // then the model forms are skipped.
  static RadialDistanceFit fit(std::span<const RadialSample> samples, const RadialFitConfig& config = {},
                               std::shared_ptr<const OmniGroundModel> nominal_mirror = nullptr);

  const std::vector<RadialCurve>& curves() const { return curves_; }  // each form fitted, in enum order
  const std::vector<std::string>& skipped() const { return skipped_; } // each form that was not, and why
  const RadialCurve& best() const { return curves_[best_]; }            // lowest held-out RMSE
  const RadialCurve* curve(RadialForm form) const;                     // null where skipped

  static constexpr std::size_t kMinDistances = 4;

 private:
  std::vector<RadialCurve> curves_;
  std::vector<std::string> skipped_;
  std::size_t best_ = 0;
};

// A fit as TOML (what `touchline calibrate omni --out` writes): [omni_range] with the chosen
// form, its formula, held-out RMSE and radius range (and its coefficients, as before), then
// a table [omni_range.<form>] per fitted form with form-independent keys (degree, x_mid_px,
// x_half_px, coefficients, min_radius_px, max_radius_px, heldout_rmse_m), so that a board can
// run the paper's line and a better fit from one calibration. `header` is a comment line.
std::string radial_fit_toml(const RadialDistanceFit& fit, const std::string& header);

// One curve of such a file: `form` is a form's name or "best" (the [omni_range] table's
// form). The model forms need the nominal mirror they were fitted with. Throws
// std::runtime_error naming the file, the line and what was expected (no such form, a key
// missing or of the wrong type, a model form without a mirror).
RadialCurve read_radial_curve(const std::filesystem::path& path, std::string_view form,
                              std::shared_ptr<const OmniGroundModel> nominal_mirror = nullptr);

// Samples from a CSV file: a header line `radius_px,distance_m`, then one sample per line;
// # starts a comment, blank lines are skipped. Throws std::runtime_error naming the file,
// the line and what was expected.
std::vector<RadialSample> read_radial_samples(const std::filesystem::path& path);

}  // namespace touchline::vision
