#pragma once
// A paper's own localization method, run by the robot's localization task beside the fusing
// filter (board key [localization] compare): each cycle it is given the newest inputs and
// makes at most one fix from them. Its fixes are scored against the truth as the method's
// own (the summary's localization.methods.<name>), and, with [localization] fuse, the
// filter takes them too, as a pose measurement at their capture time.
//
// A method keeps what it needs between cycles (the newest compass sample, the frame it
// last used) itself. locate() runs in the control loop: it must not allocate or block.

#include "touchline/hal/compass.hpp"
#include "touchline/hal/time.hpp"
#include <optional>

#include "touchline/hal/geometry.hpp"
#include "touchline/localization/odometry_steps.hpp"
#include "touchline/localization/pose_estimate.hpp"
#include "touchline/localization/pose_fix.hpp"
#include "touchline/localization/robot_localizer.hpp"
#include "touchline/vision/frame_pipeline.hpp"
#include "touchline/vision/omni_l_corners.hpp"
#include "touchline/vision/qr_landmark.hpp"

namespace touchline::localization {

struct MethodInputs {
  hal::Timestamp now{};                         // the localization task's release
  const vision::Percepts* percepts = nullptr;   // the head camera's, when a new frame came this cycle
  const hal::CompassSample* compass = nullptr;  // the newest sample, when the board has a compass task
  const PoseEstimate* estimate = nullptr;       // the fused filter's, before this cycle's fixes
  hal::Timestamp estimate_stamp{};              // ... at the time of its newest odometry step
  const OdometrySteps* odometry = nullptr;      // the odometry task's newest steps
  const vision::OmniPercepts* omni = nullptr;   // the omni camera's L corners, when a new frame came this cycle
  const vision::FrontCodePercepts* codes = nullptr;  // the front camera's codes, when it read a frame this cycle
};

// A heading known at `known_at` moved to `t` by the odometry's turn between the two: the
// estimate's or a compass sample's heading at a frame's capture time. nullopt when the
// steps do not reach back to both instants.
inline std::optional<double> heading_moved(const OdometrySteps& odometry, double heading, hal::Timestamp known_at,
                                           hal::Timestamp t) {
  const auto from = odometry.heading_at(known_at);
  const auto to = odometry.heading_at(t);
  if (!from || !to) return std::nullopt;
  return hal::wrap_angle(heading + hal::wrap_angle(*to - *from));
}

class PaperMethod {
 public:
  virtual ~PaperMethod() = default;
  // One attempt from this cycle's new inputs. Status no_measurement: nothing new to work on
  // (not counted); any other status is an attempt, and an ok one a fix.
  virtual PoseFix locate(const MethodInputs& in) = 0;
  // With [localization] fuse, what the filter takes from a valid fix locate() just made:
  // the fix itself, unless the method knows better (a fix made with the filter's own
  // heading must not be given back to it as a heading).
  virtual void fuse(RobotLocalizer& localizer, const PoseFix& fix) { localizer.add_fix(fix); }
};

}  // namespace touchline::localization
