#include "touchline/mocks/sim_camera.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <numbers>
#include <random>

namespace touchline::mocks {

namespace {
constexpr std::size_t kNoiseTable = 1 << 14;

// A fast per-pixel stream (noise needs speed, not quality): splitmix64.
struct Stream {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
};

std::uint8_t clamp8(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }
// The scene a camera sees: the field; the other robots standing on it, drawn as black
// cylinders (RoboCup robots are black) the way the renderer draws poles; and the codes
// held up in the world, drawn as the field's own.
field::Field scene_of(field::Field field, const SimWorldConfig& world) {
  std::size_t n = 0;
  for (const auto& r : world.other_robots) {
    field::Pole pole;
    pole.id = "robot_" + std::to_string(++n);
    pole.position = {r.position_m[0], r.position_m[1]};
    pole.radius_m = r.radius_m;
    pole.segment_height_m = r.height_m;
    pole.segments = {field::Rgb{35, 35, 38}};
    pole.segment_names = {"robot"};
    field.poles.push_back(std::move(pole));
  }
  for (const auto& c : world.foreign_codes) field.coded_landmarks.push_back(c);
  return field;
}
}  // namespace

SimCamera::SimCamera(std::string name, SimWorld& world, const hal::Clock& clock, field::Field field,
                     SimCameraConfig config)
    : Camera(std::move(name)),
      world_(world),
      clock_(clock),
      config_(config),
      renderer_(config.omni ? SceneRenderer(scene_of(std::move(field), world.config()), *config.omni)
                            : SceneRenderer(scene_of(std::move(field), world.config()), config.intrinsics)),
      noise_seed_(world.device_seed(this->name())) {
  renderer_.set_optics(config_.optics);
  if (config_.pixel_jitter) renderer_.set_pixel_jitter(noise_seed_ ^ 0x6a09e667f3bcc909ULL);
}

hal::Result<hal::ConfigureReport> SimCamera::on_configure() {
  auto& f = config_.format;
  if (static_cast<int>(f.width) != renderer_.width() || static_cast<int>(f.height) != renderer_.height()) {
    return error(hal::ErrorCode::invalid_argument, "the intrinsics' size differs from the format's");
  }
  if (!(f.frames_per_second > 0.0) || config_.buffers == 0) {
    return error(hal::ErrorCode::invalid_argument, "a positive frame rate and at least one buffer are needed");
  }
  hal::ConfigureReport report = hal::ConfigureReport::valid();
  if (f.pixel_format == hal::PixelFormat::mjpeg) {  // as a camera without MJPEG would
    f.pixel_format = hal::PixelFormat::yuyv;
    report = hal::ConfigureReport::adjusted("pixel format yuyv instead of mjpeg: the simulator renders raw frames");
  }
  stride_ = f.width * static_cast<std::uint32_t>(hal::bytes_per_pixel(f.pixel_format));
  rgb_.assign(static_cast<std::size_t>(f.width) * f.height * 3, 0);
  blurred_.assign(rgb_.size(), 0);
  buffers_.assign(config_.buffers, std::vector<std::byte>(static_cast<std::size_t>(stride_) * f.height));
  held_.assign(config_.buffers, false);
  // Noise in 1/16 levels, drawn once: a frame then costs a table look-up per byte.
  noise_table_.assign(kNoiseTable, 0);
  if (config_.noise_std > 0.0) {
    std::mt19937_64 rng(noise_seed_);
    std::normal_distribution<double> normal(0.0, config_.noise_std * 16.0);
    for (auto& n : noise_table_) n = static_cast<std::int16_t>(std::clamp(normal(rng), -32000.0, 32000.0));
  }
  return report;
}

hal::Result<void> SimCamera::on_start() {
  last_index_ = -1;
  dropped_ = 0;
  std::fill(held_.begin(), held_.end(), false);
  return hal::ok();
}

void SimCamera::render_clean(const hal::Pose2& robot, double pan_rad, double tilt_rad,
                             std::vector<std::uint8_t>& rgb) const {
  rgb.resize(static_cast<std::size_t>(renderer_.width()) * static_cast<std::size_t>(renderer_.height()) * 3);
  const SceneBall ball{world_.current().ball_m, world_.config().ball.radius_m};
  renderer_.render(pose_of(robot, pan_rad, tilt_rad), ball, rgb);
}

hal::Result<hal::FrameView> SimCamera::acquire(hal::Duration /*timeout*/) {
  if (auto active = require_active(); !active) return active.error();
  const hal::Timestamp now = clock_.now();
  const auto period = hal::from_seconds(1.0 / config_.format.frames_per_second);
  const hal::Timestamp start = world_.config().start;
  const bool gone = config_.disconnect.active(now, start);
  if (gone || config_.stall.active(now, start)) {
    // No frames are made meanwhile: none of them counts as dropped later.
    last_index_ = std::max(last_index_, (now - start) / period);
    return track(hal::Result<hal::FrameView>(
        gone ? error(hal::ErrorCode::disconnected, "the camera is gone (ENODEV)")
             : error(hal::ErrorCode::timeout, "no frame: the camera stalls")));
  }
  std::int64_t index = (now - start) / period;
  // Lost frames never arrive: offer the newest one that was not lost (looking back a few).
  for (int back = 0; back < 8 && index > last_index_ && lost(index); ++back) --index;
  if (lost(index)) index = last_index_;
  // The caller's clock decides: in virtual time nothing can wait, so no new frame since
  // the last one is a timeout at once (the real camera would wait up to `timeout`).
  if (index <= last_index_) {
    // Asked before the next frame: a timeout for the caller, but no fault of the camera's,
    // so its health is not touched.
    return error(hal::ErrorCode::timeout, "no new frame yet");
  }
  std::size_t buffer = buffers_.size();
  for (std::size_t i = 0; i < buffers_.size(); ++i) {
    if (!held_[i]) {
      buffer = i;
      break;
    }
  }
  if (buffer == buffers_.size()) {
    return track(hal::Result<hal::FrameView>(error(hal::ErrorCode::io, "every buffer is held: release frames")));
  }
  if (last_index_ >= 0) dropped_ += static_cast<std::uint64_t>(index - last_index_ - 1);
  last_index_ = index;
  produce(index, buffer);
  held_[buffer] = true;
  hal::FrameView v;
  v.data = buffers_[buffer];
  v.width = config_.format.width;
  v.height = config_.format.height;
  v.stride_bytes = stride_;
  v.pixel_format = config_.format.pixel_format;
  v.sequence = static_cast<std::uint64_t>(index);
  v.capture_time = start + period * index;
  v.buffer_index = static_cast<std::uint32_t>(buffer);
  return track(hal::Result<hal::FrameView>(v));
}

bool SimCamera::lost(std::int64_t index) const {
  if (config_.drop_rate <= 0.0 || index < 0) return false;
  const auto u = static_cast<double>(Stream{noise_seed_ + static_cast<std::uint64_t>(index)}.next() >> 11) * 0x1.0p-53;
  return u < config_.drop_rate;
}

void SimCamera::release(const hal::FrameView& frame) {
  if (frame.buffer_index < held_.size()) held_[frame.buffer_index] = false;
}

void SimCamera::produce(std::int64_t index, std::size_t buffer) {
  const auto period = hal::from_seconds(1.0 / config_.format.frames_per_second);
  const hal::Timestamp capture = world_.config().start + period * index;
  const auto state = world_.state_at(capture);
  const bool on_head = config_.on_head && !config_.omni;
  const double pan = on_head ? state.head_pan_rad : 0.0;
  const double tilt = on_head ? state.head_tilt_rad : config_.fixed_tilt_rad;
  const SceneBall ball{state.ball_m, world_.config().ball.radius_m};
  renderer_.render(pose_of(state.pose, pan, tilt), ball, rgb_);
  const double blur_px = motion_blur_px(capture);
  const double t = hal::to_seconds(capture - world_.config().start);
  const double gain = 1.0 + config_.exposure_drift * std::sin(2.0 * std::numbers::pi * t / config_.drift_period_s);
  effects(index, blur_px, gain);
  encode(buffers_[buffer]);
}

double SimCamera::motion_blur_px(hal::Timestamp capture) const {
  if (!config_.motion_blur || config_.omni) return 0.0;
  const auto state = world_.state_at(capture);
  // The exposure's start, but not before the world's (the first frame's exposure).
  const auto before = world_.state_at(std::max(capture - hal::from_seconds(config_.exposure_s), world_.config().start));
  const double head_turn = config_.on_head ? state.head_pan_rad - before.head_pan_rad : 0.0;
  const double turned = head_turn + (state.pose.theta_rad - before.pose.theta_rad);
  return std::abs(hal::wrap_angle(turned)) * config_.intrinsics.fx;
}

CameraPose SimCamera::pose_of(const hal::Pose2& robot, double pan_rad, double tilt_rad) const {
  return config_.omni ? omni_camera_pose(robot, config_.mount) : camera_pose(robot, config_.mount, pan_rad, tilt_rad);
}

void SimCamera::effects(std::int64_t index, double blur_px, double gain) {
  const int w = renderer_.width();
  const int h = renderer_.height();
  const int half = static_cast<int>(std::lround(blur_px / 2.0));
  const std::uint8_t* src = rgb_.data();
  if (half > 0) {  // a horizontal box of the panned length, by running sums per row
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* row = rgb_.data() + static_cast<std::size_t>(y) * w * 3;
      std::uint8_t* out = blurred_.data() + static_cast<std::size_t>(y) * w * 3;
      for (int c = 0; c < 3; ++c) {
        int sum = 0;
        int count = 0;
        for (int x = -half; x < w + half; ++x) {
          const int add = x + half;
          if (add >= 0 && add < w) {
            sum += row[add * 3 + c];
            ++count;
          }
          const int drop = x - half - 1;
          if (drop >= 0 && drop < w) {
            sum -= row[drop * 3 + c];
            --count;
          }
          if (x >= 0 && x < w && count > 0) out[x * 3 + c] = static_cast<std::uint8_t>(sum / count);
        }
      }
    }
    src = blurred_.data();
  }
  // Fixed point in 1/16 levels: value * gain + noise, rounded and clamped.
  Stream noise{noise_seed_ ^ (static_cast<std::uint64_t>(index) * 0x2545F4914F6CDD1DULL)};
  const int gain256 = static_cast<int>(std::lround(gain * 256.0));
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < rgb_.size(); ++i) {
    if ((i & 3) == 0) bits = noise.next();  // four 14-bit indices per draw
    const int n = noise_table_[bits & (kNoiseTable - 1)];
    bits >>= 16;
    const int value = (((src[i] * gain256 + 8) >> 4) + n + 8) >> 4;
    blurred_[i] = static_cast<std::uint8_t>(value < 0 ? 0 : value > 255 ? 255 : value);
  }
}

