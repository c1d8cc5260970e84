// The USB HID compass backend a board may name (docs/compass.md):
//
//   [devices.compass]
//   backend = "hid"
//   device = "hid:16c0:05df"          # or "hid:16c0:05df:SERIAL", or "/dev/hidraw0"
//   layout = "touchline"              # or "hid_sensor"
//   north_offset_deg = 90.0           # field heading of north (a role key)
//   declination_deg = 2.5             # east positive

#include <stdexcept>
#include <string>

#include "touchline/boards/registry.hpp"
#include "touchline/drivers/hid_compass.hpp"
#include "touchline/drivers/hid_device.hpp"
#include "touchline/hal/geometry.hpp"

namespace touchline::boards {

void add_hid_backends(Registry& r) {
  r.add_backend(
      {hal::DeviceKind::compass,
       "hid",
       {required_string("device", "\"hid:VVVV:PPPP\" (hex ids), \"hid:VVVV:PPPP:SERIAL\", or a hidraw path /dev/hidrawN"),
        optional_string("layout", "touchline",
                        "the report layout: touchline's vendor report, or the HID sensor compass (from the descriptor)",
                        {"touchline", "hid_sensor"}),
        optional_number("declination_deg", 0.0, -180.0, 180.0, "magnetic declination, east positive"),
        optional_number("hard_iron_offset_deg", 0.0, -180.0, 180.0, "constant error of the mounted sensor"),
        ParamSpec{"heading_from_magnetometer", ParamType::boolean, false, ParamValue(false), std::nullopt,
                  std::nullopt, 0, {}, "touchline layout: compute the heading from the magnetometer's X and Y"},
        optional_number("hard_iron_x_ut", 0.0, -1000.0, 1000.0,
                        "touchline layout, heading_from_magnetometer: hard-iron offset of X, microtesla"),
        optional_number("hard_iron_y_ut", 0.0, -1000.0, 1000.0, "... and of Y"),
        optional_number("stale_after_s", 0.5, 0.01, 60.0, "a heading older than this is no heading"),
        optional_number("noise_deg", 1.0, 0.0, 90.0, "standard deviation of the heading noise")},
       false,
       [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
         const auto& p = spec.backend_params;
         drivers::HidCompassConfig c;
         std::string problem;
         auto selector = drivers::parse_hid_selector(p.string("device"), &problem);
         if (!selector) throw std::invalid_argument("device: " + problem);  // the check below said so first
         c.device = *selector;
         c.layout = p.string("layout") == "hid_sensor" ? drivers::HidCompassLayout::hid_sensor
                                                      : drivers::HidCompassLayout::touchline;
         c.north_offset_rad = hal::deg_to_rad(spec.role_params.number("north_offset_deg"));
         c.declination_rad = hal::deg_to_rad(p.number("declination_deg"));
         c.hard_iron_offset_rad = hal::deg_to_rad(p.number("hard_iron_offset_deg"));
         c.noise_std_rad = hal::deg_to_rad(p.number("noise_deg"));
         c.stale_after = hal::from_seconds(p.number("stale_after_s"));
         c.touchline.heading_from_magnetometer = p.boolean("heading_from_magnetometer");
         c.touchline.hard_iron_x_ut = p.number("hard_iron_x_ut");
         c.touchline.hard_iron_y_ut = p.number("hard_iron_y_ut");
         return std::make_unique<drivers::HidCompass>(spec.role, drivers::system_hid(), ctx.clock, c);
       },
       "a USB HID compass through hidapi (touchline's report layout, or the HID sensor compass)",
       [](const DeviceSpec& spec, const ProblemReport& report) {
         const auto& p = spec.backend_params;
         std::string problem;
         if (!drivers::parse_hid_selector(p.string("device"), &problem)) report("device", problem);
         const bool magnetometer_keys = p.number("hard_iron_x_ut") != 0.0 || p.number("hard_iron_y_ut") != 0.0 ||
                                        p.boolean("heading_from_magnetometer");
         if (p.string("layout") == "hid_sensor" && magnetometer_keys) {
           report("heading_from_magnetometer", "applies to layout \"touchline\" only");
         }
       }});
}

}  // namespace touchline::boards
