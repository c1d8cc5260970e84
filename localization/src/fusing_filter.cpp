#include "touchline/localization/fusing_filter.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "touchline/localization/midstep_motion.hpp"

namespace touchline::localization {

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

bool all_finite(const double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

// A symmetric matrix, within rounding (the caller's A B A^T is symmetric only to a few ulps).
// The tolerance scales with the matrix's largest variance too: an entry that is zero in
// exact arithmetic comes out as a rounding residue, of another size on each side of the
// diagonal where the compiler fuses multiply-adds differently (aarch64 does; x86-64 without
// FMA does not).
template <int N>
bool symmetric(const std::array<double, static_cast<std::size_t>(N * N)>& m) {
  double size = 0.0;
  for (int i = 0; i < N; ++i) size = std::max(size, std::abs(m[static_cast<std::size_t>(i * N + i)]));
  for (int i = 0; i < N; ++i) {
    for (int j = i + 1; j < N; ++j) {
      const double a = m[static_cast<std::size_t>(i * N + j)];
      const double b = m[static_cast<std::size_t>(j * N + i)];
      if (std::abs(a - b) > 1e-9 * (std::abs(a) + std::abs(b) + size) + 1e-300) return false;
    }
  }
  return true;
}

// Positive definite (a measurement's noise): Cholesky succeeds on a symmetric matrix with a
// positive diagonal.
template <int N>
bool positive_definite(const std::array<double, static_cast<std::size_t>(N * N)>& m) {
  if (!symmetric<N>(m)) return false;
  Eigen::Matrix<double, N, N> a;
  for (int i = 0; i < N; ++i) {
    if (!(m[static_cast<std::size_t>(i * N + i)] > 0.0)) return false;
    for (int j = 0; j < N; ++j) a(i, j) = m[static_cast<std::size_t>(i * N + j)];
  }
  // Eigen's Cholesky does not stop at a NaN pivot (an overflowed square): check the factor.
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(a);
  return llt.info() == Eigen::Success && llt.matrixLLT().allFinite();
}

// Positive semi-definite (odometry noise is singular for a differential drive, which has
// no sideways motion): every principal minor non-negative, within rounding.
bool positive_semidefinite(const std::array<double, 9>& q) {
  if (!symmetric<3>(q)) return false;
  const double d0 = q[0], d1 = q[4], d2 = q[8];
  if (d0 < 0.0 || d1 < 0.0 || d2 < 0.0) return false;
  // Within rounding of the matrix's own size (its largest variance, divided out so that
  // nothing overflows): a minor that is zero in exact arithmetic, beside a variance that is
  // zero, comes out as minus a residue's square where multiply-adds are fused, and must not
  // be refused for it.
  const double s = std::max({d0, d1, d2});
  if (!std::isfinite(s)) return false;
  if (s == 0.0) return q[1] == 0.0 && q[2] == 0.0 && q[5] == 0.0;
  const double a0 = d0 / s, a1 = d1 / s, a2 = d2 / s, a01 = q[1] / s, a02 = q[2] / s, a12 = q[5] / s;
  constexpr double kTol = 1e-9;
  if (a0 * a1 - a01 * a01 < -kTol) return false;
  if (a0 * a2 - a02 * a02 < -kTol) return false;
  if (a1 * a2 - a12 * a12 < -kTol) return false;
  const double det = a0 * (a1 * a2 - a12 * a12) - a01 * (a01 * a2 - a12 * a02) + a02 * (a01 * a12 - a1 * a02);
  return det >= -kTol;
}

bool positive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

std::string_view to_string(FilterOutcome outcome) {
  switch (outcome) {
    case FilterOutcome::accepted: return "accepted";
    case FilterOutcome::gated: return "gated";
    case FilterOutcome::non_finite: return "non-finite";
    case FilterOutcome::bad_covariance: return "bad covariance";
    case FilterOutcome::degenerate: return "degenerate geometry";
    case FilterOutcome::too_old: return "older than the history";
    case FilterOutcome::implausible: return "implausible odometry step";
    case FilterOutcome::out_of_order: return "odometry out of order";
    case FilterOutcome::history_full: return "history step full";
    case FilterOutcome::invalid_fix: return "invalid pose fix";
    case FilterOutcome::not_started: return "filter not started";
  }
  return "unknown";
}

FusingFilter::FusingFilter(const FusingFilterConfig& config) : config_(config) {
  for (double g : config.gate_chi2) {
    if (!positive(g)) throw std::invalid_argument("fusing filter: every chi-square gate must be positive and finite");
  }
  if (!positive(config.floor_std_xy_m) || !positive(config.floor_std_theta_rad)) {
    throw std::invalid_argument("fusing filter: the covariance floor must be positive and finite");
  }
  if (!(config.ceiling_std_xy_m > config.floor_std_xy_m) || !std::isfinite(config.ceiling_std_xy_m) ||
      !(config.ceiling_std_theta_rad > config.floor_std_theta_rad) || !std::isfinite(config.ceiling_std_theta_rad)) {
    throw std::invalid_argument("fusing filter: the covariance ceiling must be finite and above the floor");
  }
  if (!positive(config.healthy_std_xy_m) || !positive(config.healthy_std_theta_rad)) {
    throw std::invalid_argument("fusing filter: the health limits must be positive and finite");
  }
  if (!positive(config.max_step_m) || !positive(config.max_step_rad)) {
    throw std::invalid_argument("fusing filter: the largest odometry step must be positive and finite");
  }
  floor_scale_ = Vec3(1.0 / config.floor_std_xy_m, 1.0 / config.floor_std_xy_m, 1.0 / config.floor_std_theta_rad);
  ceiling_var_ = Vec3(config.ceiling_std_xy_m * config.ceiling_std_xy_m, config.ceiling_std_xy_m * config.ceiling_std_xy_m,
                      config.ceiling_std_theta_rad * config.ceiling_std_theta_rad);
}

FusingFilter::Step& FusingFilter::step_at_age(std::size_t age) {
  return history_[(newest_ + kHistory - age) % kHistory];
}
const FusingFilter::Step& FusingFilter::step_at_age(std::size_t age) const {
  return history_[(newest_ + kHistory - age) % kHistory];
}

hal::Timestamp FusingFilter::stamp() const { return started() ? step_at_age(0).stamp : hal::Timestamp{}; }
hal::Timestamp FusingFilter::oldest_stamp() const { return started() ? step_at_age(count_ - 1).stamp : hal::Timestamp{}; }

PoseEstimate FusingFilter::estimate() const {
  PoseEstimate e;
  e.pose = {x_(0), x_(1), x_(2)};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e.covariance[static_cast<std::size_t>(i * 3 + j)] = p_(i, j);
  }
  return e;
}

FilterOutcome FusingFilter::reset(const PoseEstimate& start, hal::Timestamp stamp) {
  const hal::Pose2& s = start.pose;
  if (!std::isfinite(s.x_m) || !std::isfinite(s.y_m) || !std::isfinite(s.theta_rad) ||
      !all_finite(start.covariance.data(), 9)) {
    count(FilterOutcome::non_finite, 1);
    return FilterOutcome::non_finite;
  }
  if (!positive_definite<3>(start.covariance)) {
    count(FilterOutcome::bad_covariance, 1);
    return FilterOutcome::bad_covariance;
  }
  x_ = Vec3(s.x_m, s.y_m, hal::wrap_angle(s.theta_rad));
  p_ = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(start.covariance.data());
  condition();
  newest_ = 0;
  count_ = 1;
  Step& step = history_[0];
  step.stamp = stamp;
  step.increment = {};
  step.increment.stamp = stamp;
  step.prior_x = x_;
  step.prior_p = p_;
  step.measurement_count = 0;
  counters_.consecutive_rejections = 0;
  return FilterOutcome::accepted;
}

void FusingFilter::count(FilterOutcome outcome, int delta) {
  std::uint64_t* c = nullptr;
  switch (outcome) {
    case FilterOutcome::accepted: c = &counters_.accepted; break;
    case FilterOutcome::gated: c = &counters_.gated; break;
    case FilterOutcome::non_finite: c = &counters_.non_finite; break;
    case FilterOutcome::bad_covariance: c = &counters_.bad_covariance; break;
    case FilterOutcome::degenerate: c = &counters_.degenerate; break;
    case FilterOutcome::too_old: c = &counters_.too_old; break;
    case FilterOutcome::implausible: c = &counters_.implausible; break;
    case FilterOutcome::out_of_order: c = &counters_.out_of_order; break;
    case FilterOutcome::history_full: c = &counters_.history_full; break;
    case FilterOutcome::invalid_fix: c = &counters_.invalid_fix; break;
    case FilterOutcome::not_started: c = &counters_.not_started; break;
  }
  if (c != nullptr) *c = delta > 0 ? *c + 1 : *c - 1;
}

// Paper 004, section 5.1, with the step in the robot's frame:
//   x' = x + R(theta + dtheta/2) (dx, dy),  theta' = theta + dtheta
//   P' = Fx P Fx^T + Fu Q Fu^T
// Fx: the Jacobian with respect to the state, Fu with respect to (dx, dy, dtheta); the
// heading moves by dtheta/2 before the step is taken, hence the halves in Fu's last column.
bool FusingFilter::propagate(const OdometryIncrement& u) {
  const MidStepMotion m = midstep_motion(x_(2), u.dx_m, u.dy_m, u.dtheta_rad);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> q(u.covariance.data());
  const Mat3 p = m.fp * p_ * m.fp.transpose() + m.fb * q * m.fb.transpose();
  if (!p.allFinite()) return false;  // cannot happen with Q and P under the ceiling; never committed
  p_ = p;
  x_(0) += m.step(0);
  x_(1) += m.step(1);
  x_(2) = hal::wrap_angle(x_(2) + m.step(2));
  condition();
  return true;
}

// No axis of the odometry's noise above the state's ceiling (the same congruence as in
// condition()): a caller that marks an axis "unknown" with the largest double would
// otherwise overflow the prediction; with it, that axis ends at the ceiling.
void FusingFilter::bound_noise(std::array<double, 9>& q) const {
  for (std::size_t i = 0; i < 3; ++i) {
    const double limit = ceiling_var_(static_cast<Eigen::Index>(i));
    if (!(q[i * 3 + i] > limit)) continue;
    const double f = std::sqrt(limit / q[i * 3 + i]);
    for (std::size_t j = 0; j < 3; ++j) {
      q[i * 3 + j] *= f;
      q[j * 3 + i] *= f;
    }
  }
}

FilterOutcome FusingFilter::check(const OdometryIncrement& u, const FusingFilterConfig& config) {
  if (!std::isfinite(u.dx_m) || !std::isfinite(u.dy_m) || !std::isfinite(u.dtheta_rad) ||
      !all_finite(u.covariance.data(), 9)) {
    return FilterOutcome::non_finite;
  }
  if (!positive_semidefinite(u.covariance)) return FilterOutcome::bad_covariance;
  if (std::hypot(u.dx_m, u.dy_m) > config.max_step_m || std::abs(u.dtheta_rad) > config.max_step_rad) {
    return FilterOutcome::implausible;
  }
  return FilterOutcome::accepted;
}

FilterOutcome FusingFilter::predict(const OdometryIncrement& u) {
  FilterOutcome outcome = started() ? check(u, config_) : FilterOutcome::not_started;
  if (outcome == FilterOutcome::accepted && u.stamp <= step_at_age(0).stamp) outcome = FilterOutcome::out_of_order;
  OdometryIncrement bounded = u;
  if (outcome == FilterOutcome::accepted) {
    bound_noise(bounded.covariance);
    if (!propagate(bounded)) outcome = FilterOutcome::non_finite;
  }
  if (outcome != FilterOutcome::accepted) {
    count(outcome, 1);
    return outcome;
  }
  newest_ = (newest_ + 1) % kHistory;
  count_ = std::min(count_ + 1, kHistory);
  Step& step = history_[newest_];
  step.stamp = u.stamp;
  step.increment = bounded;
  step.prior_x = x_;
  step.prior_p = p_;
  step.measurement_count = 0;
  ++counters_.predictions;
  return outcome;
}

// A measurement that failed its input checks is counted and changes nothing.
FilterOutcome FusingFilter::submit_if_sound(const Stored& s, FilterOutcome checks) {
  last_innovation_ = {};
  if (checks != FilterOutcome::accepted) {
    count(checks, 1);
    ++counters_.consecutive_rejections;
    return checks;
  }
  return submit(s);
}

FilterOutcome FusingFilter::update(const BearingMeasurement& m) {
  Stored s;
  s.kind = Kind::bearing;
  s.stamp = m.stamp;
  s.z = {m.bearing_rad, m.sensor_forward_m, 0.0};
  s.landmark = {m.landmark_x_m, m.landmark_y_m};
  s.r[0] = m.variance_rad2;
  FilterOutcome outcome = FilterOutcome::accepted;
  if (!std::isfinite(m.bearing_rad) || !std::isfinite(m.landmark_x_m) || !std::isfinite(m.landmark_y_m) ||
      !std::isfinite(m.variance_rad2) || !std::isfinite(m.sensor_forward_m)) {
    outcome = FilterOutcome::non_finite;
  } else if (!(m.variance_rad2 > 0.0)) {
    outcome = FilterOutcome::bad_covariance;
  }
  return submit_if_sound(s, outcome);
}

FilterOutcome FusingFilter::update(const RangeBearingMeasurement& m) {
  Stored s;
  s.kind = Kind::range_bearing;
  s.stamp = m.stamp;
  s.z = {m.range_m, m.bearing_rad, 0.0};
  s.landmark = {m.landmark_x_m, m.landmark_y_m};
  std::copy(m.covariance.begin(), m.covariance.end(), s.r.begin());
  FilterOutcome outcome = FilterOutcome::accepted;
  if (!std::isfinite(m.range_m) || !std::isfinite(m.bearing_rad) || !std::isfinite(m.landmark_x_m) ||
      !std::isfinite(m.landmark_y_m) || !all_finite(m.covariance.data(), 4)) {
    outcome = FilterOutcome::non_finite;
  } else if (!positive_definite<2>(m.covariance)) {
    outcome = FilterOutcome::bad_covariance;
  } else if (m.range_m < 0.0) {
    outcome = FilterOutcome::degenerate;
  }
  return submit_if_sound(s, outcome);
}

FilterOutcome FusingFilter::update(const CompassMeasurement& m) {
  Stored s;
  s.kind = Kind::compass;
  s.stamp = m.stamp;
  s.z = {m.heading_rad, 0.0, 0.0};
  s.r[0] = m.variance_rad2;
  FilterOutcome outcome = FilterOutcome::accepted;
  if (!std::isfinite(m.heading_rad) || !std::isfinite(m.variance_rad2)) {
    outcome = FilterOutcome::non_finite;
  } else if (!(m.variance_rad2 > 0.0)) {
    outcome = FilterOutcome::bad_covariance;
  }
  return submit_if_sound(s, outcome);
}

FilterOutcome FusingFilter::update(const PoseFixMeasurement& m) {
  Stored s;
  s.kind = Kind::pose_fix;
  s.stamp = m.stamp;
  s.z = {m.pose.x_m, m.pose.y_m, m.pose.theta_rad};
  s.r = m.covariance;
  FilterOutcome outcome = FilterOutcome::accepted;
  if (!all_finite(s.z.data(), 3) || !all_finite(m.covariance.data(), 9)) {
    outcome = FilterOutcome::non_finite;
  } else if (!positive_definite<3>(m.covariance)) {
    outcome = FilterOutcome::bad_covariance;
  }
  return submit_if_sound(s, outcome);
}

FilterOutcome FusingFilter::update(const PoseFix& fix) {
  if (!fix.valid()) {
    last_innovation_ = {};
    count(FilterOutcome::invalid_fix, 1);
    ++counters_.consecutive_rejections;
    return FilterOutcome::invalid_fix;
  }
  return update(PoseFixMeasurement{fix.stamp, fix.estimate.pose, fix.estimate.covariance});
}

// Files the measurement in the step it was captured in (the newest step at or before its
// capture time), in capture order within the step, and applies it: at once when it is
// the newest, otherwise by replaying the history from that step to now.
FilterOutcome FusingFilter::submit(const Stored& m) {
  FilterOutcome outcome = FilterOutcome::accepted;
  std::size_t age = 0;
  if (!started()) {
    outcome = FilterOutcome::not_started;
  } else {
    while (age < count_ && step_at_age(age).stamp > m.stamp) ++age;
    if (age == count_) {
      outcome = FilterOutcome::too_old;
    } else if (step_at_age(age).measurement_count == kMeasurementsPerStep) {
      outcome = FilterOutcome::history_full;
    }
  }
  if (outcome != FilterOutcome::accepted) {
    count(outcome, 1);
    ++counters_.consecutive_rejections;
    return outcome;
  }

  Step& step = step_at_age(age);
  // Capture order; equal capture times (the landmarks of one frame) keep their order of
  // arrival, so a frame delivered late as a whole gives what it gives on time.
  std::size_t at = step.measurement_count;
  while (at > 0 && step.measurements[at - 1].stamp > m.stamp) --at;
  for (std::size_t i = step.measurement_count; i > at; --i) step.measurements[i] = step.measurements[i - 1];
  step.measurements[at] = m;
  ++step.measurement_count;

  if (age == 0 && at + 1 == step.measurement_count) {
    innovation_ = {};
    outcome = apply(m);
    last_innovation_ = innovation_;
    step.measurements[at].outcome = outcome;
    count(outcome, 1);
  } else {
    ++counters_.late;
    step.measurements[at].outcome = FilterOutcome::not_started;  // marks "not applied yet" for the replay
    replay_from(age, at);
    outcome = step.measurements[at].outcome;
  }
  counters_.consecutive_rejections = outcome == FilterOutcome::accepted ? 0 : counters_.consecutive_rejections + 1;
  note_position_outcome(m, outcome);
  return outcome;
}

void FusingFilter::note_position_outcome(const Stored& m, FilterOutcome outcome) {
  if (m.kind == Kind::compass) return;
  if (outcome == FilterOutcome::accepted) {
    counters_.consecutive_position_gated = 0;
    return;
  }
  if (outcome != FilterOutcome::gated) return;
  if (++counters_.consecutive_position_gated < config_.widen_after_gated || config_.widen_after_gated == 0) return;
  counters_.consecutive_position_gated = 0;
  ++counters_.widened;
  const double xy = config_.widen_std_xy_m * config_.widen_std_xy_m;
  const double th = config_.widen_std_theta_rad * config_.widen_std_theta_rad;
  const Eigen::Matrix3d wider = Eigen::Vector3d(xy, xy, th).asDiagonal();
  p_ += wider;
  for (std::size_t a = 0; a < count_; ++a) step_at_age(a).prior_p += wider;
  condition();
}

double FusingFilter::discount_travel(hal::Timestamp from, hal::Timestamp to) {
  std::size_t oldest = count_;  // the oldest step changed; count_: none
  double taken = 0.0;
  // The oldest step's prior cannot be predicted again: its own prior is gone.
  for (std::size_t a = 0; a + 1 < count_; ++a) {
    Step& step = step_at_age(a);
    if (step.stamp <= from) break;
    if (step.stamp > to) continue;
    OdometryIncrement& u = step.increment;
    const double d2 = u.dx_m * u.dx_m + u.dy_m * u.dy_m;
    if (!(d2 > 0.0)) continue;
    taken += std::sqrt(d2);
    u.dx_m = 0.0;
    u.dy_m = 0.0;
    u.covariance[0] += d2;  // body x and y: the travel as one standard deviation
    u.covariance[4] += d2;
    bound_noise(u.covariance);
    oldest = a;
  }
  if (oldest == count_) return 0.0;
  replay_from(oldest + 1);
  ++counters_.travel_discounted;
  counters_.travel_discounted_m += taken;
  return taken;
}

// From the prior of the step `age` steps back: its measurements, then every later step's
// prediction and measurements, as they would have run had everything come on time. A
// replayed measurement whose fate changes moves from one counter to the other.
void FusingFilter::replay_from(std::size_t age, std::size_t target) {
  for (std::size_t a = age + 1; a-- > 0;) {
    Step& step = step_at_age(a);
    if (a == age) {
      x_ = step.prior_x;
      p_ = step.prior_p;
    } else {
      (void)propagate(step.increment);  // bounded Q and P: it succeeded once and cannot overflow now
      step.prior_x = x_;
      step.prior_p = p_;
    }
    for (std::size_t i = 0; i < step.measurement_count; ++i) {
      Stored& m = step.measurements[i];
      innovation_ = {};
      const FilterOutcome outcome = apply(m);
      if (a == age && i == target) last_innovation_ = innovation_;
      if (outcome != m.outcome) {
        if (m.outcome != FilterOutcome::not_started) count(m.outcome, -1);
        count(outcome, 1);
        m.outcome = outcome;
      }
    }
  }
}

FilterOutcome FusingFilter::apply(const Stored& m) {
  switch (m.kind) {
    case Kind::compass: {
      const Eigen::Matrix<double, 1, 1> innovation(hal::wrap_angle(m.z[0] - x_(2)));
      const Eigen::Matrix<double, 1, 3> h(0.0, 0.0, 1.0);
      const Eigen::Matrix<double, 1, 1> r(m.r[0]);
      return correct<1>(innovation, h, r);
    }
    case Kind::pose_fix: {
      const Vec3 innovation(m.z[0] - x_(0), m.z[1] - x_(1), hal::wrap_angle(m.z[2] - x_(2)));
      const Mat3 r = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.r.data());
      return correct<3>(innovation, Mat3::Identity(), r);
    }
    case Kind::bearing:
    case Kind::range_bearing: {
      // A bearing's sensor sits f = z[1] ahead of the centre: at (x + f cos, y + f sin).
      const double f = m.kind == Kind::bearing ? m.z[1] : 0.0;
      const double c = std::cos(x_(2)), s = std::sin(x_(2));
      const double dx = m.landmark[0] - x_(0) - f * c;
      const double dy = m.landmark[1] - x_(1) - f * s;
      const double q = dx * dx + dy * dy;
      // Within 1 mm of the landmark the bearing is undefined; beyond 1e12 m, q overflows.
      if (!(q > 1e-6) || !std::isfinite(q)) return FilterOutcome::degenerate;
      const double predicted_bearing = std::atan2(dy, dx) - x_(2);
      if (m.kind == Kind::bearing) {
        // z = atan2(dy, dx) - theta with (dx, dy) from the sensor;
        // dz/d(x, y, theta) = (dy/q, -dx/q, -1 - f (dx cos + dy sin) / q)
        const Eigen::Matrix<double, 1, 1> innovation(hal::wrap_angle(m.z[0] - predicted_bearing));
        const Eigen::Matrix<double, 1, 3> h(dy / q, -dx / q, -1.0 - f * (dx * c + dy * s) / q);
        const Eigen::Matrix<double, 1, 1> r(m.r[0]);
        return correct<1>(innovation, h, r);
      }
      // Range sqrt(q): d/d(x, y, theta) = (-dx/r, -dy/r, 0).
      const double range = std::sqrt(q);
      const Eigen::Vector2d innovation(m.z[0] - range, hal::wrap_angle(m.z[1] - predicted_bearing));
      Eigen::Matrix<double, 2, 3> h;
      h << -dx / range, -dy / range, 0.0,  //
          dy / q, -dx / q, -1.0;
      const Eigen::Matrix2d r = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(m.r.data());
      return correct<2>(innovation, h, r);
    }
  }
  return FilterOutcome::degenerate;
}

