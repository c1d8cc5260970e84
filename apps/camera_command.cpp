// `touchline camera`: list the video devices, describe one, grab frames from it.

#include "camera_command.hpp"

#include "exit_status.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "touchline/drivers/v4l2_camera.hpp"
#include "touchline/drivers/v4l2_inspect.hpp"
#include "touchline/image/png.hpp"

namespace touchline::apps {

namespace drivers = touchline::drivers;

namespace {

int list() {
  const auto devices = drivers::list_video_devices();
  if (devices.empty()) {
    std::cerr << "touchline: no video devices (no /dev/videoN answers; is the camera plugged in, and is the user in "
                 "group 'video'?)\n";
    return kFailure;
  }
  for (const auto& d : devices) {
    std::printf("%-12s %-10s %-32s %s%s\n", d.path.c_str(), d.driver.c_str(), d.card.c_str(), d.bus.c_str(),
                d.capture ? "" : "  (not a capture node)");
    for (const auto& n : d.stable_names) std::printf("             %s\n", n.c_str());
  }
  return kOk;
}

int info(const CameraArgs& a) {
  auto i = drivers::describe_video_device(a.device);
  if (!i) {
    std::cerr << "touchline: " << i.error().message() << '\n';
    return kFailure;
  }
  std::printf("%s: %s (%s, %s)%s\n", i->summary.path.c_str(), i->summary.card.c_str(), i->summary.driver.c_str(),
              i->summary.bus.c_str(), i->summary.capture ? "" : ", not a capture node");
  for (const auto& n : i->summary.stable_names) std::printf("  also %s\n", n.c_str());
  std::printf("formats:\n");
  for (const auto& f : i->formats) {
    std::printf("  %-4s  %s\n", f.fourcc.c_str(), f.description.c_str());
    if (!f.size_range.empty()) std::printf("        sizes %s\n", f.size_range.c_str());
    for (const auto& s : f.sizes) {
      std::printf("        %ux%u", s.width, s.height);
      for (double fps : s.frames_per_second) std::printf(" %.3g", fps);
      if (!s.frames_per_second.empty()) std::printf(" fps");
      if (!s.range.empty()) std::printf(" %s", s.range.c_str());
      std::printf("\n");
    }
  }
  std::printf("controls:\n");
  for (const auto& c : i->controls) {
    std::printf("  %-32s min %lld max %lld step %lld default %lld\n", c.name.c_str(), static_cast<long long>(c.minimum),
                static_cast<long long>(c.maximum), static_cast<long long>(c.step),
                static_cast<long long>(c.default_value));
  }
  return kOk;
}

int grab(const CameraArgs& a) {
  unsigned w = 0, h = 0;
  if (std::sscanf(a.size.c_str(), "%ux%u", &w, &h) != 2 || w == 0 || h == 0) {
    std::cerr << "touchline: --size: expected WIDTHxHEIGHT such as 320x240, found '" << a.size << "'\n";
    return kUsage;
  }
  hal::PixelFormat pf = hal::PixelFormat::yuyv;
  if (a.format == "mjpeg") pf = hal::PixelFormat::mjpeg;
  else if (a.format == "grey") pf = hal::PixelFormat::grey;
  else if (a.format == "rgb24") pf = hal::PixelFormat::rgb24;
  else if (a.format != "yuyv") {
    std::cerr << "touchline: --format: expected yuyv, mjpeg, grey or rgb24, found '" << a.format << "'\n";
    return kUsage;
  }
  drivers::V4l2CameraConfig c;
  c.device = a.device;
  c.request = {w, h, pf, a.fps};
  drivers::V4l2Camera cam("camera", c);
  auto r = cam.configure();
  if (!r) {
    std::cerr << "touchline: " << r.error().message() << '\n';
    return kFailure;
  }
  for (const auto& warn : cam.warnings()) std::cerr << "touchline: warning: " << warn << '\n';
  if (r->outcome == hal::ConfigureReport::Outcome::adjusted) std::cerr << "adjusted: " << r->adjustments << '\n';
  const auto f = cam.format();
  std::printf("%s: %ux%u %s at %.3g fps\n", cam.card().c_str(), f.width, f.height,
              std::string(hal::to_string(f.pixel_format)).c_str(), f.frames_per_second);
  if (auto s = cam.start(); !s) {
    std::cerr << "touchline: " << s.error().message() << '\n';
    return kFailure;
  }
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  std::vector<std::uint8_t> rgb;
  hal::Timestamp first, last;
  int got = 0;
  const bool tty = isatty(fileno(stderr)) != 0;
  for (int i = 0; i < a.frames; ++i) {
    auto frame = cam.acquire(std::chrono::seconds(2));
    if (!frame) {
      std::cerr << "\ntouchline: " << frame.error().message() << '\n';
      return kFailure;
    }
    if (got == 0) first = frame->capture_time;
    last = frame->capture_time;
    ++got;
    drivers::frame_to_rgb(*frame, rgb);
    char name[32];
    std::snprintf(name, sizeof name, "frame-%04d.png", i);
    const auto err = image::write_png_rgb(std::filesystem::path(a.out) / name, rgb, frame->width, frame->height);
    cam.release(*frame);
    if (!err.empty()) {
      std::cerr << "\ntouchline: " << err << '\n';
      return kFailure;
    }
    if (tty) std::fprintf(stderr, "\r%d/%d frames", got, a.frames);
  }
  if (tty) std::fprintf(stderr, "\n");
  (void)cam.stop();
  const double span = hal::to_seconds(last - first);
  std::printf("%d frames to %s/, %.2f fps achieved (by the capture stamps), %llu dropped\n", got, a.out.c_str(),
              got > 1 && span > 0 ? (got - 1) / span : 0.0, static_cast<unsigned long long>(cam.dropped_frames()));
  return kOk;
}
}  // namespace

void add_camera_commands(CLI::App& app, CameraArgs& a, CameraCommands& cmds) {
  auto* camera = app.add_subcommand("camera", "V4L2 cameras: list them, describe one, grab frames");
  camera->require_subcommand(1);
  cmds.list = camera->add_subcommand("list", "Every video device, with its driver, name and bus");
  cmds.info = camera->add_subcommand("info", "A device's formats, frame sizes, frame rates and controls");
  cmds.info->add_option("--device", a.device, "The device: /dev/videoN or a /dev/v4l/by-id name")->capture_default_str();
  cmds.grab = camera->add_subcommand("grab", "Stream frames and write them as PNG files; print the achieved rate");
  cmds.grab->add_option("--device", a.device, "The device: /dev/videoN, a /dev/v4l/by-id name, or usb:VVVV:PPPP[:SERIAL]")
      ->capture_default_str();
  cmds.grab->add_option("--format", a.format, "yuyv, mjpeg, grey or rgb24")->capture_default_str();
  cmds.grab->add_option("--size", a.size, "WIDTHxHEIGHT")->capture_default_str();
  cmds.grab->add_option("--fps", a.fps, "Frames per second")->capture_default_str()->check(CLI::PositiveNumber);
  cmds.grab->add_option("--frames", a.frames, "How many frames")->capture_default_str()->check(CLI::Range(1, 100000));
  cmds.grab->add_option("--out", a.out, "The folder for the PNG files")->capture_default_str();
}

bool camera_command_chosen(const CameraCommands& c) {
  for (const auto* s : {c.list, c.info, c.grab}) {
    if (s != nullptr && *s) return true;
  }
  return false;
}

int run_camera_command(const CameraArgs& a, const CameraCommands& c) {
  if (c.list && *c.list) return list();
  if (c.info && *c.info) return info(a);
  if (c.grab && *c.grab) return grab(a);
  return kUsage;
}

}  // namespace touchline::apps
