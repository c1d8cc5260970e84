#include "touchline/drivers/hid_report.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace touchline::drivers::hid {

std::string_view to_string(RejectReason reason) {
  switch (reason) {
    case RejectReason::wrong_length: return "wrong_length";
    case RejectReason::wrong_report_id: return "wrong_report_id";
    case RejectReason::other_report: return "other_report";
    case RejectReason::out_of_range: return "out_of_range";
    case RejectReason::not_valid: return "not_valid";
    case RejectReason::no_magnetometer: return "no_magnetometer";
  }
  return "?";
}

std::uint64_t RejectCounts::errors() const {
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
    if (static_cast<RejectReason>(i) != RejectReason::other_report) total += by_reason[i];
  }
  return total;
}

namespace {

std::optional<Reading> reject(RejectReason reason, RejectReason* rejected) {
  if (rejected != nullptr) *rejected = reason;
  return std::nullopt;
}

std::int16_t le_i16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8)));
}

}  // namespace

double heading_from_field(double x, double y) {
  // The horizontal field points to magnetic north. Facing north it is all +X; turned
  // clockwise to face east, north is on the left: -Y. So clockwise = atan2(-Y, X).
  double deg = std::atan2(-y, x) * 180.0 / std::numbers::pi;
  if (deg < 0.0) deg += 360.0;
  if (deg >= 360.0) deg -= 360.0;
  return deg;
}

std::optional<Reading> decode_touchline(std::span<const std::uint8_t> report, const TouchlineOptions& options,
                                        RejectReason* rejected) {
  if (report.size() != kTouchlineReportSize) return reject(RejectReason::wrong_length, rejected);
  if (report[0] != kTouchlineReportId) return reject(RejectReason::wrong_report_id, rejected);
  const std::uint8_t status = report[2];
  const std::uint8_t accuracy = status & kStatusAccuracyMask;
  if ((status & kStatusHeadingValid) == 0 || accuracy == 0) return reject(RejectReason::not_valid, rejected);
  Reading r;
  r.sequence = report[1];
  // high 1, medium 2x the standard deviation, low 4x.
  r.variance_scale = accuracy == 3 ? 1.0 : accuracy == 2 ? 4.0 : 16.0;
  if (options.heading_from_magnetometer) {
    if ((status & kStatusMagnetometerValid) == 0) return reject(RejectReason::no_magnetometer, rejected);
    const double x = le_i16(report, 5) * kTouchlineMagnetometerUnitUt - options.hard_iron_x_ut;
    const double y = le_i16(report, 7) * kTouchlineMagnetometerUnitUt - options.hard_iron_y_ut;
    if (x == 0.0 && y == 0.0) return reject(RejectReason::out_of_range, rejected);  // no direction
    r.heading_deg = heading_from_field(x, y);
    return r;
  }
  const std::uint16_t hundredths = static_cast<std::uint16_t>(report[3] | (report[4] << 8));
  if (hundredths > kTouchlineMaxHeading) return reject(RejectReason::out_of_range, rejected);
  r.heading_deg = hundredths / 100.0;
  return r;
}

// --- the report descriptor ------------------------------------------------------------------

