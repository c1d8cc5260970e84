// The HID compass report decoders and the report-descriptor parser, on reports and
// descriptors written byte by byte (tests/support/hid_compass_reports.hpp) and on broken ones.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "heap_counter.hpp"
#include "hid_compass_reports.hpp"
#include "touchline/drivers/hid_report.hpp"

namespace hid = touchline::drivers::hid;
using hid::RejectReason;
using touchline::testing::sensor_compass_descriptor;
using touchline::testing::sensor_compass_report;
using touchline::testing::touchline_report;
using Bytes = std::vector<std::uint8_t>;

namespace {

struct Decoded {
  std::optional<hid::Reading> reading;
  RejectReason reason{};
};
Decoded decode_tl(const Bytes& report, hid::TouchlineOptions options = {}) {
  Decoded d;
  d.reading = hid::decode_touchline(report, options, &d.reason);
  return d;
}
hid::SensorLayout layout_of(const Bytes& descriptor) {
  hid::DescriptorProblem problem;
  auto layout = hid::parse_sensor_descriptor(descriptor, &problem);
  EXPECT_TRUE(layout) << "byte " << problem.offset << ": " << problem.what;
  return layout.value_or(hid::SensorLayout{});
}
Decoded sensor(const Bytes& report, const hid::SensorLayout& layout) {
  Decoded d;
  d.reading = hid::decode_sensor(report, layout, &d.reason);
  return d;
}
hid::DescriptorProblem problem_of(const Bytes& descriptor) {
  hid::DescriptorProblem problem;
  EXPECT_FALSE(hid::parse_sensor_descriptor(descriptor, &problem));
  return problem;
}

}  // namespace

// --- the touchline layout --------------------------------------------------------------------

TEST(HidTouchlineReport, TheTestEncoderWritesTheDocumentedBytes) {
  EXPECT_EQ(touchline_report(7, 0x83, 23850, -2, 300, -1),
            (Bytes{0x54, 0x07, 0x83, 0x2A, 0x5D, 0xFE, 0xFF, 0x2C, 0x01, 0xFF, 0xFF}));
}

TEST(HidTouchlineReport, DecodesHeadingSequenceAndAccuracy) {
  const auto d = decode_tl(Bytes{0x54, 0x07, 0x83, 0x2A, 0x5D, 0, 0, 0, 0, 0, 0});
  ASSERT_TRUE(d.reading) << hid::to_string(d.reason);
  EXPECT_DOUBLE_EQ(d.reading->heading_deg, 238.50);
  EXPECT_FALSE(d.reading->true_north);
  EXPECT_EQ(d.reading->sequence, 7);
  EXPECT_DOUBLE_EQ(d.reading->variance_scale, 1.0);
  EXPECT_DOUBLE_EQ(decode_tl(touchline_report(0, 0x82, 100)).reading->variance_scale, 4.0);
  EXPECT_DOUBLE_EQ(decode_tl(touchline_report(0, 0x81, 100)).reading->variance_scale, 16.0);
  EXPECT_DOUBLE_EQ(decode_tl(touchline_report(0, 0x83, 0)).reading->heading_deg, 0.0);
  EXPECT_DOUBLE_EQ(decode_tl(touchline_report(0, 0x83, 35999)).reading->heading_deg, 359.99);
}

