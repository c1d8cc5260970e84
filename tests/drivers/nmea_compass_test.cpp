// The NMEA 0183 heading parser on golden and broken sentences, and the NMEA compass
// backend over a pseudo-terminal through the real SerialPort: the test holds the master
// side and writes sentences on it as a compass would.
//
// The golden sentences' checksums were worked out by hand (XOR of the characters between
// '$' and '*') and are checked again below by an XOR written here, not the parser's own.

#include <fcntl.h>
#include <pty.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <thread>

#include "heap_counter.hpp"
#include "pty.hpp"
#include "touchline/drivers/nmea.hpp"
#include "touchline/drivers/nmea_compass.hpp"
#include "touchline/drivers/serial_port.hpp"
#include "touchline/hal/geometry.hpp"

namespace drivers = touchline::drivers;
namespace nmea = touchline::drivers::nmea;
namespace hal = touchline::hal;
using hal::ErrorCode;
using nmea::RejectReason;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTolerance = 1e-9;

// The test's own checksum: "$" + body + "*HH", independent of nmea::checksum.
std::string with_checksum(const std::string& body) {
  unsigned sum = 0;
  for (char c : body) sum ^= static_cast<unsigned char>(c);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X", sum);
  return "$" + body + tail;
}

struct Parsed {
  std::optional<nmea::HeadingSentence> heading;
  RejectReason reason{};
};
Parsed parse(const std::string& sentence, nmea::ParserOptions options = {}) {
  Parsed p;
  p.heading = nmea::parse_sentence(sentence, options, &p.reason);
  return p;
}

// Feeds a whole stream to a parser; returns the headings it produced.
std::vector<nmea::HeadingSentence> feed(nmea::HeadingParser& parser, std::string_view bytes) {
  std::vector<nmea::HeadingSentence> out;
  for (char c : bytes) {
    if (auto h = parser.push(static_cast<std::uint8_t>(c))) out.push_back(*h);
  }
  return out;
}

}  // namespace

// --- checksums and golden sentences ---------------------------------------------------------

TEST(NmeaChecksum, TheHandWorkedGoldenChecksumsAgreeWithTheTestsXorAndTheParsers) {
  EXPECT_EQ(with_checksum("HCHDM,238.5,M"), "$HCHDM,238.5,M*25");
  EXPECT_EQ(with_checksum("HEHDT,45.0,T"), "$HEHDT,45.0,T*1E");
  EXPECT_EQ(with_checksum("IIHDG,101.1,2.0,E,3.5,W"), "$IIHDG,101.1,2.0,E,3.5,W*5E");
  EXPECT_EQ(with_checksum("HCHDG,10.0,,,,"), "$HCHDG,10.0,,,,*73");
  EXPECT_EQ(nmea::checksum("HCHDM,238.5,M"), 0x25);
  EXPECT_EQ(nmea::checksum(""), 0x00);
}

TEST(NmeaParser, ParsesHdmWithItsTalker) {
  const auto p = parse("$HCHDM,238.5,M*25");
  ASSERT_TRUE(p.heading) << nmea::to_string(p.reason);
  EXPECT_EQ(p.heading->type, nmea::HeadingType::magnetic);
  EXPECT_EQ(p.heading->talker[0], 'H');
  EXPECT_EQ(p.heading->talker[1], 'C');
  EXPECT_DOUBLE_EQ(p.heading->heading_deg, 238.5);
  EXPECT_FALSE(p.heading->deviation_deg);
  EXPECT_FALSE(p.heading->variation_deg);
}

TEST(NmeaParser, ParsesHdt) {
  const auto p = parse("$HEHDT,45.0,T*1E");
  ASSERT_TRUE(p.heading) << nmea::to_string(p.reason);
  EXPECT_EQ(p.heading->type, nmea::HeadingType::true_north);
  EXPECT_EQ(std::string(p.heading->talker.data(), 2), "HE");
  EXPECT_DOUBLE_EQ(p.heading->heading_deg, 45.0);
}

