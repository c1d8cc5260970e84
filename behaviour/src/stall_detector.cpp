#include "touchline/behaviour/stall_detector.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace touchline::behaviour {

namespace {
constexpr double kPredictionJumpM = 0.02;  // the walls' echo from one cycle to the next, beyond its rate
constexpr double kEchoJumpM = 0.06;        // the sonar's: four times the board's noise, and more
constexpr double kMapOffsetM = 0.05;       // the window's first quarter: the echo nearer than the walls', at most
}  // namespace

StallDetector::StallDetector(const StallDetectorConfig& config) : config_(config) {
  if (!(config.window_s > 0.0) || !(config.min_travel_m > 0.0) || !(config.max_turn_rad > 0.0) ||
      !(config.max_residual_m > 0.0) || !(config.min_expected_rate > 0.0) || !(config.sonar_half_fov_rad >= 0.0) ||
      config.wall_count > StallDetectorConfig::kMaxWalls) {
    throw std::invalid_argument(
        "stall detector: the window, travel, turn, residual and expected rate must be positive, the cone not "
        "negative, the walls at most kMaxWalls");
  }
  if (!(config.stalled_share > 0.0 && config.stalled_share < 1.0)) {
    throw std::invalid_argument("stall detector: the stalled share must lie strictly between 0 and 1");
  }
}

void set_rectangle_walls(StallDetectorConfig& config, double length_m, double width_m) {
  const double hx = length_m / 2.0, hy = width_m / 2.0;
  config.walls[0] = {{hx, -hy}, {hx, hy}};
  config.walls[1] = {{-hx, -hy}, {-hx, hy}};
  config.walls[2] = {{-hx, hy}, {hx, hy}};
  config.walls[3] = {{-hx, -hy}, {hx, -hy}};
  config.wall_count = 4;
}

WallEcho StallDetector::expected_echo(const hal::Pose2& pose) const {
  const double hc = std::cos(pose.theta_rad), hs = std::sin(pose.theta_rad);
  const double sx = pose.x_m + config_.sonar_forward_m * hc, sy = pose.y_m + config_.sonar_forward_m * hs;
  WallEcho echo;
  for (const double off : {0.0, -config_.sonar_half_fov_rad, config_.sonar_half_fov_rad}) {
    const double dx = std::cos(pose.theta_rad + off), dy = std::sin(pose.theta_rad + off);
    for (std::size_t i = 0; i < config_.wall_count; ++i) {
      const WallSegment& w = config_.walls[i];
      // The ray (sx, sy) + t (dx, dy) against from + u (to - from), 0 <= u <= 1.
      const double ex = w.to[0] - w.from[0], ey = w.to[1] - w.from[1];
      const double denom = dx * ey - dy * ex;
      if (std::abs(denom) < 1e-12) continue;  // along the wall: no echo from it
      const double fx = w.from[0] - sx, fy = w.from[1] - sy;
      const double t = (fx * ey - fy * ex) / denom;
      const double u = (fx * dy - fy * dx) / denom;
      if (!(t >= 0.0) || u < 0.0 || u > 1.0 || !(t < echo.range_m)) continue;
      echo.range_m = t;
      // Driving d along the heading brings the wall's line nearer by d (heading . n), and
      // the ray's range by that over (ray . n), n the wall's normal.
      const double nx = -ey, ny = ex;
      echo.rate = (hc * nx + hs * ny) / (dx * nx + dy * ny);
    }
  }
  return echo;
}

bool StallDetector::update(hal::Timestamp now, const hal::Pose2& wheel_pose, const hal::Pose2& pose, double sonar_m) {
  const WallEcho echo = expected_echo(pose);
  // The believed pose is a few centimetres off: near a post or a corner, another wall may
  // give the nearest echo, at another rate. The slowest of the nearby poses' rates counts.
  double rate = echo.rate;
  const double lx = -std::sin(pose.theta_rad) * config_.pose_margin_m, ly = std::cos(pose.theta_rad) * config_.pose_margin_m;
  for (const hal::Pose2& near : {hal::Pose2{pose.x_m + lx, pose.y_m + ly, pose.theta_rad},
                                 hal::Pose2{pose.x_m - lx, pose.y_m - ly, pose.theta_rad},
                                 hal::Pose2{pose.x_m, pose.y_m, pose.theta_rad + config_.heading_margin_rad},
                                 hal::Pose2{pose.x_m, pose.y_m, pose.theta_rad - config_.heading_margin_rad}}) {
    rate = std::min(rate, expected_echo(near).rate);
  }
  samples_[next_] = {now, wheel_pose, sonar_m, echo.range_m, echo.rate, rate};
  next_ = (next_ + 1) % kSamples;
  if (count_ < kSamples) ++count_;
  if (!judge(now)) return false;
  last_.number = ++stalls_;
  count_ = 0;
  return true;
}