namespace {

// Item types and tags (HID 1.11, 6.2.2).
constexpr unsigned kMain = 0, kGlobal = 1, kLocal = 2;
constexpr unsigned kInput = 0x8, kOutput = 0x9, kCollection = 0xA, kFeature = 0xB, kEndCollection = 0xC;
constexpr unsigned kUsagePage = 0x0, kLogicalMin = 0x1, kLogicalMax = 0x2, kUnitExponent = 0x5, kUnit = 0x6,
                   kReportSize = 0x7, kReportId = 0x8, kReportCount = 0x9, kPush = 0xA, kPop = 0xB;
constexpr unsigned kUsage = 0x0, kUsageMin = 0x1, kUsageMax = 0x2;

constexpr std::size_t kMaxUsages = 64;      // local usages before one main item
constexpr std::size_t kMaxGlobalStack = 8;  // Push depth
constexpr std::size_t kMaxCollections = 16;
constexpr std::uint32_t kMaxReportBits = 8 * 4096;

struct Globals {
  std::uint16_t usage_page = 0;
  std::int64_t logical_min = 0;
  std::int64_t logical_max = 0;
  std::int64_t logical_max_unsigned = 0;  // the same bytes read unsigned
  int unit_exponent = 0;
  std::uint32_t unit = 0;
  std::uint32_t report_size = 0;
  std::uint32_t report_count = 0;
  std::uint8_t report_id = 0;
};

int preference(std::uint32_t u) {
  switch (u) {
    case usage::kCompensatedMagneticNorth: return 4;
    case usage::kMagneticNorth: return 3;
    case usage::kCompensatedTrueNorth: return 2;
    case usage::kTrueNorth: return 1;
    default: return 0;
  }
}

std::optional<SensorLayout> fail(DescriptorProblem* problem, std::size_t offset, std::string_view what) {
  if (problem != nullptr) *problem = {offset, what};
  return std::nullopt;
}

}  // namespace

