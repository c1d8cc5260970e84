#include "touchline/localization/sanbot_method.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <stdexcept>
#include <string>

namespace touchline::localization {

namespace {
// "L3" or "3": the number a code's payload carries as its id; 0 when the id has none.
int numeric_id(const std::string& id) {
  std::size_t i = 0;
  while (i < id.size() && !std::isdigit(static_cast<unsigned char>(id[i]))) ++i;
  if (i == id.size()) return 0;
  return std::atoi(id.c_str() + i);
}

double image_height(const vision::QrLandmark& code) {
  const auto& c = code.corners;
  return std::hypot(c[3][0] - c[0][0], c[3][1] - c[0][1]) + std::hypot(c[2][0] - c[1][0], c[2][1] - c[1][1]);
}
}  // namespace

SanbotMethod::SanbotMethod(const field::Field& field, SanbotMethodConfig config) : config_(config) {
  if (!(config_.front.fx > 0.0)) throw std::invalid_argument("sanbot: the front camera's focal length must be positive");
  if (field.coded_landmarks.size() > known_.size()) {
    throw std::invalid_argument("sanbot: the field has " + std::to_string(field.coded_landmarks.size()) +
                                " coded landmarks; the method checks at most " + std::to_string(known_.size()));
  }
  for (const auto& c : field.coded_landmarks) {
    known_[known_count_++] = {numeric_id(c.id), {c.center[0], c.center[1]}, c.facing_rad, c.size_m};
  }
}

bool SanbotMethod::on_the_map(const vision::LandmarkPayload& payload) const {
  for (std::size_t i = 0; i < known_count_; ++i) {
    const Known& k = known_[i];
    if (k.id != payload.id) continue;
    const double offset = std::hypot(k.center[0] - payload.x_m, k.center[1] - payload.y_m);
    const double facing = std::abs(std::remainder(k.facing_rad - payload.facing_rad, 2.0 * std::numbers::pi));
    const double size = std::abs(payload.size_m - k.size_m) / k.size_m;
    if (offset <= config_.max_code_offset_m && facing <= config_.max_code_facing_error_rad &&
        size <= config_.max_code_size_error) {
      return true;
    }
  }
  return false;
}

PoseFix SanbotMethod::locate(const MethodInputs& in) {
  if (in.codes == nullptr) return {};
  const vision::FrontCodePercepts& p = *in.codes;
  if (p.count == 0) return invalid_fix(FixMethod::sanbot, FixStatus::too_few_landmarks, p.capture_time);
  // The nearest code: the tallest image.
  const vision::QrLandmark* code = &p.codes[0];
  for (std::size_t i = 1; i < p.count && i < p.codes.size(); ++i) {
    if (image_height(p.codes[i]) > image_height(*code)) code = &p.codes[i];
  }
  const vision::LandmarkPayload& payload = code->payload;
  if (known_count_ > 0 && !on_the_map(payload)) {
    ++foreign_codes_;
    return invalid_fix(FixMethod::sanbot, FixStatus::unknown_landmark, p.capture_time, 1);
  }
  // Whole-pixel corners put the viewing angle off by degrees (a pixel of edge height is 4
  // degrees at 1.5 m, and eq. (2) is no better): such a code is not measured.
  const bool edges = config_.measure == SanbotMethodConfig::Measure::edges;
  if (edges && !code->refined) return invalid_fix(FixMethod::sanbot, FixStatus::feature_not_measured, p.capture_time, 1);
  auto sighting = edges
                      ? sighting_from_edges(code->corners, config_.front, payload.size_m)
                      : sighting_from_image(code_image(code->corners, config_.front), payload.size_m);
  if (!sighting) return invalid_fix(FixMethod::sanbot, FixStatus::bad_measurement, p.capture_time, 1);
  sighting->range_std_m = config_.range_std_m;
  sighting->bearing_std_rad = config_.bearing_std_rad;
  sighting->orientation_std_rad = config_.orientation_std_rad;
  CodedLandmarkPose landmark;
  landmark.center = {payload.x_m, payload.y_m};
  landmark.facing_rad = payload.facing_rad;
  return sanbot_fix(landmark, *sighting, p.capture_time);
}

}  // namespace touchline::localization
