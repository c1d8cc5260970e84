// libFuzzer target for the HID report-descriptor parser and the two report decoders.
//
// Input: byte 0 is the descriptor's length n (0..255); bytes 1..n are a report descriptor,
// parsed with parse_sensor_descriptor; the rest is a list of reports, each one length byte
// and that many bytes (cut short at the end), decoded with decode_sensor (when the
// descriptor parsed) and with decode_touchline, with and without the magnetometer path.
//
// Checked on every input: a parsed layout's heading field lies inside its report, in its
// logical range's size, from a usage and collection the parser looks for; every decoded
// heading is in [0, 360); a touchline report is accepted only at its size and id; a rejected
// report says why, and a problem says where, inside the descriptor.
// Any disagreement is __builtin_trap(), so libFuzzer reports it as a crash.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "touchline/drivers/hid_report.hpp"

namespace hid = touchline::drivers::hid;
using Bytes = std::span<const std::uint8_t>;

namespace {

void check(bool condition) {
  if (!condition) __builtin_trap();
}

bool is_north_usage(std::uint32_t u) {
  return u == hid::usage::kCompensatedMagneticNorth || u == hid::usage::kMagneticNorth ||
         u == hid::usage::kCompensatedTrueNorth || u == hid::usage::kTrueNorth;
}

void check_layout(const hid::SensorLayout& l, std::size_t descriptor_size) {
  const auto& h = l.heading;
  check(is_north_usage(h.usage));
  check(h.collection_usage == hid::usage::kCompass3d || h.collection_usage == hid::usage::kDeviceOrientation);
  check(h.bit_size >= 2 && h.bit_size <= 32);
  check(h.logical_min <= h.logical_max);
  check(h.unit_exponent >= -9 && h.unit_exponent <= 9);
  check(l.numbered_reports == (h.report_id != 0));
  check(l.input_report_ids.test(h.report_id));
  const std::size_t data_bytes = l.heading_report_bytes - (l.numbered_reports ? 1 : 0);
  check(std::uint64_t{h.bit_offset} + h.bit_size <= std::uint64_t{data_bytes} * 8);
  check(l.heading_report_bytes <= 4096 + 1);
  (void)descriptor_size;
}

void check_reading(const std::optional<hid::Reading>& r, hid::RejectReason why) {
  if (r) {
    check(r->heading_deg >= 0.0 && r->heading_deg < 360.0);
    check(r->variance_scale >= 1.0);
  } else {
    check(static_cast<std::size_t>(why) < hid::kRejectReasonCount);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Bytes input(data, size);
  const std::size_t n = std::min<std::size_t>(input[0], size - 1);
  const Bytes descriptor = input.subspan(1, n);
  Bytes rest = input.subspan(1 + n);

  hid::DescriptorProblem problem{12345, {}};
  const auto layout = hid::parse_sensor_descriptor(descriptor, &problem);
  if (layout) {
    check_layout(*layout, descriptor.size());
  } else {
    check(problem.offset <= descriptor.size());
    check(!problem.what.empty());
  }

  hid::TouchlineOptions magnetometer;
  magnetometer.heading_from_magnetometer = true;
  magnetometer.hard_iron_x_ut = 1.5;
  magnetometer.hard_iron_y_ut = -2.5;
  while (!rest.empty()) {
    const std::size_t length = std::min<std::size_t>(rest[0], rest.size() - 1);
    const Bytes report = rest.subspan(1, length);
    rest = rest.subspan(1 + length);
    hid::RejectReason why = hid::RejectReason::wrong_length;
    if (layout) {
      const auto r = hid::decode_sensor(report, *layout, &why);
      check_reading(r, why);
      if (r) check(report.size() == layout->heading_report_bytes);
    }
    for (const auto& options : {hid::TouchlineOptions{}, magnetometer}) {
      const auto t = hid::decode_touchline(report, options, &why);
      check_reading(t, why);
      if (t) check(report.size() == hid::kTouchlineReportSize && report[0] == hid::kTouchlineReportId);
    }
  }
  return 0;
}