std::optional<SensorLayout> parse_sensor_descriptor(std::span<const std::uint8_t> d, DescriptorProblem* problem) {
  Globals g;
  std::array<Globals, kMaxGlobalStack> stack{};
  std::size_t stack_depth = 0;
  std::array<std::uint32_t, kMaxUsages> usages{};
  std::size_t usage_count = 0;
  std::uint32_t usage_min = 0;
  bool has_usage_min = false;
  std::array<std::uint32_t, kMaxCollections> collections{};
  std::size_t collection_depth = 0;
  std::array<std::uint32_t, 256> input_bits{};  // per report id, 0 when unnumbered
  SensorLayout layout;
  bool any_report_id = false;
  bool found = false;

  auto add_usage = [&](std::uint32_t u) -> bool {
    if (usage_count == kMaxUsages) return false;
    usages[usage_count++] = u;
    return true;
  };

  std::size_t at = 0;
  while (at < d.size()) {
    const std::size_t item_at = at;
    const std::uint8_t prefix = d[at++];
    if (prefix == 0xFE) {  // a long item: size, tag, data; no long items are defined
      if (at + 2 > d.size()) return fail(problem, item_at, "long item runs past the end");
      const std::size_t size = d[at];
      at += 2;
      if (at + size > d.size()) return fail(problem, item_at, "long item runs past the end");
      at += size;
      continue;
    }
    const std::size_t size = (prefix & 3U) == 3 ? 4 : (prefix & 3U);
    const unsigned type = (prefix >> 2) & 3U;
    const unsigned tag = prefix >> 4;
    if (at + size > d.size()) return fail(problem, item_at, "item runs past the end");
    std::uint32_t value = 0;
    for (std::size_t i = 0; i < size; ++i) value |= static_cast<std::uint32_t>(d[at + i]) << (8 * i);
    at += size;
    // The same bytes as a two's-complement number of their size.
    std::int64_t signed_value = value;
    if (size == 1) signed_value = static_cast<std::int8_t>(value);
    if (size == 2) signed_value = static_cast<std::int16_t>(value);
    if (size == 4) signed_value = static_cast<std::int32_t>(value);
    // A 1- or 2-byte usage is on the current page; a 4-byte one names its page itself.
    const std::uint32_t full_usage = size == 4 ? value : (static_cast<std::uint32_t>(g.usage_page) << 16) | value;

    if (type == kGlobal) {
      switch (tag) {
        case kUsagePage: g.usage_page = static_cast<std::uint16_t>(value); break;
        case kLogicalMin: g.logical_min = signed_value; break;
        case kLogicalMax: g.logical_max = signed_value; g.logical_max_unsigned = value; break;
        // 4-bit two's complement (HID 1.11, 6.2.2.7) when it fits in a nibble; some
        // descriptors write the exponent as a whole signed byte instead.
        case kUnitExponent:
          g.unit_exponent = (value & ~0xFU) == 0 ? ((value & 0x8U) ? static_cast<int>(value) - 16 : static_cast<int>(value))
                                                 : static_cast<int>(signed_value);
          break;
        case kUnit: g.unit = value; break;
        case kReportSize: g.report_size = value; break;
        case kReportCount: g.report_count = value; break;
        case kReportId:
          if (value == 0 || value > 255) return fail(problem, item_at, "report id not in 1..255");
          g.report_id = static_cast<std::uint8_t>(value);
          any_report_id = true;
          break;
        case kPush:
          if (stack_depth == kMaxGlobalStack) return fail(problem, item_at, "push nested too deep");
          stack[stack_depth++] = g;
          break;
        case kPop:
          if (stack_depth == 0) return fail(problem, item_at, "pop without push");
          g = stack[--stack_depth];
          break;
        default: break;  // physical min/max: not needed for a heading
      }
      continue;
    }
    if (type == kLocal) {
      switch (tag) {
        case kUsage:
          if (!add_usage(full_usage)) return fail(problem, item_at, "more than 64 usages before one main item");
          break;
        case kUsageMin:
          usage_min = full_usage;
          has_usage_min = true;
          break;
        case kUsageMax: {
          if (!has_usage_min || full_usage < usage_min) return fail(problem, item_at, "usage maximum without a minimum below it");
          if (full_usage - usage_min >= kMaxUsages - usage_count) {
            return fail(problem, item_at, "more than 64 usages before one main item");
          }
          for (std::uint32_t n = 0; n <= full_usage - usage_min; ++n) (void)add_usage(usage_min + n);
          has_usage_min = false;
          break;
        }
        default: break;  // designators, strings, delimiters
      }
      continue;
    }
    if (type != kMain) return fail(problem, item_at, "reserved item type");

    switch (tag) {
      case kCollection:
        if (collection_depth == kMaxCollections) return fail(problem, item_at, "collections nested too deep");
        collections[collection_depth++] = usage_count > 0 ? usages[0] : 0;
        break;
      case kEndCollection:
        if (collection_depth == 0) return fail(problem, item_at, "end collection without a collection");
        --collection_depth;
        break;
      case kInput: {
        const std::uint64_t bits = static_cast<std::uint64_t>(g.report_size) * g.report_count;
        std::uint32_t& offset = input_bits[g.report_id];
        if (offset + bits > kMaxReportBits) return fail(problem, item_at, "input report longer than 4096 bytes");
        layout.input_report_ids.set(g.report_id);
        const bool constant = value & 0x1U;
        const bool variable = value & 0x2U;
        std::uint32_t in_sensor_collection = 0;
        for (std::size_t c = 0; c < collection_depth; ++c) {
          if (collections[c] == usage::kCompass3d || collections[c] == usage::kDeviceOrientation) {
            in_sensor_collection = collections[c];
          }
        }
        if (!constant && variable && in_sensor_collection != 0 && usage_count > 0) {
          // Fields past the last usage repeat it (HID 1.11, 6.2.2.8): the first of them is
          // the one a heading would be taken from, so the others need no look.
          const std::uint32_t distinct = std::min<std::uint32_t>(g.report_count, static_cast<std::uint32_t>(usage_count));
          for (std::uint32_t i = 0; i < distinct; ++i) {
            const std::uint32_t u = usages[i];
            const int rank = preference(u);
            if (rank == 0 || (found && rank <= preference(layout.heading.usage))) continue;
            if (g.report_size < 2 || g.report_size > 32) return fail(problem, item_at, "heading field not 2..32 bits");
            if (g.unit != usage::kUnitNone && g.unit != usage::kUnitDegrees && g.unit != usage::kUnitRadians) {
              return fail(problem, item_at, "heading unit neither degrees nor radians");
            }
            if (g.unit_exponent < -9 || g.unit_exponent > 9) return fail(problem, item_at, "heading unit exponent beyond 10^9");
            HeadingField& h = layout.heading;
            h.usage = u;
            h.collection_usage = in_sensor_collection;
            h.report_id = g.report_id;
            h.bit_offset = offset + i * g.report_size;
            h.bit_size = g.report_size;
            h.logical_min = g.logical_min;
            // A maximum written without a sign bit to spare (0xFFFF in two bytes) is meant unsigned.
            h.logical_max = g.logical_min >= 0 && g.logical_max < g.logical_min ? g.logical_max_unsigned : g.logical_max;
            if (h.logical_max < h.logical_min) return fail(problem, item_at, "heading logical maximum below its minimum");
            h.is_signed = g.logical_min < 0;
            h.unit_exponent = g.unit_exponent;
            h.radians = g.unit == usage::kUnitRadians;
            found = true;
          }
        }
        offset += static_cast<std::uint32_t>(bits);
        break;
      }
      case kOutput:
      case kFeature:
        break;  // other reports: their bits do not move the input report's fields
      default:
        return fail(problem, item_at, "reserved main item");
    }
    usage_count = 0;  // local items last until the next main item
    has_usage_min = false;
  }
  if (collection_depth != 0) return fail(problem, d.size(), "a collection is not closed");
  if (!found) {
    return fail(problem, d.size(),
                "no heading (Compensated Magnetic North, Magnetic North, Compensated True North, True North) "
                "in an input report of a Compass 3D or Device Orientation collection");
  }
  if (any_report_id && layout.heading.report_id == 0) {
    return fail(problem, d.size(), "the heading's report has no id while others have one");
  }
  layout.numbered_reports = any_report_id;
  layout.heading_report_bytes = (input_bits[layout.heading.report_id] + 7) / 8 + (any_report_id ? 1 : 0);
  return layout;
}