void SimCamera::encode(std::vector<std::byte>& out) const {
  const std::uint8_t* p = blurred_.data();
  const std::size_t pixels = static_cast<std::size_t>(config_.format.width) * config_.format.height;
  auto luma = [](double r, double g, double b) { return 0.299 * r + 0.587 * g + 0.114 * b; };
  switch (config_.format.pixel_format) {
    case hal::PixelFormat::rgb24:
      std::transform(p, p + pixels * 3, out.begin(), [](std::uint8_t v) { return std::byte{v}; });
      break;
    case hal::PixelFormat::grey:
      for (std::size_t i = 0; i < pixels; ++i) out[i] = std::byte{clamp8(luma(p[3 * i], p[3 * i + 1], p[3 * i + 2]))};
      break;
    case hal::PixelFormat::yuyv:
    case hal::PixelFormat::mjpeg:  // configure() turned MJPEG into YUYV
      // BT.601, studio range, in integers (coefficients times 256): two pixels share U and V.
      for (std::size_t i = 0; i + 1 < pixels; i += 2) {
        const int r0 = p[3 * i], g0 = p[3 * i + 1], b0 = p[3 * i + 2];
        const int r1 = p[3 * i + 3], g1 = p[3 * i + 4], b1 = p[3 * i + 5];
        const int y0 = (66 * r0 + 129 * g0 + 25 * b0 + 128) >> 8;
        const int y1 = (66 * r1 + 129 * g1 + 25 * b1 + 128) >> 8;
        const int r = r0 + r1, g = g0 + g1, b = b0 + b1;  // twice the pair's mean
        const int u = (-38 * r - 74 * g + 112 * b + 256) >> 9;
        const int v = (112 * r - 94 * g - 18 * b + 256) >> 9;
        out[2 * i] = std::byte{static_cast<std::uint8_t>(16 + y0)};
        out[2 * i + 1] = std::byte{static_cast<std::uint8_t>(128 + u)};
        out[2 * i + 2] = std::byte{static_cast<std::uint8_t>(16 + y1)};
        out[2 * i + 3] = std::byte{static_cast<std::uint8_t>(128 + v)};
      }
      break;
  }
}

}  // namespace touchline::mocks
