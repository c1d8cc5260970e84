#pragma once
// How each HAL value type feeds a trace hash (executive/trace_hash.hpp). Field by
// field, never the raw bytes of a struct: padding bytes are indeterminate, and a hash
// over them would differ between two identical runs.
//
// H is any hasher for which `hash_append(h, x)` is defined for arithmetic x (found by
// argument-dependent lookup in the hasher's namespace), and which hashes a timestamp with
// `h.add_time(t)` (relative to its own epoch, so that runs started at different moments
// hash alike). So hal depends on no hasher.

#include <cstddef>

#include "touchline/hal/compass.hpp"
#include "touchline/hal/digital_io.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/hal/pan_tilt.hpp"
#include "touchline/hal/range_sensor.hpp"
#include "touchline/hal/time.hpp"
#include "touchline/hal/wheel_drive.hpp"

namespace touchline::hal {

template <class H> void hash_append(H& h, const Timestamp& t) { h.add_time(t); }

template <class H> void hash_append(H& h, const Pose2& p) {
  hash_append(h, p.x_m);
  hash_append(h, p.y_m);
  hash_append(h, p.theta_rad);
}

template <class H> void hash_append(H& h, const CompassSample& s) {
  hash_append(h, s.heading_rad);
  hash_append(h, s.variance_rad2);
  hash_append(h, s.stamp);
}

template <class H> void hash_append(H& h, const EncoderSample& s) {
  for (auto c : s.counts) hash_append(h, c);
  hash_append(h, s.stamp);
}

template <class H> void hash_append(H& h, const WheelSpeeds& s) {
  for (auto w : s.rad_s) hash_append(h, w);
}

template <class H> void hash_append(H& h, const DigitalSample& s) {
  hash_append(h, s.active);
  hash_append(h, s.stamp);
}

template <class H> void hash_append(H& h, const RangeSample& s) {
  hash_append(h, s.distance_m);
  hash_append(h, s.valid);
  hash_append(h, s.stamp);
}

template <class H> void hash_append(H& h, const PanTiltState& s) {
  hash_append(h, s.pan_rad);
  hash_append(h, s.tilt_rad);
  hash_append(h, s.commanded_pan_rad);
  hash_append(h, s.commanded_tilt_rad);
  hash_append(h, s.speed_rad_s);
  hash_append(h, s.moving);
  hash_append(h, s.stamp);
}

}  // namespace touchline::hal