std::optional<Reading> decode_sensor(std::span<const std::uint8_t> report, const SensorLayout& layout,
                                     RejectReason* rejected) {
  const HeadingField& h = layout.heading;
  std::span<const std::uint8_t> data = report;
  if (layout.numbered_reports) {
    if (report.empty()) return reject(RejectReason::wrong_length, rejected);
    if (report[0] != h.report_id) {
      return reject(layout.input_report_ids.test(report[0]) ? RejectReason::other_report : RejectReason::wrong_report_id,
                    rejected);
    }
    data = report.subspan(1);
  }
  if (report.size() != layout.heading_report_bytes) return reject(RejectReason::wrong_length, rejected);
  std::uint64_t raw = 0;
  for (std::uint32_t i = 0; i < h.bit_size; ++i) {
    const std::uint32_t bit = h.bit_offset + i;
    raw |= static_cast<std::uint64_t>((data[bit / 8] >> (bit % 8)) & 1U) << i;
  }
  std::int64_t value = static_cast<std::int64_t>(raw);
  if (h.is_signed && (raw >> (h.bit_size - 1)) & 1U) value -= std::int64_t{1} << h.bit_size;
  // HID: a value outside the logical range means no data (a null value).
  if (value < h.logical_min || value > h.logical_max) return reject(RejectReason::out_of_range, rejected);
  double heading = static_cast<double>(value) * std::pow(10.0, h.unit_exponent);
  if (h.radians) heading *= 180.0 / std::numbers::pi;
  if (!(heading >= 0.0 && heading <= 360.0)) return reject(RejectReason::out_of_range, rejected);
  Reading r;
  r.heading_deg = heading == 360.0 ? 0.0 : heading;
  r.true_north = h.usage == usage::kCompensatedTrueNorth || h.usage == usage::kTrueNorth;
  return r;
}

std::string_view usage_name(std::uint32_t u) {
  switch (u) {
    case usage::kCompensatedMagneticNorth: return "Compensated Magnetic North";
    case usage::kMagneticNorth: return "Magnetic North";
    case usage::kCompensatedTrueNorth: return "Compensated True North";
    case usage::kTrueNorth: return "True North";
    default: return "?";
  }
}

}  // namespace touchline::drivers::hid
