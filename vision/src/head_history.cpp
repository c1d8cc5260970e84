#include "touchline/vision/head_history.hpp"

namespace touchline::vision {

void HeadHistory::record(const hal::PanTiltState& state) {
  if (size_ > 0 && state.stamp <= nth(size_ - 1).stamp) {
    ++out_of_order_;
    return;
  }
  ring_[head_] = {state.stamp, {state.pan_rad, state.tilt_rad}, state.moving};
  head_ = (head_ + 1) % kCapacity;
  if (size_ < kCapacity) ++size_;
}

HeadAnglesAt HeadHistory::at(hal::Timestamp t) const {
  if (size_ == 0) return {HeadLookup::empty, {}};
  if (t < nth(0).stamp) return {HeadLookup::too_old, {}};
  const Sample& newest = nth(size_ - 1);
  if (t >= newest.stamp) {
    if (t - newest.stamp > max_extrapolation_) return {HeadLookup::too_new, {}};
    if (!newest.moving || size_ < 2) return {HeadLookup::ok, newest.angles};
    // Still moving at the newest read: on at the speed of the last two reads (a head
    // slewing to its goal moves at a constant speed; it stops at the goal, and says so).
    const Sample& before = nth(size_ - 2);
    const double f = static_cast<double>((t - newest.stamp).count()) /
                     static_cast<double>((newest.stamp - before.stamp).count());
    return {HeadLookup::ok,
            {newest.angles.pan_rad + f * (newest.angles.pan_rad - before.angles.pan_rad),
             newest.angles.tilt_rad + f * (newest.angles.tilt_rad - before.angles.tilt_rad)}};
  }
  // Binary search for the last sample at or before t (the ring is in time order).
  std::size_t lo = 0, hi = size_ - 1;  // nth(lo).stamp <= t < nth(hi).stamp
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (nth(mid).stamp <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const Sample& a = nth(lo);
  const Sample& b = nth(hi);
  const double f = static_cast<double>((t - a.stamp).count()) / static_cast<double>((b.stamp - a.stamp).count());
  return {HeadLookup::ok,
          {a.angles.pan_rad + f * (b.angles.pan_rad - a.angles.pan_rad),
           a.angles.tilt_rad + f * (b.angles.tilt_rad - a.angles.tilt_rad)}};
}

}  // namespace touchline::vision