bool StallDetector::judge(hal::Timestamp now) {
  const hal::Timestamp start = now - hal::from_seconds(config_.window_s);
  const Sample& newest = samples_[(next_ + kSamples - 1) % kSamples];
  const double c = std::cos(newest.pose.theta_rad), s = std::sin(newest.pose.theta_rad);
  // How far the wheels drove from q to the newest sample, along the newest heading.
  const auto to_newest = [&](const Sample& q) {
    return c * (newest.pose.x_m - q.pose.x_m) + s * (newest.pose.y_m - q.pose.y_m);
  };
  // The window: back from the newest sample until the wheels have driven min_travel_m,
  // within window_s.
  std::size_t n = 0;
  bool all_too_near = true, all_square = true;
  for (std::size_t k = 1; k <= count_; ++k) {
    const Sample& q = samples_[(next_ + kSamples - k) % kSamples];
    if (q.time < start) return false;  // too slow, or turning on the spot: not judged
    if (!std::isfinite(q.range_m)) return false;  // no echo: nothing to see coming nearer
    all_too_near = all_too_near && q.range_m == kTooNear;
    all_square = all_square && std::isfinite(q.predicted_m) && q.slowest_rate >= config_.min_expected_rate;
    if (std::abs(hal::wrap_angle(newest.pose.theta_rad - q.pose.theta_rad)) > config_.max_turn_rad) return false;
    if (to_newest(q) >= config_.min_travel_m) {
      n = k;
      break;
    }
  }
  if (n < 5) return false;  // not yet that far, or so fast that a few samples would decide
  // Something against the front throughout is judged anywhere; else the walls' echo must
  // come nearer, as the map says, as fast as the robot drives.
  if (!all_too_near && !all_square) return false;
  const Sample& first = samples_[(next_ + kSamples - n) % kSamples];
  const double travel = to_newest(first);
  const auto along = [&](const Sample& q) { return travel - to_newest(q); };
  if (all_too_near) {
    last_ = {0, first.time, now, travel};
    return true;
  }
  // The nearest echo passing from one wall to another (at a goal's post, a corner) jumps,
  // in the prediction or in the echo: such a window is not judged.
  for (std::size_t k = n; k >= 2; --k) {
    const Sample& a = samples_[(next_ + kSamples - k) % kSamples];
    const Sample& b = samples_[(next_ + kSamples - k + 1) % kSamples];
    const double predicted_step = b.predicted_m - a.predicted_m + a.rate * (along(b) - along(a));
    if (std::abs(predicted_step) > kPredictionJumpM || std::abs(b.range_m - a.range_m) > kEchoJumpM) return false;
  }

  // The echo may not be nearer than the walls' where the window starts: it would come off
  // something else, or the pose would be too far off. (Farther is what a stall that began
  // before the window gives: the believed pose has driven on past where the robot is.)
  const auto y0 = [](const Sample& q) { return q.range_m - q.predicted_m; };
  const std::size_t quarter = std::max<std::size_t>(1, n / 4);
  double offset = 0.0;
  for (std::size_t k = n; k > n - quarter; --k) offset += y0(samples_[(next_ + kSamples - k) % kSamples]);
  if (offset / static_cast<double>(quarter) < -kMapOffsetM) return false;

  // What the sonar saw less what the map predicts from the pose the robot believes, against
  // the wheels' travel: flat when the robot moves (the prediction moves with it), rising
  // at the walls' rate when the echo stays where it was and the believed pose drives on.
  // Least squares residual = a + b along, over the window.
  const auto y = [](const Sample& q) { return q.range_m - q.predicted_m; };
  double sx = 0.0, sy = 0.0, rate = 0.0;
  for (std::size_t k = 1; k <= n; ++k) {
    const Sample& q = samples_[(next_ + kSamples - k) % kSamples];
    sx += along(q);
    sy += y(q);
    rate += q.rate;
  }
  const double count = static_cast<double>(n);
  const double mx = sx / count, my = sy / count;
  rate /= count;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t k = 1; k <= n; ++k) {
    const Sample& q = samples_[(next_ + kSamples - k) % kSamples];
    sxx += (along(q) - mx) * (along(q) - mx);
    sxy += (along(q) - mx) * (y(q) - my);
  }
  if (!(sxx > 0.0)) return false;
  const double slope = sxy / sxx;
  double sse = 0.0;
  for (std::size_t k = 1; k <= n; ++k) {
    const Sample& q = samples_[(next_ + kSamples - k) % kSamples];
    const double r = y(q) - (my + slope * (along(q) - mx));
    sse += r * r;
  }
  if (std::sqrt(sse / count) > config_.max_residual_m) return false;  // another echo, or the map is wrong here
  if (!(slope > config_.stalled_share * rate)) return false;
  last_ = {0, first.time, now, travel};
  return true;
}

}  // namespace touchline::behaviour
