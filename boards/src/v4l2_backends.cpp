// The V4L2 camera backend a board may name for any camera role:
//
//   [devices.head_camera]
//   backend = "v4l2"
//   device = "/dev/v4l/by-id/usb-046d_0825_ABCDEF-video-index0"   # or "/dev/video0", "usb:046d:0825"
//   width = 320
//   height = 240
//   pixel_format = "yuyv"
//   fps = 15.0
//   auto_exposure = false          # the Ball Blaster report's lesson: fix exposure and white balance
//   exposure = 150                 # the driver's units (100 us on uvcvideo)
//   auto_white_balance = false
//   white_balance = 4500           # kelvin

#include <string>

#include "touchline/boards/registry.hpp"
#include "touchline/drivers/v4l2_camera.hpp"

namespace touchline::boards {

namespace {
hal::PixelFormat pixel_format_named(const std::string& name) {
  if (name == "mjpeg") return hal::PixelFormat::mjpeg;
  if (name == "grey") return hal::PixelFormat::grey;
  if (name == "rgb24") return hal::PixelFormat::rgb24;
  return hal::PixelFormat::yuyv;
}

ParamSpec maybe_integer(std::string key, double lo, double hi, std::string help) {
  return ParamSpec{std::move(key), ParamType::integer, false, std::nullopt, lo, hi, 0, {}, std::move(help)};
}
ParamSpec maybe_boolean(std::string key, std::string help) {
  return ParamSpec{std::move(key), ParamType::boolean, false, std::nullopt, std::nullopt, std::nullopt, 0, {},
                   std::move(help)};
}
}  // namespace

void add_v4l2_backends(Registry& r) {
  r.add_backend(
      {hal::DeviceKind::camera,
       "v4l2",
       {ParamSpec{"device", ParamType::string, true, std::nullopt, std::nullopt, std::nullopt, 0, {},
                  "the camera: /dev/videoN, a /dev/v4l/by-id/... name, or usb:VVVV:PPPP[:SERIAL] (its first capture node)"},
        ParamSpec{"buffers", ParamType::integer, false, ParamValue(std::int64_t{4}), 2.0, 32.0, 0, {},
                  "memory-mapped frame buffers"},
        maybe_boolean("auto_exposure", "automatic exposure on or off (the Ball Blaster report: off)"),
        maybe_integer("exposure", 0, 1e7, "manual exposure, in the driver's units (100 us on uvcvideo)"),
        maybe_integer("gain", 0, 1e6, "sensor gain"),
        maybe_boolean("auto_white_balance", "automatic white balance on or off"),
        maybe_integer("white_balance", 0, 20000, "white balance temperature, kelvin"),
        maybe_integer("brightness", -1e6, 1e6, "brightness")},
       false,
       [](const DeviceSpec& spec, BuildContext&) -> std::unique_ptr<hal::Device> {
         const auto& role = spec.role_params;
         const auto& p = spec.backend_params;
         drivers::V4l2CameraConfig c;
         c.device = p.string("device");
         c.request = {static_cast<std::uint32_t>(role.integer("width")), static_cast<std::uint32_t>(role.integer("height")),
                      pixel_format_named(role.string("pixel_format")), role.number("fps")};
         c.buffers = static_cast<std::uint32_t>(p.integer("buffers"));
         // V4L2's auto exposure is a menu: 1 manual, 3 aperture priority (what webcams call auto).
         if (p.has("auto_exposure")) c.controls.push_back({"auto_exposure", p.boolean("auto_exposure") ? 3 : 1});
         if (p.has("auto_white_balance")) {
           c.controls.push_back({"auto_white_balance", p.boolean("auto_white_balance") ? 1 : 0});
         }
         for (const char* key : {"exposure", "gain", "white_balance", "brightness"}) {
           if (p.has(key)) c.controls.push_back({key, p.integer(key)});
         }
         return std::make_unique<drivers::V4l2Camera>(spec.role, std::move(c));
       },
       "a V4L2 camera (USB webcams through uvcvideo): mmap streaming, controls by name",
       [](const DeviceSpec& spec, const ProblemReport& report) {
         const auto& p = spec.backend_params;
         check_usb_name(spec, "device", report);
         if (p.has("exposure") && p.has("auto_exposure") && p.boolean("auto_exposure")) {
           report("exposure", "is ignored while auto_exposure is true (set auto_exposure = false)");
         }
         if (p.has("white_balance") && p.has("auto_white_balance") && p.boolean("auto_white_balance")) {
           report("white_balance", "is ignored while auto_white_balance is true");
         }
       }});
}

}  // namespace touchline::boards
