#include "touchline/boards/drive_geometry.hpp"

#include <numbers>

#include "touchline/hal/geometry.hpp"

namespace touchline::boards {

hal::WheelGeometry drive_geometry(const ParamSet& p) {
  hal::WheelGeometry g;
  g.base = p.string("base") == "omni" ? hal::DriveBase::omni : hal::DriveBase::differential;
  g.wheel_count = static_cast<std::size_t>(p.integer("wheel_count"));
  g.wheel_radius_m = p.number("wheel_radius_m");
  g.wheel_base_m = p.number("wheel_base_m");
  g.base_radius_m = p.number("base_radius_m");
  g.counts_per_revolution = p.number("counts_per_rev");
  g.max_wheel_speed_rad_s = p.number("max_wheel_speed_rad_s");
  if (g.base == hal::DriveBase::omni) {
    for (std::size_t i = 0; i < g.wheel_count && i < hal::kMaxWheels; ++i) {
      g.wheel_angle_rad[i] = p.has("wheel_angles_deg") && i < p.numbers("wheel_angles_deg").size()
                                 ? hal::deg_to_rad(p.numbers("wheel_angles_deg")[i])
                                 : 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(g.wheel_count);
    }
  }
  return g;
}

bool runs_wheel_loops(const DeviceSpec& drive) {
  if (drive.backend == "pid") return true;
  return drive.backend == "sim" && drive.backend_params.has("loop") && drive.backend_params.string("loop") == "pid";
}

}  // namespace touchline::boards
