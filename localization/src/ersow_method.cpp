#include "touchline/localization/ersow_method.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace touchline::localization {

namespace {
constexpr FixMethod kMethod = FixMethod::ersow;
constexpr int kNoMatch = -1, kAmbiguous = -2;
}  // namespace

ErsowMethod::ErsowMethod(const field::Field& field, std::shared_ptr<const RadialRange> range, ErsowMethodConfig config)
    : range_(std::move(range)), config_(config) {
  if (!range_) throw std::invalid_argument("ERSOW method: no distance model");
  if (!(config.gate_m > 0.0) || !std::isfinite(config.gate_m)) {
    throw std::invalid_argument("ERSOW method: the gate must be positive");
  }
  if (!(config.pixel_std_px > 0.0) || !std::isfinite(config.pixel_std_px)) {
    throw std::invalid_argument("ERSOW method: the pixel error must be positive");
  }
  for (std::size_t i = 0; i < field.corners.size() && i <= 0xffff; ++i) {
    const auto& c = field.corners[i];
    if (c.kind != "L") continue;
    corners_.push_back({static_cast<std::uint16_t>(i), Eigen::Vector2d(c.position[0], c.position[1])});
  }
  if (corners_.size() < 2) {
    throw std::invalid_argument("ERSOW method: the field '" + field.name + "' has " + std::to_string(corners_.size()) +
                                " L corners ([[corners]] kind \"L\"); the fix needs two");
  }
  claimed_.assign(corners_.size(), 0);
}

PoseFix ErsowMethod::locate(const MethodInputs& in) {
  if (in.omni == nullptr || !in.omni->processed) return invalid_fix(kMethod, FixStatus::no_measurement, in.now);
  const vision::OmniPercepts& p = *in.omni;
  ++counters_.frames;
  counters_.corners_seen += p.corner_count;
  if (in.estimate == nullptr) return invalid_fix(kMethod, FixStatus::too_few_landmarks, p.capture_time);

  // Each seen corner on the field, by the distance model and the estimate (eqs. 1-3: its
  // radius and bearing are the stage's), and the field corners within the gate of it.
  const hal::Pose2& at = in.estimate->pose;
  const double c = std::cos(at.theta_rad), s = std::sin(at.theta_rad);
  std::array<int, vision::OmniPercepts::kMaxCorners> match{};
  std::fill(claimed_.begin(), claimed_.end(), 0);
  for (std::size_t i = 0; i < p.corner_count; ++i) {
    match[i] = kNoMatch;
    const auto& seen = p.corners[i];
    const auto d = range_->distance_m(seen.radius_px);
    if (!d) continue;
    const double x = *d * std::cos(seen.bearing_rad), y = *d * std::sin(seen.bearing_rad);
    const Eigen::Vector2d on_field(at.x_m + c * x - s * y, at.y_m + s * x + c * y);
    for (std::size_t j = 0; j < corners_.size(); ++j) {
      if ((corners_[j].position - on_field).norm() > config_.gate_m) continue;
      if (match[i] != kNoMatch) {
        match[i] = kAmbiguous;
        break;
      }
      match[i] = static_cast<int>(j);
    }
    if (match[i] >= 0) ++claimed_[static_cast<std::size_t>(match[i])];
  }
  std::array<LCornerSighting, vision::OmniPercepts::kMaxCorners> named{};
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.corner_count; ++i) {
    if (match[i] >= 0 && claimed_[static_cast<std::size_t>(match[i])] > 1) match[i] = kAmbiguous;
    if (match[i] == kNoMatch) ++counters_.corners_unmatched;
    if (match[i] == kAmbiguous) ++counters_.corners_ambiguous;
    if (match[i] < 0) continue;
    ++counters_.corners_matched;
    // The pixel back from the radius and bearing (u the robot's left, v its back: ersow.hpp).
    const auto& seen = p.corners[i];
    const auto& corner = corners_[static_cast<std::size_t>(match[i])];
    LCornerSighting& out = named[n++];
    out.u_px = seen.radius_px * std::sin(seen.bearing_rad);
    out.v_px = -seen.radius_px * std::cos(seen.bearing_rad);
    out.std_px = config_.pixel_std_px;
    out.corner_index = corner.index;
    out.corner = corner.position;
  }
  if (n < 2) return invalid_fix(kMethod, FixStatus::too_few_landmarks, p.capture_time, n);
  ++counters_.frames_with_pair;

  // Every pair; the fix with the smallest position covariance.
  PoseFix best = invalid_fix(kMethod, FixStatus::no_measurement, p.capture_time, 2);
  double best_trace = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      const PoseFix f = ersow_fix(named[a], named[b], *range_, p.capture_time, config_.fix);
      if (!f.valid()) {
        if (best.status == FixStatus::no_measurement) best = f;
        continue;
      }
      const double trace = f.estimate.cov(0, 0) + f.estimate.cov(1, 1);
      if (!best.valid() || trace < best_trace) {
        best = f;
        best_trace = trace;
      }
    }
  }
  return best;
}

}  // namespace touchline::localization