TEST(NmeaParser, ParsesHdgWithEastPositiveDeviationAndWestNegativeVariation) {
  const auto p = parse("$IIHDG,101.1,2.0,E,3.5,W*5E");
  ASSERT_TRUE(p.heading) << nmea::to_string(p.reason);
  EXPECT_EQ(p.heading->type, nmea::HeadingType::sensor);
  EXPECT_EQ(std::string(p.heading->talker.data(), 2), "II");
  EXPECT_DOUBLE_EQ(p.heading->heading_deg, 101.1);
  ASSERT_TRUE(p.heading->deviation_deg);
  EXPECT_DOUBLE_EQ(*p.heading->deviation_deg, 2.0);
  ASSERT_TRUE(p.heading->variation_deg);
  EXPECT_DOUBLE_EQ(*p.heading->variation_deg, -3.5);
}

TEST(NmeaParser, HdgWithEmptyDeviationAndVariationHasNeither) {
  const auto p = parse("$HCHDG,10.0,,,,*73");
  ASSERT_TRUE(p.heading) << nmea::to_string(p.reason);
  EXPECT_DOUBLE_EQ(p.heading->heading_deg, 10.0);
  EXPECT_FALSE(p.heading->deviation_deg);
  EXPECT_FALSE(p.heading->variation_deg);
}

TEST(NmeaParser, AnyTalkerIdAndLowerCaseChecksumDigits) {
  for (const char* talker : {"GP", "HN", "TI", "AG"}) {
    const auto p = parse(with_checksum(std::string(talker) + "HDT,359.9,T"));
    ASSERT_TRUE(p.heading) << talker;
    EXPECT_EQ(std::string(p.heading->talker.data(), 2), talker);
  }
  EXPECT_TRUE(parse("$HEHDT,45.0,T*1e").heading);
}

// --- rejected sentences ---------------------------------------------------------------------

TEST(NmeaParser, ABadChecksumIsRejected) {
  EXPECT_EQ(parse("$HCHDM,238.5,M*26").reason, RejectReason::bad_checksum);
  EXPECT_EQ(parse("$HCHDM,238.5,M*ZZ").reason, RejectReason::bad_checksum);
  EXPECT_EQ(parse("$HCHDM,238.5,M*255").reason, RejectReason::bad_checksum);
  // One flipped digit in the heading: the checksum is what catches it.
  EXPECT_EQ(parse("$HCHDM,228.5,M*25").reason, RejectReason::bad_checksum);
}

TEST(NmeaParser, AMissingChecksumIsRejectedUnlessTheOptionAllowsIt) {
  const auto strict = parse("$HCHDM,238.5,M");
  EXPECT_FALSE(strict.heading);
  EXPECT_EQ(strict.reason, RejectReason::missing_checksum);
  nmea::ParserOptions lenient;
  lenient.accept_missing_checksum = true;
  const auto allowed = parse("$HCHDM,238.5,M", lenient);
  ASSERT_TRUE(allowed.heading);
  EXPECT_DOUBLE_EQ(allowed.heading->heading_deg, 238.5);
  // A checksum that is there is still checked.
  EXPECT_EQ(parse("$HCHDM,238.5,M*26", lenient).reason, RejectReason::bad_checksum);
}

TEST(NmeaParser, TruncatedSentencesAreRejected) {
  EXPECT_EQ(parse("$HCHDM,238.5,M*2").reason, RejectReason::truncated);
  EXPECT_EQ(parse("$HCHDM,238.5,M*").reason, RejectReason::truncated);
  EXPECT_EQ(parse(with_checksum("HCHDM,238.5")).reason, RejectReason::truncated);  // no unit field
  EXPECT_EQ(parse(with_checksum("HCHDM")).reason, RejectReason::truncated);
  EXPECT_EQ(parse(with_checksum("IIHDG,101.1,2.0,E")).reason, RejectReason::truncated);
}

