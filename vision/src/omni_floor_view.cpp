#include "touchline/vision/omni_floor_view.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace touchline::vision {

OmniFloorView::OmniFloorView(const hal::OmniIntrinsics& camera, double viewpoint_height_m, OmniFloorViewConfig config)
    : camera_(camera), height_m_(viewpoint_height_m), config_(config) {
  if (config.cells < 1 || config.cells > 4096) {
    throw std::invalid_argument("omni floor view: cells must be 1..4096, found " + std::to_string(config.cells));
  }
  if (!(config.cell_m > 0.0) || !std::isfinite(config.cell_m)) {
    throw std::invalid_argument("omni floor view: the cell size must be positive");
  }
  if (!(viewpoint_height_m > 0.0) || !std::isfinite(viewpoint_height_m)) {
    throw std::invalid_argument("omni floor view: the camera must be above the floor");
  }
  const auto n = static_cast<std::size_t>(config.cells);
  pixel_.assign(n * n, -1);
  for (int row = 0; row < config.cells; ++row) {
    for (int col = 0; col < config.cells; ++col) {
      const auto p = floor_point(col, row);
      const auto px = image_pixel(p[0], p[1]);
      if (!px) continue;
      const int u = static_cast<int>(std::lround((*px)[0])), v = static_cast<int>(std::lround((*px)[1]));
      if (u < 0 || v < 0 || u >= camera.width || v >= camera.height) continue;
      pixel_[static_cast<std::size_t>(row) * n + static_cast<std::size_t>(col)] = v * camera.width + u;
      ++visible_;
    }
  }
}

std::array<double, 2> OmniFloorView::floor_point(double column, double row) const {
  const double centre = (config_.cells - 1) / 2.0;
  return {(centre - row) * config_.cell_m, (centre - column) * config_.cell_m};
}

std::optional<std::array<double, 2>> OmniFloorView::grid_position(double x_m, double y_m) const {
  const double centre = (config_.cells - 1) / 2.0;
  const double row = centre - x_m / config_.cell_m, column = centre - y_m / config_.cell_m;
  if (row < -0.5 || column < -0.5 || row > config_.cells - 0.5 || column > config_.cells - 0.5) return std::nullopt;
  return std::array<double, 2>{column, row};
}

std::optional<hal::Pixel> OmniFloorView::image_pixel(double x_m, double y_m) const {
  // The camera's frame (mocks::omni_camera_pose): x = the robot's left, y = back, z down.
  return hal::project(camera_, {y_m, -x_m, height_m_});
}

bool OmniFloorView::classify(const YuyvView& frame, const ColourTable& table, ClassImage& out) const {
  const int n = config_.cells;
  if (out.width() != n || out.height() != n) return false;
  const bool fits = frame.width() == camera_.width && frame.height() == camera_.height;
  for (int row = 0; row < n; ++row) {
    ColourClass* o = out.row(row);
    const std::int32_t* px = pixel_.data() + static_cast<std::size_t>(row) * static_cast<std::size_t>(n);
    for (int col = 0; col < n; ++col) {
      const std::int32_t p = px[col];
      o[col] = fits && p >= 0 ? table.classify(frame.at(p % camera_.width, p / camera_.width)) : kUnknown;
    }
  }
  return fits;
}

}  // namespace touchline::vision