TEST(HidTouchlineReport, BadReportsAreRejectedWithTheirReason) {
  auto shorter = touchline_report(0, 0x83, 100);
  shorter.pop_back();
  EXPECT_EQ(decode_tl(shorter).reason, RejectReason::wrong_length);
  auto longer = touchline_report(0, 0x83, 100);
  longer.push_back(0);
  EXPECT_EQ(decode_tl(longer).reason, RejectReason::wrong_length);
  EXPECT_EQ(decode_tl(Bytes{}).reason, RejectReason::wrong_length);
  auto other_id = touchline_report(0, 0x83, 100);
  other_id[0] = 0x55;
  EXPECT_EQ(decode_tl(other_id).reason, RejectReason::wrong_report_id);
  EXPECT_EQ(decode_tl(touchline_report(0, 0x83, 36000)).reason, RejectReason::out_of_range);
  EXPECT_EQ(decode_tl(touchline_report(0, 0x83, 0xFFFF)).reason, RejectReason::out_of_range);
  EXPECT_EQ(decode_tl(touchline_report(0, 0x03, 100)).reason, RejectReason::not_valid);  // valid bit clear
  EXPECT_EQ(decode_tl(touchline_report(0, 0x80, 100)).reason, RejectReason::not_valid);  // accuracy unreliable
}

TEST(HidTouchlineReport, HeadingFromTheMagnetometerWithTheHardIronOffsetSubtracted) {
  hid::TouchlineOptions o;
  o.heading_from_magnetometer = true;
  // Facing north: the field is all +X. East: north on the left, -Y. South: -X. West: +Y.
  EXPECT_NEAR(decode_tl(touchline_report(0, 0xC3, 0, 200, 0), o).reading->heading_deg, 0.0, 1e-9);
  EXPECT_NEAR(decode_tl(touchline_report(0, 0xC3, 0, 0, -200), o).reading->heading_deg, 90.0, 1e-9);
  EXPECT_NEAR(decode_tl(touchline_report(0, 0xC3, 0, -200, 0), o).reading->heading_deg, 180.0, 1e-9);
  EXPECT_NEAR(decode_tl(touchline_report(0, 0xC3, 0, 0, 200), o).reading->heading_deg, 270.0, 1e-9);
  // The report's own heading field is ignored on this path.
  EXPECT_NEAR(decode_tl(touchline_report(0, 0xC3, 12345, 100, -100), o).reading->heading_deg, 45.0, 1e-9);
  // A hard-iron offset of (+5, -3) uT: X = 25.0 - 5 = 20, Y = -17.0 + 3 = -14 -> atan2(14, 20).
  o.hard_iron_x_ut = 5.0;
  o.hard_iron_y_ut = -3.0;
  const auto d = decode_tl(touchline_report(0, 0xC3, 0, 250, -170), o);
  ASSERT_TRUE(d.reading);
  EXPECT_NEAR(d.reading->heading_deg, std::atan2(14.0, 20.0) * 180.0 / M_PI, 1e-9);
  // The offset exactly cancelling the field leaves no direction.
  EXPECT_EQ(decode_tl(touchline_report(0, 0xC3, 0, 50, -30), o).reason, RejectReason::out_of_range);
  // Without a valid magnetometer there is nothing to compute from.
  EXPECT_EQ(decode_tl(touchline_report(0, 0x83, 100, 250, -170), o).reason, RejectReason::no_magnetometer);
}

// --- the HID sensor descriptor ------------------------------------------------------------------

TEST(HidSensorDescriptor, FindsTheCompensatedMagneticNorthField) {
  const auto layout = layout_of(sensor_compass_descriptor());
  EXPECT_EQ(layout.heading.usage, hid::usage::kCompensatedMagneticNorth);
  EXPECT_EQ(layout.heading.collection_usage, hid::usage::kCompass3d);
  EXPECT_EQ(layout.heading.report_id, 3);
  EXPECT_EQ(layout.heading.bit_offset, 56u);
  EXPECT_EQ(layout.heading.bit_size, 16u);
  EXPECT_FALSE(layout.heading.is_signed);
  EXPECT_EQ(layout.heading.logical_min, 0);
  EXPECT_EQ(layout.heading.logical_max, 35999);
  EXPECT_EQ(layout.heading.unit_exponent, -2);
  EXPECT_FALSE(layout.heading.radians);
  EXPECT_TRUE(layout.numbered_reports);
  EXPECT_EQ(layout.heading_report_bytes, 10u);
  EXPECT_TRUE(layout.input_report_ids.test(3));
  EXPECT_TRUE(layout.input_report_ids.test(4));
  EXPECT_EQ(layout.input_report_ids.count(), 2u);
}