TEST(NmeaParser, NonNumericAndOutOfRangeFieldsAreRejected) {
  EXPECT_EQ(parse("$HCHDM,abc,M*67").reason, RejectReason::bad_field);
  for (const char* body : {"HCHDM,nan,M", "HCHDM,inf,M", "HCHDM,1e2,M", "HCHDM,12.5x,M", "HCHDM,-1.0,M",
                           "HCHDM,360.5,M", "HCHDM,,M", "HCHDM,90.0,T", "HEHDT,90.0,M",
                           "IIHDG,101.1,2.0,N,3.5,W", "IIHDG,101.1,2.0,,3.5,W", "IIHDG,101.1,x,E,3.5,W",
                           "IIHDG,101.1,2.0,E,200.0,W"}) {
    const auto p = parse(with_checksum(body));
    EXPECT_FALSE(p.heading) << body;
    EXPECT_EQ(p.reason, RejectReason::bad_field) << body;
  }
}

// 360.0 is north, as some compasses send it: given as 0, every heading in [0, 360) (the
// NMEA fuzzer's first finding: the lenient parser handed out 360.0).
TEST(NmeaParser, AHeadingOf360IsNorthGivenAsZero) {
  for (const char* body : {"HCHDM,360,M", "HCHDM,360.0,M", "HEHDT,360.00,T"}) {
    const auto p = parse(with_checksum(body));
    ASSERT_TRUE(p.heading) << body;
    EXPECT_EQ(p.heading->heading_deg, 0.0) << body;
  }
  nmea::HeadingParser lenient({.accept_missing_checksum = true});
  std::optional<nmea::HeadingSentence> last;
  for (const char c : std::string("$IIHDM,360,\n")) {
    if (auto h = lenient.push(static_cast<std::uint8_t>(c))) last = h;
  }
  ASSERT_TRUE(last);
  EXPECT_EQ(last->heading_deg, 0.0);
}

