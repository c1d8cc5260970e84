#pragma once
// HID compass reports, decoded without hidapi: touchline's own vendor layout for simple USB
// compasses, and the HID Sensor Usage Tables' compass, whose heading field is found by
// parsing the device's report descriptor. docs/compass.md describes both byte by byte.
//
// Pure and allocation-free: a descriptor is parsed into a fixed-size SensorLayout, a report
// is decoded in place, and what is wrong with either is said, not thrown.

#include <array>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace touchline::drivers::hid {

enum class RejectReason : unsigned char {
  wrong_length,     // not the size its report id has
  wrong_report_id,  // a report id the layout does not have
  other_report,     // hid_sensor: another input report of the device (not an error)
  out_of_range,     // heading outside the logical range or outside 0..360 degrees
  not_valid,        // touchline: the status byte says the heading is not valid
  no_magnetometer,  // touchline: the heading is to come from the magnetometer, which the report lacks
};
inline constexpr std::size_t kRejectReasonCount = 6;
std::string_view to_string(RejectReason reason);

struct RejectCounts {
  std::array<std::uint64_t, kRejectReasonCount> by_reason{};

  std::uint64_t operator[](RejectReason reason) const { return by_reason[static_cast<std::size_t>(reason)]; }
  void count(RejectReason reason) { ++by_reason[static_cast<std::size_t>(reason)]; }
  // Every rejected report except other_report, which is a good report we do not use.
  std::uint64_t errors() const;
};

// One decoded heading, in degrees clockwise from north as the compass gives it.
struct Reading {
  double heading_deg = 0.0;  // [0, 360)
  bool true_north = false;   // already true (no declination to add)
  // Multiplies the backend's noise variance: 1 for a report of high accuracy, more for lower.
  double variance_scale = 1.0;
  std::optional<std::uint8_t> sequence;  // touchline layout only
};

// --- the touchline vendor layout ---------------------------------------------------------------

inline constexpr std::uint8_t kTouchlineReportId = 0x54;  // 'T'
inline constexpr std::size_t kTouchlineReportSize = 11;   // bytes, the report id included
// Status byte (byte 2).
inline constexpr std::uint8_t kStatusAccuracyMask = 0x03;   // 0 unreliable, 1 low, 2 medium, 3 high
inline constexpr std::uint8_t kStatusMagnetometerValid = 0x40;
inline constexpr std::uint8_t kStatusHeadingValid = 0x80;
inline constexpr std::uint16_t kTouchlineMaxHeading = 35999;  // hundredths of a degree
inline constexpr double kTouchlineMagnetometerUnitUt = 0.1;  // one count of X/Y/Z, microtesla

struct TouchlineOptions {
  // Compute the heading from the magnetometer's X and Y (after subtracting the hard-iron
  // offset below) instead of taking the compass's own heading.
  bool heading_from_magnetometer = false;
  double hard_iron_x_ut = 0.0;
  double hard_iron_y_ut = 0.0;
};

// One input report as hidraw delivers it, report id first.
std::optional<Reading> decode_touchline(std::span<const std::uint8_t> report, const TouchlineOptions& options,
                                        RejectReason* rejected);

// The heading clockwise from magnetic north of a level magnetometer with X forward and Y
// to the right of the robot, in degrees [0, 360).
double heading_from_field(double x, double y);

// --- the HID Sensor Usage Tables compass ----------------------------------------------------------

namespace usage {
inline constexpr std::uint16_t kSensorPage = 0x20;
inline constexpr std::uint32_t kCompass3d = 0x200083;
inline constexpr std::uint32_t kDeviceOrientation = 0x20008A;
inline constexpr std::uint32_t kCompensatedMagneticNorth = 0x200475;
inline constexpr std::uint32_t kCompensatedTrueNorth = 0x200476;
inline constexpr std::uint32_t kMagneticNorth = 0x200477;
inline constexpr std::uint32_t kTrueNorth = 0x200478;
// HID unit codes (the Unit item) the heading may carry.
inline constexpr std::uint32_t kUnitNone = 0x00;
inline constexpr std::uint32_t kUnitRadians = 0x12;  // SI rotation
inline constexpr std::uint32_t kUnitDegrees = 0x14;  // English rotation
}  // namespace usage

// Where the heading is in the device's input reports.
struct HeadingField {
  std::uint32_t usage = 0;             // one of the four north usages above
  std::uint32_t collection_usage = 0;  // kCompass3d or kDeviceOrientation
  std::uint8_t report_id = 0;          // 0 when the device's reports carry no id
  std::uint32_t bit_offset = 0;        // from the first data byte (after the id)
  std::uint32_t bit_size = 0;          // 2..32
  bool is_signed = false;              // logical minimum below 0
  std::int64_t logical_min = 0;
  std::int64_t logical_max = 0;
  int unit_exponent = 0;               // value = raw * 10^unit_exponent
  bool radians = false;                // the Unit item said radians; degrees otherwise
};

struct SensorLayout {
  HeadingField heading;
  bool numbered_reports = false;         // reports begin with their id
  std::size_t heading_report_bytes = 0;  // the heading report's size, its id included
  std::bitset<256> input_report_ids;     // every input report id the descriptor has
};

// What is wrong with a descriptor, with the offset of the item that showed it.
struct DescriptorProblem {
  std::size_t offset = 0;
  std::string_view what;  // a static string
};

// Preference when several are present: compensated magnetic north, magnetic north,
// compensated true north, true north.
std::optional<SensorLayout> parse_sensor_descriptor(std::span<const std::uint8_t> descriptor,
                                                    DescriptorProblem* problem);

// One input report as hidraw delivers it (the id first when the device numbers its reports).
std::optional<Reading> decode_sensor(std::span<const std::uint8_t> report, const SensorLayout& layout,
                                     RejectReason* rejected);

// The name of one of the north usages ("Compensated Magnetic North"), or "?".
std::string_view usage_name(std::uint32_t usage);

}  // namespace touchline::drivers::hid
