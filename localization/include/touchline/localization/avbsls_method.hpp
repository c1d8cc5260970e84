#pragma once
// The AVBSLS paper's pipeline as the robot runs it (paper 000, sec. 3.2-3.7): on each new
// frame, the complete landmark pole nearest the camera (the largest F_H: its distance
// modes are the most accurate near), the head's pan angle at the frame's capture, and the
// robot's heading give one fix by eq 17 (avbsls.hpp).
//
// The heading: the paper takes it as known. `heading = compass` uses the compass's newest
// sample (its offset removed, its standard deviation at least compass_min_std_rad: a
// compass's bias is not in its own noise figure), which keeps the method alone;
// `heading = estimate` takes the fused filter's, which is what a robot that fuses would
// hand it.
//
// A frame whose camera turned faster than max_turn_rate_rad_s while it was exposed (the
// head's pan rate from the percepts plus the body's from the odometry) is not measured:
// an attempt that fails with feature_not_measured.

#include <array>
#include <cstddef>

#include "touchline/field/field.hpp"
#include "touchline/localization/avbsls.hpp"
#include "touchline/localization/paper_method.hpp"

namespace touchline::localization {

struct AvbslsMethodConfig {
  enum class Heading { compass, estimate };
  Heading heading = Heading::compass;
  double compass_offset_rad = 0.0;   // the compass's reading when the robot faces +x
  double compass_min_std_rad = 0.0;
  // The camera must be still (sec. 3.2: the head stops on the landmark before it is
  // measured): a frame exposed while the head panned, or the body turned, faster than this
  // is smeared sideways, and F_H with it.
  double max_turn_rate_rad_s = 0.35;  // 20 degrees a second: 0.4 degrees (2 px) in 20 ms
};

class AvbslsMethod final : public PaperMethod {
 public:
  // Throws std::invalid_argument for a field with more poles than a frame's percepts carry.
  AvbslsMethod(Avbsls avbsls, const field::Field& field, AvbslsMethodConfig config);
  PoseFix locate(const MethodInputs& in) override;
  // The fix's distance, not its pose: the pose's heading is the one the method was given
  // (the filter's own, or the compass the filter takes too), and the filter takes every
  // whole pole's bearing already. So the range from the robot's centre to the pole, its
  // bearing made uninformative (10 rad).
  void fuse(RobotLocalizer& localizer, const PoseFix& fix) override;

 private:
  Avbsls avbsls_;
  AvbslsMethodConfig config_;
  std::array<field::Point2, vision::Percepts::kMaxPoles> poles_{};
  std::size_t pole_count_ = 0;
  // The last valid fix's measurement, for fuse().
  AvbslsFix last_;
  field::Point2 last_pole_{};
};

}  // namespace touchline::localization