TEST(NmeaParser, OtherSentencesAreUnknownTypeNotErrors) {
  EXPECT_EQ(parse(with_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,")).reason,
            RejectReason::unknown_type);
  EXPECT_EQ(parse(with_checksum("PKVHX,1,2")).reason, RejectReason::unknown_type);  // proprietary
  EXPECT_EQ(parse(with_checksum("HDM,1.0,M")).reason, RejectReason::unknown_type);  // no talker
  nmea::HeadingParser parser;
  feed(parser, with_checksum("GPRMC,,V,,,,,,,,,,N") + "\r\n");
  EXPECT_EQ(parser.rejected()[RejectReason::unknown_type], 1u);
  EXPECT_EQ(parser.rejected().errors(), 0u);
}

// --- the line assembler ---------------------------------------------------------------------

TEST(NmeaStream, GarbageAndLineNoiseBetweenSentencesAreSkipped) {
  nmea::HeadingParser parser;
  std::string stream;
  stream += std::string("\x00\xff\x13 garbage\r\n", 13);
  stream += "$HCHDM,238.5,M*25\r\n";
  stream += "~~noise~~";
  stream += "$HEHDT,45.0,T*1E\n";  // a bare LF ends a line too
  stream += "\r\n\r\n";
  const auto headings = feed(parser, stream);
  ASSERT_EQ(headings.size(), 2u);
  EXPECT_DOUBLE_EQ(headings[0].heading_deg, 238.5);
  EXPECT_DOUBLE_EQ(headings[1].heading_deg, 45.0);
  EXPECT_EQ(parser.accepted(), 2u);
  EXPECT_EQ(parser.rejected().errors(), 0u);
  EXPECT_EQ(parser.rejected().noise_bytes, 13u + 9u + 4u);
}

TEST(NmeaStream, ASentenceCutByTheNextIsTruncatedAndTheNextOneStillParses) {
  nmea::HeadingParser parser;
  const auto headings = feed(parser, "$HCHDM,23$HEHDT,45.0,T*1E\r\n");
  ASSERT_EQ(headings.size(), 1u);
  EXPECT_DOUBLE_EQ(headings[0].heading_deg, 45.0);
  EXPECT_EQ(parser.rejected()[RejectReason::truncated], 1u);
}

TEST(NmeaStream, AnOverLongLineIsDroppedAndCountedAndTheNextLineParses) {
  nmea::HeadingParser parser;
  const std::string too_long = "$HCHDM,238.5" + std::string(200, '0') + ",M*25\r\n";
  const auto headings = feed(parser, too_long + "$HCHDM,238.5,M*25\r\n");
  ASSERT_EQ(headings.size(), 1u);
  EXPECT_EQ(parser.rejected()[RejectReason::too_long], 1u);
  EXPECT_EQ(parser.rejected().errors(), 1u);
  // Exactly the limit still fits: pad the heading with leading zeros up to 82 characters.
  const std::string body_start = "HCHDM,";
  const std::string body_end = "238.5,M";
  const std::size_t zeros = nmea::kMaxSentenceLength - 1 - body_start.size() - body_end.size() - 3;
  const std::string at_limit = with_checksum(body_start + std::string(zeros, '0') + body_end);
  ASSERT_EQ(at_limit.size(), nmea::kMaxSentenceLength);
  EXPECT_EQ(feed(parser, at_limit + "\r\n").size(), 1u);
}

TEST(NmeaStream, ControlBytesInsideASentenceRejectIt) {
  nmea::HeadingParser parser;
  const auto headings = feed(parser, std::string("$HCHDM,23\x01""8.5,M*25\r\n$HEHDT,45.0,T*1E\r\n"));
  ASSERT_EQ(headings.size(), 1u);
  EXPECT_EQ(parser.rejected()[RejectReason::bad_character], 1u);
}

TEST(NmeaStream, EveryReasonIsCountedSeparately) {
  nmea::HeadingParser parser;
  std::string stream;
  stream += "$HCHDM,238.5,M*26\r\n";                   // bad checksum
  stream += "$HCHDM,238.5,M\r\n";                      // missing checksum
  stream += "$HCHDM,238.5,M*2\r\n";                    // truncated
  stream += with_checksum("HCHDM,abc,M") + "\r\n";     // bad field
  stream += with_checksum("GPGGA,1,2") + "\r\n";       // unknown type
  stream += "$HCHDM,238.5,M*25\r\n";                   // good
  EXPECT_EQ(feed(parser, stream).size(), 1u);
  const auto& counts = parser.rejected();
  EXPECT_EQ(counts[RejectReason::bad_checksum], 1u);
  EXPECT_EQ(counts[RejectReason::missing_checksum], 1u);
  EXPECT_EQ(counts[RejectReason::truncated], 1u);
  EXPECT_EQ(counts[RejectReason::bad_field], 1u);
  EXPECT_EQ(counts[RejectReason::unknown_type], 1u);
  EXPECT_EQ(counts.errors(), 4u);
}

TEST(NmeaStream, AParseLoopAllocatesNothing) {
  nmea::HeadingParser parser;
  const std::string stream = "$HCHDM,238.5,M*25\r\n$IIHDG,101.1,2.0,E,3.5,W*5E\r\njunk$HCHDM,238.5,M*26\r\n" +
                             std::string(100, 'x') + "$HEHDT,45.0,T*1E\r\n";
  std::size_t headings = 0;
  const auto before = touchline::testing::heap_allocations();
  for (int round = 0; round < 1000; ++round) {
    for (char c : stream) {
      if (parser.push(static_cast<std::uint8_t>(c))) ++headings;
    }
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_EQ(headings, 3000u);
  EXPECT_EQ(parser.rejected()[RejectReason::bad_checksum], 1000u);
}

// --- conversion to the field frame ----------------------------------------------------------

TEST(NmeaFieldHeading, CompassClockwiseFromNorthBecomesFieldCounterClockwiseFromX) {
  drivers::NmeaCompassConfig c;
  auto hdm = [](double deg) { return nmea::HeadingSentence{nmea::HeadingType::magnetic, {'H', 'C'}, deg, {}, {}}; };
  // North along the field's +y: facing north is +pi/2, facing east (090) is +x (0).
  c.north_offset_rad = kPi / 2;
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm(0.0), c), kPi / 2, kTolerance);
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm(90.0), c), 0.0, kTolerance);
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm(180.0), c), -kPi / 2, kTolerance);
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm(270.0), c), kPi, kTolerance);  // wrapped to (-pi, pi]
  // North along +x: the field heading is minus the compass heading.
  c.north_offset_rad = 0.0;
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm(90.0), c), -kPi / 2, kTolerance);
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm(238.5), c), hal::deg_to_rad(121.5), kTolerance);
  // North 30 degrees clockwise of -x (field heading 150 degrees), compass 200.
  c.north_offset_rad = hal::deg_to_rad(150.0);
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm(200.0), c), hal::deg_to_rad(-50.0), kTolerance);
}