// The Kalman update with gate:
//   S = H P H^T + R,  d^2 = nu^T S^-1 nu  (rejected when d^2 > gate_chi2[M-1])
//   K = P H^T S^-1,   x' = x + K nu
//   P' = (I - K H) P (I - K H)^T + K R K^T   (Joseph form: symmetric and positive
//                                             semi-definite by construction, even with
//                                             a gain rounded off the optimum)
// Nothing is committed unless every result is finite.
template <int M>
FilterOutcome FusingFilter::correct(const Eigen::Matrix<double, M, 1>& innovation, const Eigen::Matrix<double, M, 3>& h,
                                    const Eigen::Matrix<double, M, M>& r) {
  if (!innovation.allFinite()) return FilterOutcome::non_finite;
  const Eigen::Matrix<double, M, 3> hp = h * p_;
  const Eigen::Matrix<double, M, M> s = hp * h.transpose() + r;
  if (!s.allFinite()) return FilterOutcome::non_finite;
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(s);
  if (llt.info() != Eigen::Success) return FilterOutcome::bad_covariance;
  if (!llt.matrixLLT().allFinite()) return FilterOutcome::non_finite;
  const Eigen::Matrix<double, M, 1> whitened = llt.matrixL().solve(innovation);
  const double d2 = whitened.squaredNorm();
  if (std::isnan(d2)) return FilterOutcome::non_finite;
  innovation_ = {M, d2, 2.0 * llt.matrixLLT().diagonal().array().log().sum()};
  if (d2 > config_.gate_chi2[static_cast<std::size_t>(M - 1)]) return FilterOutcome::gated;

  const Eigen::Matrix<double, 3, M> k = llt.solve(hp).transpose();  // P H^T S^-1, P symmetric
  Vec3 x = x_ + k * innovation;
  const Mat3 ikh = Mat3::Identity() - k * h;
  const Mat3 p = ikh * p_ * ikh.transpose() + k * r * k.transpose();
  if (!x.allFinite() || !p.allFinite()) return FilterOutcome::non_finite;
  x(2) = hal::wrap_angle(x(2));
  x_ = x;
  p_ = p;
  condition();
  return FilterOutcome::accepted;
}

