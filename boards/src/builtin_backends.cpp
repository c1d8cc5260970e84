// The roles a board may name and the backends built into touchline. This file and the
// registry are the only places that name concrete backends.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "touchline/boards/ball_sensors.hpp"
#include "touchline/boards/drive_geometry.hpp"
#include "touchline/boards/omni_camera.hpp"
#include "touchline/boards/registry.hpp"
#include "touchline/hal/kinematics.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/mocks/sim_ball_sensors.hpp"
#include "touchline/mocks/sim_camera.hpp"
#include "touchline/mocks/sim_compass.hpp"
#include "touchline/mocks/sim_digital_output.hpp"
#include "touchline/mocks/sim_drive.hpp"
#include "touchline/mocks/sim_wheel_io.hpp"
#include "touchline/control/pid_wheel_drive.hpp"
#include "wheel_loop_params.hpp"
#include "touchline/mocks/sim_pan_tilt.hpp"
#include "touchline/mocks/sim_range_sensor.hpp"

namespace touchline::boards {

void add_dynamixel_backends(Registry& r);  // dynamixel_backends.cpp
void add_v4l2_backends(Registry& r);       // v4l2_backends.cpp
void add_nmea_backends(Registry& r);       // nmea_backends.cpp
void add_pid_backends(Registry& r);        // pid_backends.cpp
void add_hid_backends(Registry& r);        // hid_backends.cpp
void add_gpiod_backends(Registry& r);      // gpiod_backends.cpp

namespace {

using hal::DeviceKind;

// The keys of a fault window: fault_NAME_at_s, fault_NAME_for_s and fault_NAME_every_s.
void add_fault_keys(std::vector<ParamSpec>& keys, const std::string& name, const std::string& what) {
  keys.push_back(optional_number("fault_" + name + "_at_s", -1.0, -1.0, 1e6, what + " from this time (negative: never)"));
  keys.push_back(optional_number("fault_" + name + "_for_s", 1.0, 0.0, 1e6, "... for this long"));
  keys.push_back(optional_number("fault_" + name + "_every_s", 0.0, 0.0, 1e6,
                                 "... and again once in every period this long, at a random (seeded) time in it (0: once)"));
}
// A device's fault window; one with an _every_s key repeats, drawn from the run's seed.
mocks::FaultWindow fault_window(const ParamSet& p, const std::string& name, std::uint64_t run_seed = 0,
                                const std::string& role = "") {
  mocks::FaultWindow w{p.number("fault_" + name + "_at_s"), p.number("fault_" + name + "_for_s")};
  if (p.has("fault_" + name + "_every_s")) {
    w.every_s = p.number("fault_" + name + "_every_s");
    w.seed = mocks::fault_seed(run_seed, role, name);
  }
  return w;
}
std::vector<ParamSpec> with_faults(std::vector<ParamSpec> keys,
                                   std::initializer_list<std::pair<const char*, const char*>> faults) {
  for (const auto& [name, what] : faults) add_fault_keys(keys, name, what);
  return keys;
}

mocks::SimWorld& world_of(BuildContext& ctx, const DeviceSpec& spec) {
  if (ctx.world == nullptr) throw std::logic_error("device '" + spec.role + "' is simulated but no world was built");
  return *ctx.world;
}

void add_roles(Registry& r) {
  r.add_role({"drive", DeviceKind::wheel_drive, true,
              {optional_string("base", "differential", "the drive base", {"differential", "omni"}),
               optional_integer("wheel_count", 2, 2, 4, "2 for a differential drive, 3 or 4 for an omni base"),
               required_number("wheel_radius_m", 0.005, 0.5, "the wheel's radius in metres"),
               optional_number("wheel_base_m", 0.0, 0.0, 2.0, "differential: distance between the two wheels, metres"),
               optional_number("base_radius_m", 0.0, 0.0, 2.0, "omni: centre of the robot to each wheel, metres"),
               ParamSpec{"wheel_angles_deg", ParamType::number_array, false, std::nullopt, -360.0, 360.0, 0, {},
                         "omni: each wheel's place, degrees counter-clockwise from forward (default: evenly spread)"},
               required_number("counts_per_rev", 1.0, 1e7, "encoder counts per wheel revolution"),
               required_number("max_wheel_speed_rad_s", 0.1, 1000.0, "the fastest wheel speed allowed, rad/s")},
              "the wheels, their motors and encoders",
              [](const DeviceSpec& spec, const ProblemReport& report) {
                const auto& p = spec.role_params;
                const bool omni = p.string("base") == "omni";
                const auto wheels = p.integer("wheel_count");
                if (!omni && wheels != 2) report("wheel_count", "must be 2 for a differential drive");
                if (omni && wheels < 3) report("wheel_count", "must be 3 or 4 for an omni base");
                if (!omni && !(p.number("wheel_base_m") > 0.0)) report("wheel_base_m", "is needed for a differential drive");
                if (omni && !(p.number("base_radius_m") > 0.0)) report("base_radius_m", "is needed for an omni base");
                const bool angles_fit =
                    !p.has("wheel_angles_deg") || static_cast<std::int64_t>(p.numbers("wheel_angles_deg").size()) == wheels;
                if (!angles_fit) {
                  report("wheel_angles_deg", "must have one angle per wheel (wheel_count = " + std::to_string(wheels) + ")");
                }
                if (omni && wheels >= 3 && angles_fit && p.number("base_radius_m") > 0.0) {
                  if (!hal::WheelKinematics::make(drive_geometry(p))) {
                    report("wheel_angles_deg", "leaves a direction the base cannot drive (wheels parallel?)");
                  }
                }
              }});
  r.add_role({"compass", DeviceKind::compass, false,
              {optional_number("north_offset_deg", 0.0, -180.0, 180.0,
                               "field heading of magnetic north, degrees counter-clockwise from +x")},
              "a heading sensor", {}});
  r.add_role({"sonar", DeviceKind::range_sensor, false,
              {optional_number("mount_angle_deg", 0.0, -180.0, 180.0, "the sensor's axis relative to the heading"),
               optional_number("min_range_m", 0.03, 0.0, 10.0, "nearest measurable distance"),
               optional_number("max_range_m", 3.0, 0.05, 20.0, "farthest measurable distance"),
               optional_number("field_of_view_deg", 30.0, 1.0, 180.0, "the cone's full angle")},
              "a range sensor",
              [](const DeviceSpec& spec, const ProblemReport& report) {
                if (!(spec.role_params.number("min_range_m") < spec.role_params.number("max_range_m"))) {
                  report("max_range_m", "must exceed min_range_m");
                }
              }});
  r.add_role({"ball_sensors", DeviceKind::digital_inputs, false,
              {ParamSpec{"channels", ParamType::string_array, true, std::nullopt, std::nullopt, std::nullopt, 0, {},
                         "names of the detector lines, e.g. [\"ball_left\", \"ball_right\"]"},
               ParamSpec{"meanings", ParamType::string_array, false, std::nullopt, std::nullopt, std::nullopt, 0,
                         std::vector<std::string>(kBallSensorMeanings.begin(), kBallSensorMeanings.end()),
                         "what each channel tells, one per channel: ball_held, reverse_collision or lift_off "
                         "(default: all ball_held)"}},
              "IR ball detectors; the ball is held when any ball_held channel is active",
              [](const DeviceSpec& spec, const ProblemReport& report) {
                const auto& p = spec.role_params;
                if (!p.has("meanings")) return;
                const auto channels = p.strings("channels").size();
                const auto& meanings = p.strings("meanings");
                if (meanings.size() != channels) {
                  report("meanings", "needs one meaning per channel: " + std::to_string(channels) + " channels, " +
                                         std::to_string(meanings.size()) + " meanings");
                } else if (std::find(meanings.begin(), meanings.end(), "ball_held") == meanings.end()) {
                  report("meanings", "needs at least one 'ball_held' channel (the robot's ball held comes from them)");
                }
              }});
  for (const char* output : {"roller", "kicker", "status_led"}) {
    r.add_role({output, DeviceKind::digital_output, false, {}, "a digital output", {}});
  }
  r.add_role({"pan_tilt", DeviceKind::pan_tilt, false,
              {optional_number("pan_min_deg", -90.0, -180.0, 180.0, "pan limit, degrees (left positive)"),
               optional_number("pan_max_deg", 90.0, -180.0, 180.0, "pan limit, degrees"),
               optional_number("tilt_min_deg", -45.0, -90.0, 90.0, "tilt limit, degrees (up positive)"),
               optional_number("tilt_max_deg", 30.0, -90.0, 90.0, "tilt limit, degrees"),
               optional_number("max_speed_deg_s", 300.0, 1.0, 3000.0, "the head's fastest slew")},
              "a pan/tilt camera head",
              [](const DeviceSpec& spec, const ProblemReport& report) {
                const auto& p = spec.role_params;
                if (!(p.number("pan_min_deg") < p.number("pan_max_deg"))) report("pan_max_deg", "must exceed pan_min_deg");
                if (!(p.number("tilt_min_deg") < p.number("tilt_max_deg"))) {
                  report("tilt_max_deg", "must exceed tilt_min_deg");
                }
              }});
  for (const char* camera : {"head_camera", "omni_camera", "front_camera"}) {
    r.add_role({camera, DeviceKind::camera, false,
                {optional_integer("width", 320, 16, 8192, "image width, pixels"),
                 optional_integer("height", 240, 16, 8192, "image height, pixels"),
                 optional_string("pixel_format", "yuyv", "the pixel format asked of the camera",
                                 {"yuyv", "mjpeg", "grey", "rgb24"}),
                 optional_number("fps", 15.0, 0.5, 240.0, "frames per second"),
                 optional_string("calibration", "",
                                 "the lens for vision: a camera TOML from `touchline calibrate camera`, relative to "
                                 "the board file (empty: a distortion-free lens of hfov_deg)"),
                 optional_number("hfov_deg", 60.0, 5.0, 170.0,
                                 "horizontal field of view, when there is no calibration (and the sim's, without fx)"),
                 optional_number("mount_height_m", 0.3, 0.01, 5.0, "height of the camera's optical centre above the floor"),
                 optional_number("mount_forward_m", 0.0, -2.0, 2.0, "how far ahead of the robot's centre"),
                 ParamSpec{"on_head", ParamType::boolean, false, ParamValue(true), std::nullopt, std::nullopt, 0, {},
                           "on the pan/tilt head (false: fixed to the body)"},
                 optional_number("tilt_deg", 0.0, -90.0, 90.0, "the fixed tilt of a camera not on the head")},
                "a camera; its lens and mount are what vision believes, and what the sim camera renders with", {}});
  }
}

void add_sim_backends(Registry& r) {
  {
    std::vector<ParamSpec> params = {
        optional_number("encoder_miss_rate", 0.0, 0.0, 1.0, "share of encoder counts lost (loop = \"world\")"),
        optional_string("loop", "world", "who closes the wheel-speed loops: the world's motor model follows the "
                        "speeds at once (world), or a software PID per wheel drives the world's motors by duty (pid)",
                        {"world", "pid"})};
    for (auto& p : wheel_loop_params()) params.push_back(std::move(p));
    r.add_backend({DeviceKind::wheel_drive, "sim", std::move(params), true,
                   [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
                     const auto geometry = drive_geometry(spec.role_params);
                     auto& world = world_of(ctx, spec);
                     if (spec.backend_params.string("loop") == "world") {
                       return std::make_unique<mocks::SimDrive>(spec.role, world, ctx.clock, geometry,
                                                                spec.backend_params.number("encoder_miss_rate"));
                     }
                     std::vector<control::PidWheel> wheels;
                     for (std::size_t i = 0; i < geometry.wheel_count; ++i) {
                       wheels.push_back({wheel_name(geometry, i), std::make_unique<mocks::SimMotor>(world, ctx.clock, i),
                                         std::make_unique<mocks::SimWheelEncoder>(world, ctx.clock, i,
                                                                                  geometry.counts_per_revolution)});
                     }
                     return std::make_unique<control::PidWheelDrive>(
                         spec.role, ctx.clock, geometry, wheel_loop_config(spec.backend_params, geometry),
                         std::move(wheels));
                   },
                   "the simulated world's wheels (slip, motor lag, quantised encoders), their speed loops closed by "
                   "the world or by a software PID",
                   [](const DeviceSpec& spec, const ProblemReport& report) {
                     if (spec.backend_params.string("loop") == "pid" && spec.backend_params.number("encoder_miss_rate") > 0.0) {
                       report("encoder_miss_rate", "is only simulated with loop = \"world\"");
                     }
                   }});
  }

  r.add_backend({DeviceKind::compass, "sim",
                 with_faults({optional_number("bias_deg", 0.0, -180.0, 180.0, "constant heading error"),
                              optional_number("noise_deg", 1.0, 0.0, 90.0, "standard deviation of the heading noise"),
                              optional_number("rate_hz", 20.0, 0.1, 1000.0, "samples per second"),
                              optional_number("drift_deg_per_min", 0.0, -60.0, 60.0, "slow drift of the bias"),
                              optional_number("motor_disturbance_deg", 0.0, -90.0, 90.0,
                                              "heading error from the motors' field at full wheel speed"),
                              optional_number("stale_after_s", 0.5, 0.01, 60.0,
                                              "a sample older than this is a timeout (as the NMEA and HID backends')")},
                             {{"freeze", "the sensor sends nothing: its last sample, ageing, then timeouts"}}),
                 true,
                 [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
                   const auto& p = spec.backend_params;
                   mocks::SimCompassConfig c;
                   // The HAL's heading is in the field frame, the backend applying the board's
                   // north offset. A real sensor reads magnetic north and adds it; the
                   // simulated one reads the field frame directly, so the offset cancels out
                   // and only its own bias remains.
                   c.bias_rad = hal::deg_to_rad(p.number("bias_deg"));
                   c.noise_std_rad = hal::deg_to_rad(p.number("noise_deg"));
                   c.rate_hz = p.number("rate_hz");
                   c.drift_rad_per_s = hal::deg_to_rad(p.number("drift_deg_per_min")) / 60.0;
                   c.motor_disturbance_rad = hal::deg_to_rad(p.number("motor_disturbance_deg"));
                   if (const auto* drive = ctx.board ? ctx.board->device("drive") : nullptr) {
                     c.max_wheel_speed_rad_s = drive->role_params.number("max_wheel_speed_rad_s");
                   }
                   c.freeze = fault_window(p, "freeze", world_of(ctx, spec).config().seed, spec.role);
                   c.stale_after_s = p.number("stale_after_s");
                   return std::make_unique<mocks::SimCompass>(spec.role, world_of(ctx, spec), ctx.clock, c);
                 },
                 "true heading with bias and noise", {}});

  r.add_backend({DeviceKind::range_sensor, "sim",
                 {optional_number("noise_m", 0.01, 0.0, 1.0, "standard deviation of the range noise")}, true,
                 [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
                   const auto& role = spec.role_params;
                   mocks::SimRangeSensorConfig c;
                   c.mount_angle_rad = hal::deg_to_rad(role.number("mount_angle_deg"));
                   c.limits = {role.number("min_range_m"), role.number("max_range_m"),
                               hal::deg_to_rad(role.number("field_of_view_deg"))};
                   c.noise_std_m = spec.backend_params.number("noise_m");
                   if (ctx.board != nullptr) c.mount_radius_m = ctx.board->world.number("body_radius_m");
                   return std::make_unique<mocks::SimRangeSensor>(spec.role, world_of(ctx, spec), ctx.clock, c);
                 },
                 "distance to the field's walls along the sensor's axis", {}});

  r.add_backend({DeviceKind::digital_inputs, "sim",
                 {ParamSpec{"positions", ParamType::point_list, false, std::nullopt, -1.0, 1.0, 0, {},
                            "each channel's [x, y] on the robot, metres, robot frame (default: 0.1 m ahead)"},
                  optional_number("range_m", 0.06, 0.0, 1.0, "distance from a detector at which it sees the ball"),
                  optional_number("noise_m", 0.003, 0.0, 0.5, "noise on the distance the signal implies"),
                  optional_number("fault_bounce_at_s", -1.0, -1.0, 1e6, "the first line bounces from this time (negative: never)"),
                  optional_number("fault_bounce_for_s", 1.0, 0.0, 1e6, "... for this long"),
                  optional_number("fault_bounce_period_ms", 2.0, 0.1, 1000.0, "... toggling every this many ms")},
                 true,
                 [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
                   const auto& names = spec.role_params.strings("channels");
                   const auto& p = spec.backend_params;
                   std::vector<mocks::SimBallSensorChannel> channels;
                   for (std::size_t i = 0; i < names.size(); ++i) {
                     mocks::SimBallSensorChannel ch{names[i], 0.1, 0.0, p.number("range_m")};
                     if (p.has("positions")) {  // its length was checked at load
                       ch.x_m = p.points("positions")[i][0];
                       ch.y_m = p.points("positions")[i][1];
                     }
                     channels.push_back(ch);
                   }
                   auto balls = std::make_unique<mocks::SimBallSensors>(spec.role, world_of(ctx, spec), ctx.clock,
                                                                        std::move(channels), p.number("noise_m"));
                   balls->set_bounce(fault_window(p, "bounce"), hal::from_seconds(p.number("fault_bounce_period_ms") / 1e3));
                   return balls;
                 },
                 "detectors that see the simulated ball within range",
                 [](const DeviceSpec& spec, const ProblemReport& report) {
                   const auto& p = spec.backend_params;
                   const auto channels = spec.role_params.strings("channels").size();
                   if (p.has("positions") && p.points("positions").size() != channels) {
                     report("positions", "needs one point per channel: " + std::to_string(channels) + " channels, " +
                                             std::to_string(p.points("positions").size()) + " points");
                   }
                 }});

  r.add_backend({DeviceKind::digital_output, "sim", {}, true,
                 [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
                   std::function<void(hal::Timestamp, bool)> effect;
                   if (spec.role == "roller" && ctx.world != nullptr) {  // the roller grips the simulated ball
                     mocks::SimWorld* world = ctx.world;
                     effect = [world](hal::Timestamp t, bool on) { world->command_roller(t, on); };
                   }
                   return std::make_unique<mocks::SimDigitalOutput>(spec.role, ctx.clock, std::move(effect));
                 },
                 "an output that records its level (the roller grips the simulated ball)", {}});

  r.add_backend({DeviceKind::pan_tilt, "sim",
                 with_faults({optional_number("resolution_deg", 300.0 / 1024.0, 0.0, 10.0,
                                              "reading resolution (an AX-12: 300 degrees over 1024 steps)")},
                             {{"silent", "the servos stop answering"}, {"overload", "the servos report overload"}}),
                 true,
                 [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
                   const auto& p = spec.role_params;
                   hal::PanTiltLimits l{hal::deg_to_rad(p.number("pan_min_deg")), hal::deg_to_rad(p.number("pan_max_deg")),
                                        hal::deg_to_rad(p.number("tilt_min_deg")),
                                        hal::deg_to_rad(p.number("tilt_max_deg")),
                                        hal::deg_to_rad(p.number("max_speed_deg_s"))};
                   auto head = std::make_unique<mocks::SimPanTilt>(
                       spec.role, world_of(ctx, spec), ctx.clock, l, hal::deg_to_rad(spec.backend_params.number("resolution_deg")));
                   const std::uint64_t seed = world_of(ctx, spec).config().seed;
                   head->set_faults(fault_window(spec.backend_params, "silent", seed, spec.role),
                                    fault_window(spec.backend_params, "overload", seed, spec.role));
                   return head;
                 },
                 "a head that slews at its speed limit", {}});
}

}  // namespace

std::vector<std::string> ball_sensor_meanings(const DeviceSpec& spec) {
  const auto channels = spec.role_params.strings("channels").size();
  if (spec.role_params.has("meanings")) return spec.role_params.strings("meanings");
  return std::vector<std::string>(channels, "ball_held");
}

namespace {

hal::PixelFormat pixel_format(const std::string& name) {
  if (name == "mjpeg") return hal::PixelFormat::mjpeg;
  if (name == "grey") return hal::PixelFormat::grey;
  if (name == "rgb24") return hal::PixelFormat::rgb24;
  return hal::PixelFormat::yuyv;
}

void add_sim_camera(Registry& r) {
  r.add_backend({DeviceKind::camera, "sim",
                 {optional_string("model", "pinhole",
                                  "the lens: a perspective camera, a camera in a single-viewpoint mirror (omni), or "
                                  "in a cone mirror with a rounded tip (cone)",
                                  {"pinhole", "omni", "cone"}),
                  optional_number("cone_half_angle_deg", 52.0, 1.0, 89.0, "cone: between the mirror's surface and its axis"),
                  optional_number("tip_radius_m", 0.008, 0.0, 1.0, "cone: where the parabolic tip meets the cone"),
                  optional_number("mirror_distance_m", 0.11, 0.001, 2.0, "cone: from the lens up to the mirror's tip"),
                  optional_number("mirror_radius_m", 0.03, 0.001, 1.0, "cone: the mirror's rim"),
                  optional_number("xi", 0.9, 0.0, 1.0, "omni: the mirror's xi (unified model; 1 parabolic, below hyperbolic)"),
                  optional_number("gamma", 0.0, 0.0, 1e5, "omni: generalised focal length, pixels (0: the rim at the horizon)"),
                  optional_number("inner_radius_px", 40.0, 0.0, 1e5, "omni: radius of the camera's own reflection"),
                  optional_number("outer_radius_px", 0.0, 0.0, 1e5, "omni: radius of the mirror's rim (0: half the image)"),
                  optional_number("fx", 0.0, 0.0, 1e5, "focal length in pixels (0: from hfov_deg)"),
                  optional_number("fy", 0.0, 0.0, 1e5, "focal length in pixels, vertical (0: fx)"),
                  optional_number("cx", -1.0, -1.0, 1e5, "principal point, pixels (-1: the image centre)"),
                  optional_number("cy", -1.0, -1.0, 1e5, "principal point, pixels (-1: the image centre)"),
                  optional_number("k1", 0.0, -2.0, 2.0, "radial distortion (OpenCV's k1)"),
                  optional_number("k2", 0.0, -2.0, 2.0, "radial distortion (OpenCV's k2)"),
                  optional_number("p1", 0.0, -0.5, 0.5, "tangential distortion (OpenCV's p1)"),
                  optional_number("p2", 0.0, -0.5, 0.5, "tangential distortion (OpenCV's p2)"),
                  optional_number("k3", 0.0, -2.0, 2.0, "radial distortion, sixth order (OpenCV's k3)"),
                  optional_number("noise", 2.0, 0.0, 50.0, "sensor noise, standard deviation in 8-bit levels"),
                  ParamSpec{"motion_blur", ParamType::boolean, false, ParamValue(true), std::nullopt, std::nullopt, 0,
                            {}, "blur while the head pans during the exposure"},
                  ParamSpec{"pixel_jitter", ParamType::boolean, false, ParamValue(false), std::nullopt, std::nullopt, 0,
                            {},
                            "pinhole: each pixel sees the scene at a seeded point within it, not at its centre (as a "
                            "sensor integrates: edges off the pixel grid, for sub-pixel measures)"},
                  optional_number("exposure_s", 0.02, 0.0001, 1.0, "exposure time, for the blur"),
                  optional_number("exposure_drift", 0.0, 0.0, 0.9, "auto-exposure drift amplitude (0.2: +-20 %)"),
                  optional_number("exposure", 1.0, 0.01, 100.0,
                                  "brightness of everything seen, before the sensor clips (1: the rendered colours; "
                                  "0.5: a white wall at half, while a bright light still saturates)"),
                  optional_number("psf_sigma_px", 0.8, 0.1, 20.0,
                                  "the lens's blur of a point of light (a glowing beacon), Gaussian sigma in pixels"),
                  optional_integer("buffers", 4, 1, 32, "frame buffers in the ring"),
                  optional_number("fault_drop_rate", 0.0, 0.0, 1.0, "share of frames lost"),
                  optional_number("fault_stall_at_s", -1.0, -1.0, 1e6, "no frames from this time (negative: never)"),
                  optional_number("fault_stall_for_s", 1.0, 0.0, 1e6, "... for this long"),
                  optional_number("fault_stall_every_s", 0.0, 0.0, 1e6,
                                  "... and again once in every period this long, at a random (seeded) time in it (0: once)"),
                  optional_number("fault_disconnect_at_s", -1.0, -1.0, 1e6, "the camera is gone from this time"),
                  optional_number("fault_disconnect_for_s", 1.0, 0.0, 1e6, "... for this long"),
                  optional_number("fault_disconnect_every_s", 0.0, 0.0, 1e6,
                                  "... and again once in every period this long, at a random (seeded) time in it (0: once)")},
                 true,
                 [](const DeviceSpec& spec, BuildContext& ctx) -> std::unique_ptr<hal::Device> {
                   const auto& role = spec.role_params;
                   const auto& p = spec.backend_params;
                   mocks::SimCameraConfig c;
                   c.format = {static_cast<std::uint32_t>(role.integer("width")),
                               static_cast<std::uint32_t>(role.integer("height")),
                               pixel_format(role.string("pixel_format")), role.number("fps")};
                   const int w = static_cast<int>(role.integer("width"));
                   const int h = static_cast<int>(role.integer("height"));
                   c.intrinsics = hal::CameraIntrinsics::from_fov(w, h, hal::deg_to_rad(role.number("hfov_deg")));
                   if (p.number("fx") > 0.0) {
                     c.intrinsics.fx = p.number("fx");
                     c.intrinsics.fy = p.number("fy") > 0.0 ? p.number("fy") : p.number("fx");
                   }
                   if (p.number("cx") >= 0.0) c.intrinsics.cx = p.number("cx");
                   if (p.number("cy") >= 0.0) c.intrinsics.cy = p.number("cy");
                   c.intrinsics.k1 = p.number("k1");
                   c.intrinsics.k2 = p.number("k2");
                   c.intrinsics.p1 = p.number("p1");
                   c.intrinsics.p2 = p.number("p2");
                   c.intrinsics.k3 = p.number("k3");
                   c.mount = {role.number("mount_forward_m"), role.number("mount_height_m")};
                   c.on_head = role.boolean("on_head");
                   c.fixed_tilt_rad = hal::deg_to_rad(role.number("tilt_deg"));
                   c.noise_std = p.number("noise");
                   c.motion_blur = p.boolean("motion_blur");
                   c.pixel_jitter = p.boolean("pixel_jitter");
                   c.exposure_s = p.number("exposure_s");
                   c.exposure_drift = p.number("exposure_drift");
                   c.optics = {p.number("exposure"), p.number("psf_sigma_px")};
                   c.buffers = static_cast<std::size_t>(p.integer("buffers"));
                   if (auto omni = omni_camera_model(spec)) {  // model "omni" or "cone"
                     c.omni = omni->intrinsics;
                     c.on_head = false;
                   }
                   c.drop_rate = p.number("fault_drop_rate");
                   const std::uint64_t seed = world_of(ctx, spec).config().seed;
                   c.stall = fault_window(p, "stall", seed, spec.role);
                   c.disconnect = fault_window(p, "disconnect", seed, spec.role);
                   return std::make_unique<mocks::SimCamera>(spec.role, world_of(ctx, spec), ctx.clock, *ctx.field, c);
                 },
                 "renders the field from the camera's pose (pinhole, k1/k2), with noise, blur and exposure drift",
                 [](const DeviceSpec& spec, const ProblemReport& report) {
                   const auto& model = spec.backend_params.string("model");
                   const bool omni = model == "omni" || model == "cone";
                   if (spec.role == "omni_camera" && !omni) {
                     report("model", "must be \"omni\" or \"cone\" for the omnidirectional camera");
                   }
                   if (spec.role != "omni_camera" && omni) report("model", "\"" + model + "\" is for the omni_camera role");
                   if (model == "cone") {
                     try {
                       (void)omni_camera_model(spec);
                     } catch (const std::invalid_argument& e) {
                       report("cone_half_angle_deg", std::string("gives no usable mirror: ") + e.what());
                     }
                   }
                 }});
}

Registry make_builtin() {
  Registry r;
  add_roles(r);
  add_sim_backends(r);
  add_sim_camera(r);
  add_dynamixel_backends(r);
  add_v4l2_backends(r);
  add_nmea_backends(r);
  add_pid_backends(r);
  add_hid_backends(r);
  add_gpiod_backends(r);
  return r;
}

}  // namespace

const Registry& Registry::builtin() {
  static const Registry registry = make_builtin();
  return registry;
}

}  // namespace touchline::boards