TEST(NmeaFieldHeading, DeclinationIsAddedToMagneticHeadingsButNotToTrueOnes) {
  drivers::NmeaCompassConfig c;
  c.north_offset_rad = kPi / 2;
  c.declination_rad = hal::deg_to_rad(10.0);  // 10 degrees east
  const nmea::HeadingSentence hdm{nmea::HeadingType::magnetic, {'H', 'C'}, 80.0, {}, {}};
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm, c), 0.0, kTolerance);  // true 090
  const nmea::HeadingSentence hdt{nmea::HeadingType::true_north, {'H', 'E'}, 80.0, {}, {}};
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdt, c), hal::deg_to_rad(10.0), kTolerance);
}

TEST(NmeaFieldHeading, HdgUsesDeviationAndItsOwnVariationUnlessTheBoardOverrides) {
  drivers::NmeaCompassConfig c;
  c.north_offset_rad = 0.0;
  c.declination_rad = hal::deg_to_rad(5.0);
  // 101.1 + 2.0 E deviation - 3.5 W variation = 99.6 true.
  const nmea::HeadingSentence hdg{nmea::HeadingType::sensor, {'I', 'I'}, 101.1, 2.0, -3.5};
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdg, c), hal::deg_to_rad(-99.6), kTolerance);
  c.declination_overrides_variation = true;  // 101.1 + 2.0 + 5.0 = 108.1
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdg, c), hal::deg_to_rad(-108.1), kTolerance);
  c.declination_overrides_variation = false;
  const nmea::HeadingSentence no_variation{nmea::HeadingType::sensor, {'I', 'I'}, 101.1, {}, {}};
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(no_variation, c), hal::deg_to_rad(-106.1), kTolerance);
}

TEST(NmeaFieldHeading, TheHardIronOffsetIsSubtractedFromTheCompassHeading) {
  drivers::NmeaCompassConfig c;
  c.north_offset_rad = kPi / 2;
  c.hard_iron_offset_rad = hal::deg_to_rad(4.0);  // the sensor reads 4 degrees too far clockwise
  const nmea::HeadingSentence hdm{nmea::HeadingType::magnetic, {'H', 'C'}, 94.0, {}, {}};
  EXPECT_NEAR(drivers::NmeaCompass::field_heading(hdm, c), 0.0, kTolerance);
}

// --- the backend over a pseudo-terminal -----------------------------------------------------

namespace {

using touchline::testing::Pty;  // the test writes on the master what a compass would send

struct Rig {
  Pty pty;
  std::unique_ptr<drivers::NmeaCompass> compass;