TEST(HidSensorDescriptor, TheOtherNorthUsagesAndTheirFrames) {
  EXPECT_EQ(layout_of(sensor_compass_descriptor(0x0477)).heading.usage, hid::usage::kMagneticNorth);
  const auto true_north = layout_of(sensor_compass_descriptor(0x0478));
  EXPECT_EQ(true_north.heading.usage, hid::usage::kTrueNorth);
  const auto r = sensor(sensor_compass_report(9000), true_north);
  ASSERT_TRUE(r.reading);
  EXPECT_TRUE(r.reading->true_north);
  EXPECT_FALSE(sensor(sensor_compass_report(9000), layout_of(sensor_compass_descriptor())).reading->true_north);
}

TEST(HidSensorDescriptor, CompensatedMagneticNorthWinsOverMagneticNorthWhereverItIs) {
  // Device Orientation with Magnetic North first, then Compensated Magnetic North, 12 bits
  // each, unnumbered reports: the second field starts at bit 12.
  const Bytes d{0x05, 0x20, 0x09, 0x8A, 0xA1, 0x01,      // Sensors, Device Orientation
                0x0A, 0x77, 0x04, 0x0A, 0x75, 0x04,      // Magnetic North, Compensated Magnetic North
                0x15, 0x00, 0x26, 0x10, 0x0E,            // 0..3600
                0x55, 0x0F,                              // exponent -1
                0x75, 0x0C, 0x95, 0x02, 0x81, 0x02,      // 2 x 12 bits
                0xC0};
  const auto layout = layout_of(d);
  EXPECT_EQ(layout.heading.usage, hid::usage::kCompensatedMagneticNorth);
  EXPECT_EQ(layout.heading.collection_usage, hid::usage::kDeviceOrientation);
  EXPECT_EQ(layout.heading.bit_offset, 12u);
  EXPECT_EQ(layout.heading.bit_size, 12u);
  EXPECT_EQ(layout.heading.unit_exponent, -1);
  EXPECT_FALSE(layout.numbered_reports);
  EXPECT_EQ(layout.heading_report_bytes, 3u);
  // 1234 (123.4 degrees) in the upper 12 bits: bytes 0x?? low nibble of byte 1 and byte 2.
  // field0 = 0x111 (bits 0..11), field1 = 1234 = 0x4D2 (bits 12..23).
  const Bytes report{0x11, 0x21, 0x4D};
  const auto r = sensor(report, layout);
  ASSERT_TRUE(r.reading) << hid::to_string(r.reason);
  EXPECT_NEAR(r.reading->heading_deg, 123.4, 1e-9);
}

TEST(HidSensorDescriptor, SignedFieldsRadiansAndAnUnsignedMaximumWithoutASignBit) {
  // Radians, signed 16 bits, -31416..31416 at exponent -4: the heading is -pi..pi.
  const Bytes d{0x05, 0x20, 0x09, 0x83, 0xA1, 0x01, 0x0A, 0x75, 0x04,
                0x16, 0x48, 0x85,  // -31416
                0x26, 0xB8, 0x7A,  // 31416
                0x55, 0x0C, 0x65, 0x12, 0x75, 0x10, 0x95, 0x01, 0x81, 0x02, 0xC0};
  const auto layout = layout_of(d);
  EXPECT_TRUE(layout.heading.is_signed);
  EXPECT_TRUE(layout.heading.radians);
  EXPECT_EQ(layout.heading.unit_exponent, -4);
  const auto half_pi = sensor(Bytes{0x5C, 0x3D}, layout);  // 15708
  ASSERT_TRUE(half_pi.reading);
  EXPECT_NEAR(half_pi.reading->heading_deg, 90.0, 1e-3);
  // A negative heading is no heading clockwise from north in 0..360.
  EXPECT_EQ(sensor(Bytes{0xA4, 0xC2}, layout).reason, RejectReason::out_of_range);  // -15708
  // Logical Maximum 0xFFFF in two bytes, minimum 0: meant as 65535, not -1.
  const Bytes u{0x05, 0x20, 0x09, 0x83, 0xA1, 0x01, 0x0A, 0x75, 0x04, 0x15, 0x00, 0x26, 0xFF, 0xFF,
                0x55, 0x0E, 0x75, 0x10, 0x95, 0x01, 0x81, 0x02, 0xC0};
  EXPECT_EQ(layout_of(u).heading.logical_max, 65535);
}

