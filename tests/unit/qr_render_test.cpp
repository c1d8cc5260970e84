// A rendered QR landmark is a real QR code: zbar decodes it to its payload from 1 m (the
// SanBot front camera reads codes at about that distance).

#include <gtest/gtest.h>
#include <zbar.h>

#include <numbers>
#include <vector>

#include "touchline/hal/camera_model.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/scene_renderer.hpp"

namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace field = touchline::field;

namespace {
const std::string kPayload = "id=3;x=1.25;y=-0.40;yaw=90.0;size=0.165";

std::string decode_view(double distance, double view_angle_rad, double code_yaw_rad) {
  field::Field f;
  f.length_m = 10.0;
  f.width_m = 10.0;
  f.walls.push_back({{distance + 0.2, -3.0}, {distance + 0.2, 3.0}, 2.0, {200, 200, 200}});  // behind it
  f.coded_landmarks.push_back({"L3", kPayload, {distance, 0.0, 0.3}, code_yaw_rad, 0.165});
  const auto k = hal::CameraIntrinsics::from_fov(640, 480, hal::deg_to_rad(45.0));
  mocks::SceneRenderer r(f, k);
  std::vector<std::uint8_t> rgb(640 * 480 * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  r.render(mocks::camera_pose({0.0, 0.0, view_angle_rad}, {0.0, 0.3}, 0.0, 0.0), no_ball, rgb);
  std::vector<unsigned char> grey(640 * 480);
  for (std::size_t i = 0; i < grey.size(); ++i) {
    grey[i] = static_cast<unsigned char>((rgb[3 * i] * 77 + rgb[3 * i + 1] * 150 + rgb[3 * i + 2] * 29) >> 8);
  }
  zbar::zbar_image_scanner_t* scanner = zbar::zbar_image_scanner_create();
  zbar::zbar_image_scanner_set_config(scanner, zbar::ZBAR_QRCODE, zbar::ZBAR_CFG_ENABLE, 1);
  zbar::zbar_image_t* image = zbar::zbar_image_create();
  zbar::zbar_image_set_format(image, zbar_fourcc('Y', '8', '0', '0'));
  zbar::zbar_image_set_size(image, 640, 480);
  zbar::zbar_image_set_data(image, grey.data(), grey.size(), nullptr);
  std::string decoded;
  if (zbar::zbar_scan_image(scanner, image) > 0) {
    decoded = zbar::zbar_symbol_get_data(zbar::zbar_image_first_symbol(image));
  }
  zbar::zbar_image_destroy(image);
  zbar::zbar_image_scanner_destroy(scanner);
  return decoded;
}
}  // namespace

TEST(QrLandmark, DecodesToItsPayloadAtOneMetre) {
  EXPECT_EQ(decode_view(1.0, 0.0, std::numbers::pi), kPayload);  // facing the camera
}

TEST(QrLandmark, DecodesSeenObliquely) {
  // The camera 15 degrees off the code's normal (the SanBot's front camera field of view).
  EXPECT_EQ(decode_view(1.0, 0.0, std::numbers::pi + hal::deg_to_rad(15.0)), kPayload);
}

TEST(QrLandmark, TheBackOfTheCodeIsBlank) {
  EXPECT_EQ(decode_view(1.0, 0.0, 0.0), "");  // printed side facing away from the camera
}

TEST(QrLandmark, IsPrintedTheRightWayRound) {
  // Decoders read a code at any rotation (and some mirrored), so check the picture itself:
  // seen head-on, the three finder patterns (dark 3 x 3 core, light ring, dark ring) sit at
  // the top-left, top-right and bottom-left; the bottom-right corner has none.
  field::Field f;
  f.length_m = 10.0;
  f.width_m = 10.0;
  const double size = 0.165;
  f.coded_landmarks.push_back({"L3", kPayload, {1.0, 0.0, 0.3}, std::numbers::pi, size});
  const auto k = hal::CameraIntrinsics::from_fov(640, 480, hal::deg_to_rad(45.0));
  mocks::SceneRenderer r(f, k);
  std::vector<std::uint8_t> rgb(640 * 480 * 3);
  mocks::SceneBall no_ball;
  no_ball.visible = false;
  const auto pose = mocks::camera_pose({0.0, 0.0, 0.0}, {0.0, 0.3}, 0.0, 0.0);
  r.render(pose, no_ball, rgb);
  // The code's module grid in the image: its square spans size_m at 1 m (ahead, level).
  const int modules = 29;  // this payload needs version 3
  const double module_px = k.fx * size / 1.0 / modules;
  const double left = k.cx - k.fx * size / 2.0, top = k.cy - k.fy * size / 2.0;
  auto dark = [&](double mx, double my) {  // the module at (column, row) from the top-left
    const int u = static_cast<int>(std::lround(left + (mx + 0.5) * module_px));
    const int v = static_cast<int>(std::lround(top + (my + 0.5) * module_px));
    return rgb[(static_cast<std::size_t>(v) * 640 + u) * 3] < 100;
  };
  auto finder_at = [&](double cx, double cy) {  // centre module of a 7 x 7 finder
    return dark(cx, cy) && dark(cx - 1, cy) && dark(cx + 1, cy) && !dark(cx - 2, cy) && !dark(cx + 2, cy) &&
           dark(cx - 3, cy) && dark(cx + 3, cy) && !dark(cx, cy - 2) && !dark(cx, cy + 2);
  };
  EXPECT_TRUE(finder_at(3, 3));
  EXPECT_TRUE(finder_at(modules - 4, 3));
  EXPECT_TRUE(finder_at(3, modules - 4));
  EXPECT_FALSE(finder_at(modules - 4, modules - 4));
}