  explicit Rig(drivers::NmeaCompassConfig config = {}) {
    drivers::SerialOptions options;
    options.path = pty.slave_path();
    options.baud = 4800;
    options.ftdi_latency_timer_ms = 0;
    compass = std::make_unique<drivers::NmeaCompass>(
        "compass",
        [options]() -> hal::Result<std::unique_ptr<hal::ByteTransport>> {
          auto port = drivers::SerialPort::open(options);
          if (!port) return port.error();
          return std::unique_ptr<hal::ByteTransport>(std::move(*port));
        },
        config);
    auto configured = compass->configure();
    EXPECT_TRUE(configured.ok()) << configured.error().message();
    auto started = compass->start();
    EXPECT_TRUE(started.ok()) << started.error().message();
  }

  // Reads until a heading comes (the pty hands bytes over from a kernel worker, so not
  // at once), or fails after `patience`.
  hal::Result<hal::CompassSample> read_heading(std::chrono::milliseconds patience = 1000ms) {
    const auto give_up = std::chrono::steady_clock::now() + patience;
    for (;;) {
      auto r = compass->read();
      if (r.ok() || r.error().code() != ErrorCode::timeout || std::chrono::steady_clock::now() > give_up) return r;
      std::this_thread::sleep_for(2ms);
    }
  }
};

}  // namespace

TEST(NmeaCompassPty, BeforeAnySentenceReadIsATimeout) {
  Rig rig;
  auto r = rig.compass->read();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), ErrorCode::timeout);
  EXPECT_THAT(std::string(r.error().message()), HasSubstr("no heading from"));
}

TEST(NmeaCompassPty, ConvertsHeadingsToTheFieldFrameForSeveralNorthOffsetsAndDeclinations) {
  struct Case {
    double north_offset_deg;
    double declination_deg;
    const char* sentence;
    double expected_field_deg;
  };
  const Case cases[] = {
      {90.0, 0.0, "$HCHDM,238.5,M*25\r\n", -148.5},  // 90 - 238.5
      {0.0, 0.0, "$HCHDM,238.5,M*25\r\n", 121.5},
      {90.0, 10.0, "$HCHDM,238.5,M*25\r\n", -158.5},  // true 248.5
      {-45.0, 10.0, "$HEHDT,45.0,T*1E\r\n", -90.0},   // HDT: no declination
      {0.0, 10.0, "$IIHDG,101.1,2.0,E,3.5,W*5E\r\n", -99.6},  // HDG's own variation wins
  };
  for (const auto& c : cases) {
    drivers::NmeaCompassConfig config;
    config.north_offset_rad = hal::deg_to_rad(c.north_offset_deg);
    config.declination_rad = hal::deg_to_rad(c.declination_deg);
    config.noise_std_rad = hal::deg_to_rad(1.0);
    Rig rig(config);
    rig.pty.write(c.sentence);
    auto r = rig.read_heading();
    ASSERT_TRUE(r.ok()) << c.sentence << ": " << r.error().message();
    EXPECT_NEAR(r->heading_rad, hal::wrap_angle(hal::deg_to_rad(c.expected_field_deg)), 1e-9) << c.sentence;
    EXPECT_NEAR(r->variance_rad2, hal::deg_to_rad(1.0) * hal::deg_to_rad(1.0), 1e-15);
    EXPECT_GT(r->stamp.ns, 0);
  }
}