TEST(HidSensorDescriptor, PaddingArraysAndFeatureReportsDoNotMoveTheHeading) {
  const Bytes d{0x05, 0x20, 0x09, 0x83, 0xA1, 0x01, 0x85, 0x07,
                0x75, 0x03, 0x95, 0x01, 0x81, 0x03,              // 3 bits constant padding
                0x0A, 0x75, 0x04, 0x75, 0x05, 0x95, 0x01, 0x81, 0x00,  // an array of the usage: not a value
                0x0A, 0x75, 0x04, 0x75, 0x20, 0x95, 0x04, 0xB1, 0x02,  // a feature report: other bits
                0x0A, 0x75, 0x04, 0x15, 0x00, 0x26, 0x68, 0x01, 0x75, 0x10, 0x95, 0x01, 0x81, 0x02,  // 0..360
                0xC0};
  const auto layout = layout_of(d);
  EXPECT_EQ(layout.heading.bit_offset, 8u);  // 3 + 5
  EXPECT_EQ(layout.heading.unit_exponent, 0);
  EXPECT_EQ(layout.heading_report_bytes, 1u + 3u);
  const auto r = sensor(Bytes{0x07, 0x00, 0x2D, 0x00}, layout);
  ASSERT_TRUE(r.reading) << hid::to_string(r.reason);
  EXPECT_DOUBLE_EQ(r.reading->heading_deg, 45.0);
  EXPECT_DOUBLE_EQ(sensor(Bytes{0x07, 0x00, 0x68, 0x01}, layout).reading->heading_deg, 0.0);  // 360 is north
}

TEST(HidSensorDescriptor, UsageRangesAndPushPop) {
  const Bytes d{0x05, 0x20, 0x09, 0x83, 0xA1, 0x01,
                0xA4,                                      // Push
                0x15, 0x00, 0x27, 0x9F, 0x8C, 0x00, 0x00, 0x55, 0x0E, 0x75, 0x10,
                0xB4,                                      // Pop: back to no range, size 0
                0xA4, 0x15, 0x00, 0x27, 0x9F, 0x8C, 0x00, 0x00, 0x55, 0x0E, 0x75, 0x10,
                0x1A, 0x73, 0x04, 0x2A, 0x75, 0x04,        // Usage Minimum 0x0473 .. Maximum 0x0475
                0x95, 0x03, 0x81, 0x02, 0xB4, 0xC0};
  const auto layout = layout_of(d);
  EXPECT_EQ(layout.heading.usage, hid::usage::kCompensatedMagneticNorth);
  EXPECT_EQ(layout.heading.bit_offset, 32u);
}

