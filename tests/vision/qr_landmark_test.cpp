// QR landmarks: the TL1 payload format (parsing, every kind of rejection, the field's own
// codes) and reading rendered codes with zxing-cpp at 1 to 3 m (issue #8's threshold), in
// the whole frame and in the column a bearing gives, with the corners against the
// renderer's ground truth.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "qr_frames.hpp"
#include "touchline/boards/board.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/landmark_payload.hpp"
#include "touchline/vision/qr_corner_refinement.hpp"
#include "touchline/vision/qr_landmark.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;
namespace vision = touchline::vision;
namespace test = touchline::test;

namespace {

vision::PayloadLimits open_limits() { return {}; }

std::string with_crc(const std::string& body) {
  char crc[4];
  std::snprintf(crc, sizeof crc, "*%02X", vision::payload_crc8(body));
  return body + crc;
}

TEST(LandmarkPayload, Crc8IsSmbus) {
  // The CRC-8/SMBUS check value (the CRC of "123456789").
  EXPECT_EQ(vision::payload_crc8("123456789"), 0xF4);
}

TEST(LandmarkPayload, ParsesEveryField) {
  const auto r = vision::parse_payload(with_crc("TL1;id=7;x=1.250;y=-0.400;th=90;s=0.150"), open_limits());
  ASSERT_TRUE(r.payload) << vision::describe(r.error);
  EXPECT_EQ(r.payload->id, 7);
  EXPECT_DOUBLE_EQ(r.payload->x_m, 1.25);
  EXPECT_DOUBLE_EQ(r.payload->y_m, -0.4);
  EXPECT_NEAR(r.payload->facing_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_DOUBLE_EQ(r.payload->size_m, 0.15);
}

TEST(LandmarkPayload, NormalisesTheHeading) {
  auto th = [](const char* deg) {
    return vision::parse_payload(with_crc(std::string("TL1;id=1;x=0;y=0;th=") + deg + ";s=0.1"), open_limits())
        .payload.value()
        .facing_rad;
  };
  EXPECT_NEAR(th("270"), -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(th("-180"), std::numbers::pi, 1e-12);
  EXPECT_NEAR(th("180"), std::numbers::pi, 1e-12);
  EXPECT_NEAR(th("-360"), 0.0, 1e-12);
  EXPECT_NEAR(th("-120.5"), hal::deg_to_rad(-120.5), 1e-12);
}

TEST(LandmarkPayload, FormatsWhatItParses) {
  const vision::LandmarkPayload p{42, -2.4, 0.805, hal::deg_to_rad(-120.0), 0.165};
  const std::string text = vision::format_payload(p);
  EXPECT_EQ(text.substr(0, text.size() - 3), "TL1;id=42;x=-2.400;y=0.805;th=-120;s=0.165");
  const auto r = vision::parse_payload(text, open_limits());
  ASSERT_TRUE(r.payload);
  EXPECT_EQ(r.payload->id, 42);
  EXPECT_DOUBLE_EQ(r.payload->x_m, -2.4);
  EXPECT_NEAR(r.payload->facing_rad, p.facing_rad, 1e-12);
}

struct Malformed {
  std::string text;
  vision::PayloadError error;
};

TEST(LandmarkPayload, RejectsMalformedWithTheReason) {
  using E = vision::PayloadError;
  const std::string good = "TL1;id=7;x=1.250;y=-0.400;th=90;s=0.150";
  const Malformed cases[] = {
      {"", E::not_ours},
      {"http://example.com/", E::not_ours},
      {with_crc("TL2;id=7;x=1;y=1;th=0;s=0.1"), E::not_ours},
      {"tl1;id=7;x=1;y=1;th=0;s=0.1*00", E::not_ours},
      {good, E::bad_checksum},                                      // no CRC
      {good + "*00", E::bad_checksum},                              // wrong CRC
      {with_crc(good).substr(0, with_crc(good).size() - 1), E::bad_checksum},  // one digit
      {good + "*" + [&] {  // right CRC in lower case
         char c[3];
         std::snprintf(c, sizeof c, "%02x", vision::payload_crc8(good));
         return std::string(c);
       }(), E::bad_checksum},
      {with_crc("TL1;id=7;x=1.250;y=-0.400;th=90"), E::bad_field},            // s missing
      {with_crc("TL1;id=7;y=-0.400;x=1.250;th=90;s=0.150"), E::bad_field},    // out of order
      {with_crc("TL1;id=7;x=1.250;x=1.250;y=-0.400;th=90;s=0.150"), E::bad_field},  // repeated
      {with_crc(good + ";"), E::bad_field},                                    // trailing separator
      {with_crc(good + ";z=3"), E::bad_field},                                 // unknown field
      {with_crc("TL1;id=7;x=1.250;y=-0.400;heading=90;s=0.150"), E::bad_field},
      {with_crc("TL1;id=7;x=;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=1e3;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=inf;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=nan;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=+1;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=1.2.3;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=1.;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=.5;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=-;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7;x=1 ;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=7.5;x=1;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=-7;x=1;y=-0.400;th=90;s=0.150"), E::bad_number},
      {with_crc("TL1;id=12345;x=1;y=-0.400;th=90;s=0.150"), E::out_of_range},
      {with_crc("TL1;id=7;x=1000.5;y=-0.400;th=90;s=0.150"), E::out_of_range},
      {with_crc("TL1;id=7;x=1;y=-0.400;th=361;s=0.150"), E::out_of_range},
      {with_crc("TL1;id=7;x=1;y=-0.400;th=90;s=0.010"), E::out_of_range},
      {with_crc("TL1;id=7;x=1;y=-0.400;th=90;s=2.5"), E::out_of_range},
      {with_crc("TL1;id=7;x=1;y=-0.400;th=90;s=1234567890123"), E::bad_number},  // 13 characters
      {with_crc("TL1;id=7;x=1;y=-0.400;th=90;s=0.150" + std::string(80, '0')), E::too_long},
  };
  for (const auto& c : cases) {
    const auto r = vision::parse_payload(c.text, open_limits());
    EXPECT_FALSE(r.payload) << c.text;
    EXPECT_EQ(r.error, c.error) << c.text << ": got '" << vision::describe(r.error) << "'";
  }
}

TEST(LandmarkPayload, RejectsWhatThisWorldCannotHold) {
  vision::PayloadLimits limits;
  limits.half_length_m = 2.4;
  limits.half_width_m = 3.025;
  limits.margin_m = 0.05;
  auto error = [&](const char* body) { return vision::parse_payload(with_crc(body), limits).error; };
  using E = vision::PayloadError;
  EXPECT_EQ(error("TL1;id=7;x=2.440;y=0;th=0;s=0.165"), E::none);         // on the outer wall
  EXPECT_EQ(error("TL1;id=7;x=2.460;y=0;th=0;s=0.165"), E::implausible);  // beyond it
  EXPECT_EQ(error("TL1;id=7;x=0;y=-3.080;th=0;s=0.165"), E::implausible);
  EXPECT_EQ(error("TL1;id=7;x=0;y=0;th=0;s=0.040"), E::implausible);      // smaller than min_size_m
  EXPECT_EQ(error("TL1;id=7;x=0;y=0;th=0;s=0.600"), E::implausible);      // larger than max_size_m
}

TEST(LandmarkPayload, TheSanbotFieldsCodesCarryTheirOwnPoses) {
  const field::Field f = touchline::boards::load_field(TOUCHLINE_SOURCE_DIR "/boards/fields/sanbot-home.toml");
  ASSERT_EQ(f.coded_landmarks.size(), 7u);
  const vision::PayloadLimits limits{f.length_m / 2, f.width_m / 2, 0.05, 0.05, 0.5};
  for (const auto& c : f.coded_landmarks) {
    const auto r = vision::parse_payload(c.payload, limits);
    ASSERT_TRUE(r.payload) << c.id << ": " << c.payload << ": " << vision::describe(r.error);
    EXPECT_EQ("L" + std::to_string(r.payload->id), c.id);
    EXPECT_NEAR(r.payload->x_m, c.center[0], 1e-9) << c.id;
    EXPECT_NEAR(r.payload->y_m, c.center[1], 1e-9) << c.id;
    EXPECT_NEAR(std::remainder(r.payload->facing_rad - c.facing_rad, 2 * std::numbers::pi), 0.0, 1e-9) << c.id;
    EXPECT_NEAR(r.payload->size_m, c.size_m, 1e-9) << c.id;
  }
}

// ---- Reading rendered codes ------------------------------------------------------------

// A camera 0.3 m up looking along +x at a wall carrying 0.165 m codes (the SanBot size) at
// the camera's height: 640 x 480 with a 45 degree field of view, or the SanBot front
// camera's 1280 x 1024 (sec. 3; its field of view is not given: 60 degrees chosen).
struct Scene {
  field::Field f;
  hal::CameraIntrinsics k;
  mocks::CameraPose pose;
  test::YuyvFrame frame;
};

field::CodedLandmark code_at(int id, double x, double y, double facing_rad, const std::string& payload = {}) {
  field::CodedLandmark c{"L" + std::to_string(id), payload, {x, y, 0.3}, facing_rad, 0.165};
  if (c.payload.empty()) c.payload = vision::format_payload({id, x, y, facing_rad, 0.165});
  return c;
}

const hal::CameraIntrinsics kVga = hal::CameraIntrinsics::from_fov(640, 480, hal::deg_to_rad(45.0));
const hal::CameraIntrinsics kSanbotFront = hal::CameraIntrinsics::from_fov(1280, 1024, hal::deg_to_rad(60.0));

Scene render(std::vector<field::CodedLandmark> codes, double wall_x, const hal::Pose2& robot, std::uint64_t seed,
             const hal::CameraIntrinsics& k = kVga, bool jitter = false) {
  Scene s;
  s.k = k;
  s.f.length_m = 20.0;
  s.f.width_m = 20.0;
  s.f.walls.push_back({{wall_x + 0.01, -5.0}, {wall_x + 0.01, 5.0}, 2.0, {200, 200, 200}});
  s.f.coded_landmarks = std::move(codes);
  mocks::SceneRenderer r(s.f, s.k);
  if (jitter) r.set_pixel_jitter(seed);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(k.width) * k.height * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  s.pose = mocks::camera_pose(robot, {0.0, 0.3}, 0.0, 0.0);
  r.render(s.pose, no_ball, rgb);
  s.frame = test::to_yuyv(rgb, k.width, k.height, 2.0, seed);
  return s;
}

double max_corner_error(const vision::QrLandmark& l, const std::array<hal::Pixel, 4>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    worst = std::max(worst, std::hypot(l.corners[i][0] - truth[i][0], l.corners[i][1] - truth[i][1]));
  }
  return worst;
}

TEST(QrLandmarkReader, ReadsThePayloadFromOneToThreeMetres) {
  // Through the SanBot front camera's 1280 x 1024, a code whose payload is as long as the
  // field's longest (45 bytes: QR version 4, 33 modules; at 3 m a module is 1.85 px), head-on
  // and with the robot turned 10 degrees either way (the code then 10 degrees off the axis
  // and seen 10 degrees off its normal). Every view must read, corners within 2 px (measured
  // over all of this file's reads: at most 1.3 px, mean under 0.15 px per axis).
  int read = 0, tried = 0;
  for (const double d : {1.0, 1.5, 2.0, 2.5, 3.0}) {
    for (const double turn_deg : {0.0, 10.0, -10.0}) {
      ++tried;
      const auto code = code_at(222, d, -0.525, std::numbers::pi);
      ASSERT_EQ(code.payload.size(), 45u) << code.payload;
      const Scene s = render({code}, d, {0.0, -0.525, hal::deg_to_rad(turn_deg)}, 11 + tried, kSanbotFront);
      vision::QrLandmarkReader reader({});
      std::array<vision::QrLandmark, 4> out;
      const std::size_t n = reader.read(s.frame.view(), out);
      EXPECT_EQ(n, 1u) << "at " << d << " m, turned " << turn_deg << " deg";
      if (n != 1) continue;
      ++read;
      EXPECT_EQ(out[0].payload.id, 222);
      EXPECT_NEAR(out[0].payload.x_m, d, 1e-9);
      EXPECT_NEAR(out[0].payload.y_m, -0.525, 1e-9);
      EXPECT_NEAR(out[0].payload.size_m, 0.165, 1e-9);
      const auto truth = test::projected_corners(code, s.pose, s.k);
      EXPECT_LT(max_corner_error(out[0], truth), 2.0) << "at " << d << " m, turned " << turn_deg << " deg";
      EXPECT_EQ(reader.stats().accepted, 1u);
    }
  }
  EXPECT_EQ(read, tried);
}

TEST(QrLandmarkReader, ReadsAShortPayloadAtThreeMetresInVga) {
  // 640 x 480, 45 degrees: a 42-byte payload (version 3, 29 modules, 1.47 px each at 3 m)
  // still reads, corners within 2 px of the renderer's truth.
  for (const double d : {1.0, 2.0, 3.0}) {
    const auto code = code_at(7, d, 0.0, std::numbers::pi);
    ASSERT_EQ(code.payload.size(), 42u) << code.payload;
    const Scene s = render({code}, d, {0.0, 0.0, 0.0}, 21);
    vision::QrLandmarkReader reader({});
    std::array<vision::QrLandmark, 4> out;
    ASSERT_EQ(reader.read(s.frame.view(), out), 1u) << "at " << d << " m";
    EXPECT_LT(max_corner_error(out[0], test::projected_corners(code, s.pose, s.k)), 2.0) << "at " << d << " m";
  }
}

TEST(QrLandmarkReader, ReadsOnlyTheRegionABearingGives) {
  // Two codes 2 m ahead, one 0.5 m to the left and one 0.5 m to the right.
  const auto left = code_at(1, 2.0, 0.5, std::numbers::pi);
  const auto right = code_at(2, 2.0, -0.5, std::numbers::pi);
  const Scene s = render({left, right}, 2.0, {0.0, 0.0, 0.0}, 5);
  vision::QrLandmarkReader reader({});
  std::array<vision::QrLandmark, 4> out;
  EXPECT_EQ(reader.read(s.frame.view(), out), 2u);

  // The bearing of the right code, as the omnidirectional camera would give it, +-4 degrees.
  const double bearing = std::atan2(-0.5, 2.0);
  const auto region = vision::region_for_bearing(s.k, bearing, hal::deg_to_rad(4.0));
  ASSERT_TRUE(region);
  EXPECT_GT(region->left, 320);  // right of the centre
  ASSERT_EQ(reader.read(s.frame.view(), out, region), 1u);
  EXPECT_EQ(out[0].payload.id, 2);
  // Corners in the whole frame's coordinates, not the region's.
  EXPECT_LT(max_corner_error(out[0], test::projected_corners(right, s.pose, s.k)), 2.0);

  // Where there is no code, nothing.
  EXPECT_EQ(reader.read(s.frame.view(), out, vision::region_for_bearing(s.k, 0.0, hal::deg_to_rad(3.0))), 0u);
  // A bearing behind the camera's field of view.
  EXPECT_FALSE(vision::region_for_bearing(s.k, hal::deg_to_rad(60.0), hal::deg_to_rad(5.0)));
}

TEST(QrLandmarkReader, DropsAndCountsRejectedPayloads) {
  // Three codes: ours, one with a broken checksum, one that is no landmark at all.
  const auto good = code_at(3, 1.5, 0.0, std::numbers::pi);
  auto bad_crc = code_at(4, 1.5, 0.35, std::numbers::pi, "TL1;id=4;x=1.500;y=0.350;th=180;s=0.165*00");
  auto stranger = code_at(5, 1.5, -0.35, std::numbers::pi, "https://example.org/menu");
  const Scene s = render({good, bad_crc, stranger}, 1.5, {0.0, 0.0, 0.0}, 9);
  vision::QrLandmarkReader reader({});
  std::array<vision::QrLandmark, 4> out;
  ASSERT_EQ(reader.read(s.frame.view(), out), 1u);
  EXPECT_EQ(out[0].payload.id, 3);
  EXPECT_EQ(reader.stats().decoded, 3u);
  EXPECT_EQ(reader.stats().accepted, 1u);
  EXPECT_EQ(reader.stats().rejected[static_cast<std::size_t>(vision::PayloadError::bad_checksum)], 1u);
  EXPECT_EQ(reader.stats().rejected[static_cast<std::size_t>(vision::PayloadError::not_ours)], 1u);
  EXPECT_NE(reader.last_rejection(), nullptr);
}

TEST(QrLandmarkReader, RejectsFramesItCannotRead) {
  vision::QrLandmarkReader reader({});
  std::array<vision::QrLandmark, 1> out;
  std::vector<std::byte> bytes(16);
  hal::FrameView mjpeg;
  mjpeg.data = bytes;
  mjpeg.width = 640;
  mjpeg.height = 480;
  mjpeg.pixel_format = hal::PixelFormat::mjpeg;
  EXPECT_EQ(reader.read(mjpeg, out), 0u);
  hal::FrameView short_yuyv = mjpeg;  // claims more rows than it holds
  short_yuyv.pixel_format = hal::PixelFormat::yuyv;
  short_yuyv.stride_bytes = 1280;
  EXPECT_EQ(reader.read(short_yuyv, out), 0u);
  EXPECT_EQ(reader.unreadable_frames(), 2u);
}

TEST(QrLandmarkReader, ReportsNoMoreThanItHasRoomFor) {
  const Scene s = render({code_at(1, 2.0, 0.5, std::numbers::pi), code_at(2, 2.0, -0.5, std::numbers::pi)}, 2.0,
                         {0.0, 0.0, 0.0}, 3);
  vision::QrLandmarkReader reader({});
  std::array<vision::QrLandmark, 1> out;
  EXPECT_EQ(reader.read(s.frame.view(), out), 1u);
  EXPECT_EQ(reader.stats().accepted, 2u);  // both counted
}

}  // namespace

// Sub-pixel corners (qr_corner_refinement.hpp) on frames whose pixels each sample the
// scene at a seeded point within them (as a sensor integrates; a renderer sampling pixel
// centres puts every upright edge on a whole pixel). From 1 to 2 m, head-on and turned 10
// degrees either way: every corner within 0.5 px of the truth, 0.12 px on average (measured:
// 0.41 px at worst, at 1 m; the decoder's own are whole pixels, 0.5 px off or more).
// At 2.5 m a module is 2.2 px, and the decoder's corners are kept: refined, they were off
// by up to 3.8 px there.
TEST(QrCornerRefinement, FindsTheCornersToAFifthOfAPixelFromOneToTwoMetres) {
  double sum = 0.0;
  int corners = 0;
  for (const double d : {1.0, 1.5, 2.0}) {
    for (const double turn_deg : {0.0, 10.0, -10.0}) {
      const auto code = code_at(222, d, -0.525, std::numbers::pi);
      const Scene s = render({code}, d, {0.0, -0.525, hal::deg_to_rad(turn_deg)}, 11, kSanbotFront, true);
      vision::QrLandmarkReader reader({});
      std::array<vision::QrLandmark, 4> out;
      ASSERT_EQ(reader.read(s.frame.view(), out), 1u);
      EXPECT_EQ(reader.stats().refined, 1u) << "at " << d << " m, turned " << turn_deg << " deg";
      const auto truth = test::projected_corners(code, s.pose, s.k);
      for (std::size_t i = 0; i < 4; ++i) {
        const double e = std::hypot(out[0].corners[i][0] - truth[i][0], out[0].corners[i][1] - truth[i][1]);
        EXPECT_LT(e, 0.5) << "corner " << i << " at " << d << " m, turned " << turn_deg << " deg";
        sum += e;
        ++corners;
      }
    }
  }
  EXPECT_LT(sum / corners, 0.2);
  const auto far = code_at(222, 2.5, -0.525, std::numbers::pi);
  const Scene s = render({far}, 2.5, {0.0, -0.525, 0.0}, 11, kSanbotFront, true);
  vision::QrLandmarkReader reader({});
  std::array<vision::QrLandmark, 4> out;
  ASSERT_EQ(reader.read(s.frame.view(), out), 1u);
  EXPECT_EQ(reader.stats().refined, 0u);
  EXPECT_LT(max_corner_error(out[0], test::projected_corners(far, s.pose, s.k)), 2.0);
}

TEST(QrCornerRefinement, RefusesAnImageWithoutACode) {
  std::vector<std::uint8_t> grey(200 * 200, 128);
  const vision::LumaImage image{grey.data(), 200, 200, 200, 1};
  const std::array<hal::Pixel, 4> square = {{{50, 50}, {150, 50}, {150, 150}, {50, 150}}};
  EXPECT_FALSE(vision::refine_qr_corners(image, square).has_value());
  EXPECT_FALSE(vision::refine_qr_corners({nullptr, 0, 0, 0, 1}, square).has_value());
}