TEST(NmeaCompassPty, TakesTheNewestOfSeveralSentencesAndCountsTheBadOnes) {
  Rig rig;
  rig.pty.write(with_checksum("HCHDM,10.0,M") + "\r\n" + "garbage" +
                "$HCHDM,238.5,M*26\r\n" + with_checksum("HCHDM,20.0,M") + "\r\n" + with_checksum("HCHDM,30.0,M") +
                "\r\n");
  // Wait until all three good ones are in, then the newest is the last.
  const auto give_up = std::chrono::steady_clock::now() + 1s;
  while (rig.compass->accepted() < 3 && std::chrono::steady_clock::now() < give_up) {
    (void)rig.compass->read();
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_EQ(rig.compass->accepted(), 3u);
  auto r = rig.compass->read();
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_NEAR(r->heading_rad, hal::deg_to_rad(-30.0), 1e-9);
  EXPECT_EQ(rig.compass->rejected()[RejectReason::bad_checksum], 1u);
  EXPECT_EQ(rig.compass->rejected().noise_bytes, 7u);
  // No newer sentence: the same sample again, same stamp.
  auto again = rig.compass->read();
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->stamp, r->stamp);
}

TEST(NmeaCompassPty, AHeadingOlderThanStaleAfterIsATimeoutUntilANewOneComes) {
  drivers::NmeaCompassConfig config;
  config.stale_after = 100ms;
  Rig rig(config);
  rig.pty.write("$HEHDT,45.0,T*1E\r\n");
  auto fresh = rig.read_heading();
  ASSERT_TRUE(fresh.ok()) << fresh.error().message();
  std::this_thread::sleep_for(150ms);
  auto stale = rig.compass->read();
  ASSERT_FALSE(stale.ok());
  EXPECT_EQ(stale.error().code(), ErrorCode::timeout);
  EXPECT_THAT(std::string(stale.error().message()), HasSubstr("compass: no heading for"));
  EXPECT_GE(rig.compass->health().counters.timeouts, 1u);
  EXPECT_NE(rig.compass->health().state, hal::HealthState::ok);
  rig.pty.write("$HCHDM,238.5,M*25\r\n");
  auto recovered = rig.read_heading();
  ASSERT_TRUE(recovered.ok()) << recovered.error().message();
  EXPECT_NEAR(recovered->heading_rad, hal::deg_to_rad(121.5), 1e-9);
}

TEST(NmeaCompassPty, AClosedMasterIsDisconnectedAndReopenIsNotHammered) {
  drivers::NmeaCompassConfig config;
  config.reopen_interval = 500ms;
  Rig rig(config);
  rig.pty.write("$HEHDT,45.0,T*1E\r\n");
  ASSERT_TRUE(rig.read_heading().ok());
  rig.pty.close_master();
  auto lost = rig.compass->read();
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code(), ErrorCode::disconnected);
  EXPECT_THAT(std::string(lost.error().message()), HasSubstr(rig.pty.slave_path()));
  EXPECT_EQ(rig.compass->health().state, hal::HealthState::failed);
  // Straight after: no reopen attempt yet, still disconnected, and it says when it will try.
  auto again = rig.compass->read();
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code(), ErrorCode::disconnected);
  EXPECT_THAT(std::string(again.error().message()), HasSubstr("next reopen in"));
  // After the interval it tries; the pty is gone for good, so that fails as disconnected too.
  std::this_thread::sleep_for(550ms);
  auto retried = rig.compass->read();
  ASSERT_FALSE(retried.ok());
  EXPECT_EQ(retried.error().code(), ErrorCode::disconnected);
  EXPECT_THAT(std::string(retried.error().message()), ::testing::Not(HasSubstr("next reopen in")));
  EXPECT_EQ(rig.compass->reopens(), 0u);
}

// --- the backend over an in-memory line with a hand-driven clock ----------------------------

namespace {

// A ByteTransport the test drives: bytes to deliver, a clock it sets, and a plug it pulls.
class ScriptedLine final : public hal::ByteTransport {
 public:
  struct State {
    std::string pending;
    hal::Timestamp now = hal::Timestamp::from_seconds(10.0);
    bool plugged = true;
    int reopen_attempts = 0;
  };
  explicit ScriptedLine(std::shared_ptr<State> state) : state_(std::move(state)) {}

