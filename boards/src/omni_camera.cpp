#include "touchline/boards/omni_camera.hpp"

#include <algorithm>
#include <stdexcept>

#include "touchline/hal/geometry.hpp"

namespace touchline::boards {

std::optional<OmniCameraModel> omni_camera_model(const DeviceSpec& spec) {
  const auto& role = spec.role_params;
  const auto& p = spec.backend_params;
  if (!p.has("model") || !role.has("width") || !role.has("height")) return std::nullopt;
  const int w = static_cast<int>(role.integer("width"));
  const int h = static_cast<int>(role.integer("height"));
  OmniCameraModel out;
  out.viewpoint_height_m = role.number("mount_height_m");  // the camera role's mount
  if (p.string("model") == "omni") {
    hal::OmniIntrinsics& o = out.intrinsics;
    o.width = w;
    o.height = h;
    o.xi = p.number("xi");
    o.cx = (w - 1) / 2.0;
    o.cy = (h - 1) / 2.0;
    o.outer_radius_px = p.number("outer_radius_px") > 0.0 ? p.number("outer_radius_px") : std::min(w, h) / 2.0;
    o.inner_radius_px = p.number("inner_radius_px");
    // By default the rim shows the horizon: a horizontal ray lands at gamma / xi.
    o.gamma = p.number("gamma") > 0.0 ? p.number("gamma") : o.outer_radius_px * o.xi;
    return out;
  }
  if (p.string("model") == "cone") {
    out.intrinsics = hal::OmniIntrinsics::cone(
        w, h,
        {hal::deg_to_rad(p.number("cone_half_angle_deg")), p.number("tip_radius_m"), p.number("mirror_distance_m"),
         p.number("mirror_radius_m")});
    return out;
  }
  return std::nullopt;
}

OmniCameraModel omni_camera_model(const Board& board, const std::string& role) {
  const auto it = board.devices.find(role);
  if (it == board.devices.end()) {
    throw std::invalid_argument(board.file + ": no device '" + role + "'");
  }
  auto model = omni_camera_model(it->second);
  if (!model) {
    throw std::invalid_argument(board.file + ": device '" + role + "' (backend " + it->second.backend +
                                ") is no omnidirectional camera: expected model = \"omni\" or \"cone\"");
  }
  return *model;
}

}  // namespace touchline::boards
