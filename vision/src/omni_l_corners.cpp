#include "touchline/vision/omni_l_corners.hpp"

#include <cmath>
#include <span>
#include <utility>

#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

OmniLCornerStage::OmniLCornerStage(const hal::OmniIntrinsics& camera, double viewpoint_height_m, ColourTable table,
                                   ColourClass line_class, OmniLCornerConfig config)
    : camera_(camera),
      view_(camera, viewpoint_height_m, config.floor),
      table_(std::move(table)),
      line_class_(line_class),
      floor_(config.floor.cells, config.floor.cells),
      detector_(config.floor.cells, config.floor.cells, config.corners) {}

void OmniLCornerStage::process(const hal::FrameView& frame, OmniPercepts& out) {
  ++frames_;
  out.sequence = frame.sequence;
  out.capture_time = frame.capture_time;
  out.corner_count = 0;
  out.processed = frame.pixel_format == hal::PixelFormat::yuyv && static_cast<int>(frame.width) == camera_.width &&
                  static_cast<int>(frame.height) == camera_.height;
  if (!out.processed) {
    ++unreadable_;
    return;
  }
  view_.classify(YuyvView(frame), table_, floor_);
  const std::size_t n = detector_.find(floor_, line_class_, found_);
  for (std::size_t i = 0; i < n && out.corner_count < OmniPercepts::kMaxCorners; ++i) {
    const LCorner& c = found_[i];
    const auto floor = view_.floor_point(c.position[0], c.position[1]);
    // Back into the mirror image, where the paper measures it (eqs. 1-2).
    const auto pixel = view_.image_pixel(floor[0], floor[1]);
    if (!pixel) continue;
    OmniCorner& o = out.corners[out.corner_count++];
    o.pixel = *pixel;
    const double du = (*pixel)[0] - camera_.cx, dv = (*pixel)[1] - camera_.cy;
    o.radius_px = std::hypot(du, dv);                 // eq. 1
    o.bearing_rad = std::atan2(du, -dv);              // eq. 2: the image's right is the robot's left, its down the back
    o.floor_m = floor;
    // The grid's columns run to the robot's right and its rows backwards: an arm's image
    // direction (du, dv) on the grid is (-dv, -du) in the robot's (x ahead, y left).
    for (int k = 0; k < 2; ++k) {
      const double a = c.arm_rad[static_cast<std::size_t>(k)];
      o.arm_rad[static_cast<std::size_t>(k)] = std::atan2(-std::cos(a), -std::sin(a));
    }
  }
}

}  // namespace touchline::vision
