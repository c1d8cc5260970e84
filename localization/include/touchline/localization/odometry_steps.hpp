#pragma once
// Odometry in steps of a fixed length, for the fusing filter.
//
// The odometry task integrates the encoders at the fast rate (200 Hz); the localization
// task runs ten or twenty times slower, and its filter keeps a history of
// FusingFilter::kHistory steps to apply late measurements at their capture time. One
// filter step per encoder sample would make that history 160 ms long, shorter than a
// camera frame's way from exposure to the filter. So the odometry task composes its
// increments into steps of `length` (20 ms by default: the history then spans 640 ms, and
// a measurement is applied at most one step away from its capture time), and publishes
// the last kCapacity of them; the localization task predicts with every step it has not
// yet seen.
//
// compose() is exact: predicting with compose(a, b) gives the state and, to first order,
// the covariance of predicting with a and then b (tests/unit/odometry_steps_test.cpp).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "touchline/hal/geometry.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/localization/odometry_increment.hpp"

namespace touchline::localization {

// `a` followed by `b`, as one increment stamped with b's end. Both follow the mid-step
// convention of OdometryIncrement; their noises are independent.
OdometryIncrement compose(const OdometryIncrement& a, const OdometryIncrement& b);

struct OdometryStep {
  std::uint64_t sequence = 0;  // 1 for the first step closed, then one more per step
  hal::Timestamp begin;        // the step covers (begin, increment.stamp]
  OdometryIncrement increment;
  hal::Pose2 odometry_pose;    // dead reckoning's pose at the step's end (for the correction)
};

class OdometrySteps {
 public:
  static constexpr std::size_t kCapacity = 16;

  // Throws std::invalid_argument for a length that is not positive.
  explicit OdometrySteps(hal::Duration length = std::chrono::milliseconds(20));

  // Adds the increment that ends at increment.stamp, where dead reckoning reached
  // `pose_after`. The first call only sets where the first step begins (an odometry's
  // first increment is its latch: no motion). Closes the open step once it spans
  // `length`; returns true when it did. An increment not later than the one before is
  // ignored and counted.
  bool add(const OdometryIncrement& increment, const hal::Pose2& pose_after = {});

  // The closed steps held, oldest first: at most kCapacity.
  std::size_t size() const { return size_; }
  const OdometryStep& operator[](std::size_t i) const { return ring_[(next_ + kCapacity - size_ + i) % kCapacity]; }
  // The newest closed step's sequence (0 before the first).
  std::uint64_t closed() const { return closed_; }
  std::uint64_t out_of_order() const { return out_of_order_; }
  // Dead reckoning's heading at `t`, interpolated between the held steps' ends; up to one
  // step length past the newest end, that end's. nullopt before the oldest end or further
  // past the newest. (A late measurement's heading: the turn since its capture is the
  // odometry's, which over a fraction of a second the wheels know well.)
  std::optional<double> heading_at(hal::Timestamp t) const;
  hal::Duration length() const { return length_; }

 private:
  hal::Duration length_;
  std::array<OdometryStep, kCapacity> ring_{};
  std::size_t next_ = 0;  // where the next closed step goes
  std::size_t size_ = 0;
  std::uint64_t closed_ = 0;
  std::uint64_t out_of_order_ = 0;
  bool started_ = false;
  hal::Timestamp last_stamp_;
  hal::Timestamp open_begin_;
  OdometryIncrement open_;  // the composition since open_begin_
  bool open_empty_ = true;
};

}  // namespace touchline::localization
