#pragma once
// The pan/tilt head's angles at the moment a frame was exposed (issue #8, item 6): the head
// task records each state it reads, and a feature's bearing uses the angles interpolated
// at the frame's capture time instead of the latest ones. A head sweeping at 2 rad/s moves
// 0.1 rad (6 degrees) in the 50 ms a frame can wait before the vision task sees it.
//
// A fixed ring of the last kCapacity samples: record() and at() allocate nothing and never
// block. at() refuses a time it would have to guess: before the oldest sample, or later
// than `max_extrapolation` past the newest (the head read has stopped, or the clocks
// disagree).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "touchline/hal/pan_tilt.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::vision {

struct HeadAngles {
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
};

enum class HeadLookup : unsigned char { ok, empty, too_old, too_new };

struct HeadAnglesAt {
  HeadLookup outcome = HeadLookup::empty;
  HeadAngles angles;  // valid when outcome == ok
};

class HeadHistory {
 public:
  static constexpr std::size_t kCapacity = 64;  // 1.3 s of a 50 Hz head task

  explicit HeadHistory(hal::Duration max_extrapolation = std::chrono::milliseconds(30))
      : max_extrapolation_(max_extrapolation) {}

  // A measured state; one older than the newest recorded is ignored (and counted).
  void record(const hal::PanTiltState& state);
  // The angles at `t`: linear between the two samples around it. For a `t` up to
  // max_extrapolation after the newest sample: the newest angles if the head had stopped,
  // else on at the speed between the last two samples (a frame is often exposed after the
  // newest read the camera task can see: the head task's data reaches a slower group at
  // its next release).
  HeadAnglesAt at(hal::Timestamp t) const;

  std::size_t size() const { return size_; }
  std::uint64_t out_of_order() const { return out_of_order_; }

 private:
  struct Sample {
    hal::Timestamp stamp;
    HeadAngles angles;
    bool moving = false;
  };
  const Sample& nth(std::size_t i) const { return ring_[(head_ + kCapacity - size_ + i) % kCapacity]; }  // 0 oldest

  hal::Duration max_extrapolation_;
  std::array<Sample, kCapacity> ring_{};
  std::size_t head_ = 0;  // where the next sample goes
  std::size_t size_ = 0;
  std::uint64_t out_of_order_ = 0;
};

}  // namespace touchline::vision
