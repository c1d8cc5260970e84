// The NMEA 0183 compass backend a board may name (docs/compass.md):
//
//   [devices.compass]
//   backend = "nmea"
//   port = "/dev/serial/by-id/usb-FTDI_..."   # the compass's serial line
//   baud = 4800
//   north_offset_deg = 90.0                  # field heading of north (a role key)
//   declination_deg = 2.5                    # east positive

#include <cmath>
#include <string>

#include "touchline/boards/registry.hpp"
#include "touchline/drivers/nmea_compass.hpp"
#include "touchline/drivers/serial_port.hpp"
#include "touchline/hal/geometry.hpp"

namespace touchline::boards {

void add_nmea_backends(Registry& r) {
  r.add_backend(
      {hal::DeviceKind::compass,
       "nmea",
       {ParamSpec{"port", ParamType::string, true, std::nullopt, std::nullopt, std::nullopt, 0, {},
                  "the compass's serial port (/dev/ttyUSB0, /dev/serial/by-id/..., or usb:VVVV:PPPP[:SERIAL])"},
        ParamSpec{"baud", ParamType::integer, false, ParamValue(std::int64_t{4800}), 300.0, 4'000'000.0, 0, {},
                  "line rate (NMEA 0183: 4800)"},
        optional_number("declination_deg", 0.0, -180.0, 180.0, "magnetic declination, east positive"),
        ParamSpec{"declination_overrides_variation", ParamType::boolean, false, ParamValue(false), std::nullopt,
                  std::nullopt, 0, {}, "use declination_deg even when an HDG sentence carries a variation"},
        optional_number("hard_iron_offset_deg", 0.0, -180.0, 180.0, "constant error of the mounted sensor"),
        optional_number("stale_after_s", 0.5, 0.01, 60.0, "a heading older than this is no heading"),
        optional_number("noise_deg", 1.0, 0.0, 90.0, "standard deviation of the heading noise"),
        ParamSpec{"accept_missing_checksum", ParamType::boolean, false, ParamValue(false), std::nullopt, std::nullopt,
                  0, {}, "take sentences without a *HH checksum (some cheap compasses omit it)"}},
       false,
       [](const DeviceSpec& spec, BuildContext&) -> std::unique_ptr<hal::Device> {
         const auto& p = spec.backend_params;
         drivers::NmeaCompassConfig c;
         c.north_offset_rad = hal::deg_to_rad(spec.role_params.number("north_offset_deg"));
         c.declination_rad = hal::deg_to_rad(p.number("declination_deg"));
         c.declination_overrides_variation = p.boolean("declination_overrides_variation");
         c.hard_iron_offset_rad = hal::deg_to_rad(p.number("hard_iron_offset_deg"));
         c.noise_std_rad = hal::deg_to_rad(p.number("noise_deg"));
         c.stale_after = hal::from_seconds(p.number("stale_after_s"));
         c.parser.accept_missing_checksum = p.boolean("accept_missing_checksum");
         drivers::SerialOptions o;
         o.path = p.string("port");
         o.baud = static_cast<std::uint32_t>(p.integer("baud"));
         return std::make_unique<drivers::NmeaCompass>(
             spec.role,
             [o]() -> hal::Result<std::unique_ptr<hal::ByteTransport>> {
               auto port = drivers::SerialPort::open(o);
               if (!port) return port.error();
               std::unique_ptr<hal::ByteTransport> t = std::move(*port);
               return t;
             },
             c);
       },
       "an NMEA 0183 compass on a serial line ($--HDM, $--HDT, $--HDG)",
       [](const DeviceSpec& spec, const ProblemReport& report) { check_usb_name(spec, "port", report); }});
}

}  // namespace touchline::boards