TEST(HidSensorDescriptor, DescriptorsWithoutAUsableHeadingSayWhy) {
  EXPECT_NE(problem_of(touchline::testing::touchline_descriptor()).what.find("no heading"), std::string_view::npos);
  EXPECT_NE(problem_of(Bytes{}).what.find("no heading"), std::string_view::npos);
  // The heading usage outside a Compass 3D / Device Orientation collection.
  EXPECT_NE(problem_of(Bytes{0x05, 0x20, 0x09, 0x73, 0xA1, 0x01, 0x0A, 0x75, 0x04, 0x75, 0x10, 0x95, 0x01,
                             0x81, 0x02, 0xC0})
                .what.find("no heading"),
            std::string_view::npos);
  // An item whose data runs past the end, at its offset.
  const auto cut = problem_of(Bytes{0x05, 0x20, 0x27, 0x9F, 0x8C});
  EXPECT_EQ(cut.offset, 2u);
  EXPECT_EQ(cut.what, "item runs past the end");
  EXPECT_EQ(problem_of(Bytes{0xC0}).what, "end collection without a collection");
  EXPECT_EQ(problem_of(Bytes{0x05, 0x20, 0x09, 0x83, 0xA1, 0x01}).what, "a collection is not closed");
  EXPECT_EQ(problem_of(Bytes{0xB4}).what, "pop without push");
  EXPECT_EQ(problem_of(Bytes{0x85, 0x00}).what, "report id not in 1..255");
  // A heading of 40 bits.
  EXPECT_EQ(problem_of(Bytes{0x05, 0x20, 0x09, 0x83, 0xA1, 0x01, 0x0A, 0x75, 0x04, 0x75, 0x28, 0x95, 0x01,
                             0x81, 0x02, 0xC0})
                .what,
            "heading field not 2..32 bits");
  // A heading in metres.
  EXPECT_EQ(problem_of(Bytes{0x05, 0x20, 0x09, 0x83, 0xA1, 0x01, 0x0A, 0x75, 0x04, 0x65, 0x11, 0x75, 0x10,
                             0x95, 0x01, 0x81, 0x02, 0xC0})
                .what,
            "heading unit neither degrees nor radians");
}

TEST(HidSensorReport, DecodesTheHeadingAndRejectsBadReports) {
  const auto layout = layout_of(sensor_compass_descriptor());
  const auto good = sensor(sensor_compass_report(23850, 100, -200, 300), layout);
  ASSERT_TRUE(good.reading) << hid::to_string(good.reason);
  EXPECT_NEAR(good.reading->heading_deg, 238.50, 1e-9);
  EXPECT_FALSE(good.reading->sequence);

  auto shorter = sensor_compass_report(100);
  shorter.pop_back();
  EXPECT_EQ(sensor(shorter, layout).reason, RejectReason::wrong_length);
  EXPECT_EQ(sensor(Bytes{}, layout).reason, RejectReason::wrong_length);
  EXPECT_EQ(sensor(Bytes{0x04, 0x02}, layout).reason, RejectReason::other_report);
  auto unknown = sensor_compass_report(100);
  unknown[0] = 0x09;
  EXPECT_EQ(sensor(unknown, layout).reason, RejectReason::wrong_report_id);
  EXPECT_EQ(sensor(sensor_compass_report(36000), layout).reason, RejectReason::out_of_range);
}

TEST(HidReport, DecodingAllocatesNothing) {
  const auto layout = layout_of(sensor_compass_descriptor());
  const auto a = sensor_compass_report(100);
  const auto b = touchline_report(1, 0xC3, 100, 20, 20);
  hid::TouchlineOptions o;
  o.heading_from_magnetometer = true;
  const auto before = touchline::testing::heap_allocations();
  double sum = 0;
  for (int i = 0; i < 1000; ++i) {
    RejectReason why{};
    sum += hid::decode_sensor(a, layout, &why)->heading_deg;
    sum += hid::decode_touchline(b, o, &why)->heading_deg;
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_GT(sum, 0.0);
}

TEST(HidReport, RejectCountsLeaveOtherReportsOutOfTheErrors) {
  hid::RejectCounts c;
  c.count(RejectReason::wrong_length);
  c.count(RejectReason::other_report);
  c.count(RejectReason::other_report);
  EXPECT_EQ(c[RejectReason::other_report], 2u);
  EXPECT_EQ(c.errors(), 1u);
  EXPECT_EQ(hid::to_string(RejectReason::no_magnetometer), "no_magnetometer");
}