// Symmetric, no axis above its ceiling, no direction below its floor.
// The ceiling scales an axis's row and column (a congruence, so the correlations and the
// definiteness stay); the floor, checked cheaply by Cholesky of D P D - I (D: the floor's
// inverse standard deviations), raises the eigenvalues of D P D to at least 1 only when
// some direction has fallen below it.
void FusingFilter::condition() {
  p_ = (0.5 * p_ + 0.5 * p_.transpose()).eval();  // halves first: no overflow near the largest double
  for (int i = 0; i < 3; ++i) {
    if (p_(i, i) > ceiling_var_(i)) {
      const double f = std::sqrt(ceiling_var_(i) / p_(i, i));
      p_.row(i) *= f;
      p_.col(i) *= f;
      ++counters_.ceiling_applied;
    }
  }
  const Mat3 scaled = floor_scale_.asDiagonal() * p_ * floor_scale_.asDiagonal();
  const Eigen::LLT<Mat3> above_floor(scaled - Mat3::Identity());
  if (above_floor.info() == Eigen::Success) return;
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(scaled);
  const Vec3 values = eig.eigenvalues().cwiseMax(1.0);
  const Mat3 raised = eig.eigenvectors() * values.asDiagonal() * eig.eigenvectors().transpose();
  const Vec3 unscale = floor_scale_.cwiseInverse();
  p_ = unscale.asDiagonal() * raised * unscale.asDiagonal();
  p_ = (0.5 * p_ + 0.5 * p_.transpose()).eval();  // halves first: no overflow near the largest double
  ++counters_.floor_applied;
}

FilterHealth FusingFilter::health() const {
  if (!started()) return {hal::HealthState::failed, "not started: no reset with a valid pose yet"};
  if (counters_.consecutive_rejections >= config_.degraded_after_rejections) {
    return {hal::HealthState::degraded, "measurements rejected in a row"};
  }
  if (counters_.consecutive_position_gated >= config_.degraded_after_rejections) {
    return {hal::HealthState::degraded, "landmarks gated in a row: the position may be wrong"};
  }
  const double xy_var = std::max(p_(0, 0), p_(1, 1));
  if (xy_var > config_.healthy_std_xy_m * config_.healthy_std_xy_m) {
    return {hal::HealthState::degraded, "position uncertain beyond the healthy limit"};
  }
  if (p_(2, 2) > config_.healthy_std_theta_rad * config_.healthy_std_theta_rad) {
    return {hal::HealthState::degraded, "heading uncertain beyond the healthy limit"};
  }
  return {hal::HealthState::ok, "tracking"};
}

}  // namespace touchline::localization