  hal::Result<void> write_all(std::span<const std::uint8_t>) override { return hal::ok(); }
  hal::Result<std::size_t> read_some(std::span<std::uint8_t> into, hal::Timestamp) override {
    if (!state_->plugged) return hal::Error(ErrorCode::disconnected, "scripted", "unplugged");
    if (state_->pending.empty()) return hal::Error(ErrorCode::timeout, "scripted", "nothing");
    const std::size_t n = std::min(into.size(), state_->pending.size());
    std::memcpy(into.data(), state_->pending.data(), n);
    state_->pending.erase(0, n);
    return n;
  }
  void discard_input() override { state_->pending.clear(); }
  hal::Timestamp now() const override { return state_->now; }
  std::uint32_t baud_rate() const override { return 4800; }
  hal::Result<void> reopen() override {
    ++state_->reopen_attempts;
    if (!state_->plugged) return hal::Error(ErrorCode::disconnected, "scripted", "still unplugged");
    return hal::ok();
  }
  std::string_view describe() const override { return "scripted"; }

 private:
  std::shared_ptr<State> state_;
};

}  // namespace

TEST(NmeaCompassScripted, StaleAfterIsExactOnTheTransportsClockAndReopenRecoversAtMostEveryInterval) {
  auto line = std::make_shared<ScriptedLine::State>();
  drivers::NmeaCompassConfig config;
  config.north_offset_rad = kPi / 2;
  drivers::NmeaCompass compass(
      "compass", [line]() -> hal::Result<std::unique_ptr<hal::ByteTransport>> {
        return std::unique_ptr<hal::ByteTransport>(std::make_unique<ScriptedLine>(line));
      },
      config);
  ASSERT_TRUE(compass.configure().ok());
  ASSERT_TRUE(compass.start().ok());

  line->pending = with_checksum("HCHDM,90.0,M") + "\r\n";
  auto first = compass.read();
  ASSERT_TRUE(first.ok()) << first.error().message();
  EXPECT_NEAR(first->heading_rad, 0.0, 1e-12);
  EXPECT_EQ(first->stamp, line->now);

  line->now += 500ms;  // exactly stale_after: still good
  EXPECT_TRUE(compass.read().ok());
  line->now += 112ms;
  auto stale = compass.read();
  ASSERT_FALSE(stale.ok());
  EXPECT_EQ(stale.error().code(), ErrorCode::timeout);
  EXPECT_EQ(stale.error().message(), "compass: no heading for 612 ms");

  line->plugged = false;
  auto lost = compass.read();
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code(), ErrorCode::disconnected);
  EXPECT_EQ(lost.error().message(), "compass: scripted: unplugged");
  line->now += 200ms;
  EXPECT_EQ(compass.read().error().message(), "compass: scripted lost; next reopen in 300 ms");
  EXPECT_EQ(line->reopen_attempts, 0);
  line->now += 300ms;
  EXPECT_EQ(compass.read().error().code(), ErrorCode::disconnected);  // tried, still unplugged
  EXPECT_EQ(line->reopen_attempts, 1);
  line->now += 100ms;
  EXPECT_EQ(compass.read().error().code(), ErrorCode::disconnected);  // too soon to try again
  EXPECT_EQ(line->reopen_attempts, 1);

  line->plugged = true;
  line->now += 400ms;
  line->pending = with_checksum("HEHDT,180.0,T") + "\r\n";
  auto back = compass.read();
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(line->reopen_attempts, 2);
  EXPECT_EQ(compass.reopens(), 1u);
  EXPECT_NEAR(back->heading_rad, -kPi / 2, 1e-12);

  // The steady path, a sentence per read, allocates nothing.
  const std::string sentence = with_checksum("HCHDM,45.0,M") + "\r\n";
  line->pending.reserve(4 * sentence.size());
  int good = 0;
  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 100; ++i) {
    line->pending.assign(sentence);
    line->now += 10ms;
    if (compass.read().ok()) ++good;
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_EQ(good, 100);
}
