#pragma once
// The fields of each call's args and result (docs/log-format.md, "Payloads"), written by
// the recording devices and read back by the replay devices. Times in a payload are
// relative to the run's t0, like the records' own.

#include <nlohmann/json.hpp>
#include <optional>

#include "touchline/hal/camera.hpp"
#include "touchline/hal/compass.hpp"
#include "touchline/hal/digital_io.hpp"
#include "touchline/hal/pan_tilt.hpp"
#include "touchline/hal/range_sensor.hpp"
#include "touchline/hal/wheel_drive.hpp"
#include "touchline/recording/payload.hpp"

namespace touchline::recording::codec {

inline void put_time(PayloadWriter& w, hal::Timestamp t, hal::Timestamp t0) { w.put<std::int64_t>((t - t0).count()); }
inline bool get_time(PayloadReader& r, hal::Timestamp& t, hal::Timestamp t0) {
  std::int64_t ns = 0;
  if (!r.get(ns)) return false;
  t = t0 + hal::Duration(ns);
  return true;
}

// configure: the report.
inline void put(PayloadWriter& w, const hal::ConfigureReport& c) {
  w.put<std::uint8_t>(static_cast<std::uint8_t>(c.outcome));
  w.put<std::uint32_t>(static_cast<std::uint32_t>(c.adjustments.size()));
  w.bytes(c.adjustments.data(), c.adjustments.size());
}
inline std::optional<hal::ConfigureReport> get_configure(PayloadReader& r) {
  std::uint8_t outcome = 0;
  std::uint32_t n = 0;
  if (!r.get(outcome) || !r.get(n) || outcome > 1) return std::nullopt;
  const auto text = r.bytes(n);
  if (r.is_short()) return std::nullopt;
  hal::ConfigureReport c;
  c.outcome = static_cast<hal::ConfigureReport::Outcome>(outcome);
  c.adjustments.assign(reinterpret_cast<const char*>(text.data()), text.size());
  return c;
}

// read_encoders: four counts, the stamp.
inline void put(PayloadWriter& w, const hal::EncoderSample& s, hal::Timestamp t0) {
  for (const auto c : s.counts) w.put(c);
  put_time(w, s.stamp, t0);
}
inline bool get(PayloadReader& r, hal::EncoderSample& s, hal::Timestamp t0) {
  for (auto& c : s.counts) r.get(c);
  return get_time(r, s.stamp, t0);
}

// set_wheel_speeds (args): four speeds.
inline void put(PayloadWriter& w, const hal::WheelSpeeds& s) {
  for (const auto v : s.rad_s) w.put(v);
}

// head_command (args).
inline void put(PayloadWriter& w, const hal::PanTiltCommand& c) {
  w.put(c.pan_rad);
  w.put(c.tilt_rad);
  w.put(c.speed_rad_s);
}

// read_state.
inline void put(PayloadWriter& w, const hal::PanTiltState& s, hal::Timestamp t0) {
  w.put(s.pan_rad);
  w.put(s.tilt_rad);
  w.put(s.commanded_pan_rad);
  w.put(s.commanded_tilt_rad);
  w.put(s.speed_rad_s);
  w.put_bool(s.moving);
  put_time(w, s.stamp, t0);
}
inline bool get(PayloadReader& r, hal::PanTiltState& s, hal::Timestamp t0) {
  r.get(s.pan_rad);
  r.get(s.tilt_rad);
  r.get(s.commanded_pan_rad);
  r.get(s.commanded_tilt_rad);
  r.get(s.speed_rad_s);
  r.get_bool(s.moving);
  return get_time(r, s.stamp, t0);
}

// compass_read.
inline void put(PayloadWriter& w, const hal::CompassSample& s, hal::Timestamp t0) {
  w.put(s.heading_rad);
  w.put(s.variance_rad2);
  put_time(w, s.stamp, t0);
}
inline bool get(PayloadReader& r, hal::CompassSample& s, hal::Timestamp t0) {
  r.get(s.heading_rad);
  r.get(s.variance_rad2);
  return get_time(r, s.stamp, t0);
}

// range_read.
inline void put(PayloadWriter& w, const hal::RangeSample& s, hal::Timestamp t0) {
  w.put(s.distance_m);
  w.put_bool(s.valid);
  put_time(w, s.stamp, t0);
}
inline bool get(PayloadReader& r, hal::RangeSample& s, hal::Timestamp t0) {
  r.get(s.distance_m);
  r.get_bool(s.valid);
  return get_time(r, s.stamp, t0);
}

// digital_read.
inline void put(PayloadWriter& w, const hal::DigitalSample& s, hal::Timestamp t0) {
  w.put_bool(s.active);
  put_time(w, s.stamp, t0);
}
inline bool get(PayloadReader& r, hal::DigitalSample& s, hal::Timestamp t0) {
  r.get_bool(s.active);
  return get_time(r, s.stamp, t0);
}

// read_edges: the count, then each edge.
inline void put(PayloadWriter& w, std::span<const hal::DigitalEdge> edges, hal::Timestamp t0) {
  w.put<std::uint32_t>(static_cast<std::uint32_t>(edges.size()));
  for (const auto& e : edges) {
    w.put(e.channel);
    w.put_bool(e.active);
    put_time(w, e.stamp, t0);
  }
}

// acquire: the frame's fields (then its bytes, which follow to the end).
inline void put_frame_fields(PayloadWriter& w, const hal::FrameView& f, std::uint64_t dropped, hal::Timestamp t0) {
  w.put(f.width);
  w.put(f.height);
  w.put(f.stride_bytes);
  w.put<std::uint8_t>(static_cast<std::uint8_t>(f.pixel_format));
  w.put(f.sequence);
  put_time(w, f.capture_time, t0);
  w.put(f.buffer_index);
  w.put(dropped);
  w.put<std::uint64_t>(f.data.size());
}
inline bool get_frame_fields(PayloadReader& r, hal::FrameView& f, std::uint64_t& dropped, std::uint64_t& size,
                             hal::Timestamp t0) {
  std::uint8_t format = 0;
  r.get(f.width);
  r.get(f.height);
  r.get(f.stride_bytes);
  r.get(format);
  r.get(f.sequence);
  get_time(r, f.capture_time, t0);
  r.get(f.buffer_index);
  r.get(dropped);
  r.get(size);
  f.pixel_format = static_cast<hal::PixelFormat>(format);
  return !r.is_short() && format <= static_cast<std::uint8_t>(hal::PixelFormat::rgb24);
}

// The constant facts of a device, which a replay device answers from: JSON in the
// devices table.
nlohmann::json facts_of(const hal::Device& device);

hal::WheelGeometry geometry_from(const nlohmann::json& facts);
hal::CameraFormat format_from(const nlohmann::json& facts);
hal::PanTiltLimits pan_tilt_limits_from(const nlohmann::json& facts);
hal::RangeLimits range_limits_from(const nlohmann::json& facts);

}  // namespace touchline::recording::codec
