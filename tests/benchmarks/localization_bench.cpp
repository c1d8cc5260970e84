// What one step of the fusing filter costs (issue #9: at most 2 us for an EKF predict plus
// one landmark update). Each case is a pair in the same run, on the same data:
//   <Case>/touchline  localization::FusingFilter: fixed-size Eigen, the guards, the floor
//                     and ceiling, and the history kept for late measurements
//   <Case>/baseline   the same filter written plainly with dynamic-size Eigen matrices
//                     (Eigen::MatrixXd, allocated per step), the same equations, gate,
//                     Joseph form, symmetrisation and floor check, without the history
// The cases: one odometry prediction followed by 1, 4 or 10 range-and-bearing landmark
// updates. The data: a robot on a 1 m circle round the field's centre, odometry and
// observations from its truth with fixed pseudo-random noise, 1000 steps repeated (the
// circle closes, so the filter keeps tracking however long the benchmark runs).
// EkfLateUpdate (unpaired) is one landmark update captured 10 steps (100 ms) late: the
// replay of those steps.
//
// The multi-hypothesis cycle (issue #9: at most 100 us for 12 hypotheses and 10
// observations per cycle), MhfCycle<H>Hyp<L>Landmarks, one predict and L landmark updates
// for each of H hypotheses, paired the same way:
//   <Case>/touchline  localization::MultiHypothesisFilter of H FusingFilters (weights from
//                     each one's innovation, the merge test of every pair each predict)
//   <Case>/baseline   H of the plain filters above in a std::vector, the same weights and
//                     pair test with dynamic-size matrices
// Every hypothesis starts within 2 cm of the truth and merging and pruning are off, so all
// H accept every landmark: the cycle's worst case.

#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/multi_hypothesis_filter.hpp"

namespace hal = touchline::hal;
namespace loc = touchline::localization;

namespace {

constexpr int kSteps = 1000;
constexpr std::int64_t kStepNs = 10'000'000;
constexpr std::array<std::array<double, 2>, 10> kLandmarks{{{4.5, 3.0},
                                                            {4.5, -3.0},
                                                            {-4.5, 3.0},
                                                            {-4.5, -3.0},
                                                            {0.0, 3.0},
                                                            {0.0, -3.0},
                                                            {4.5, 0.0},
                                                            {-4.5, 0.0},
                                                            {2.0, 3.0},
                                                            {-2.0, -3.0}}};

struct Data {
  std::vector<loc::OdometryIncrement> odometry;                      // stamps: the step index
  std::vector<std::array<loc::RangeBearingMeasurement, 10>> seen;  // per step, every landmark
};

const Data& data() {
  static const Data d = [] {
    Data out;
    std::mt19937_64 rng(5);
    std::normal_distribution<double> n01(0.0, 1.0);
    const double w = 2.0 * std::numbers::pi / kSteps;
    const double chord = 2.0 * std::sin(w / 2.0);
    for (int i = 1; i <= kSteps; ++i) {
      loc::OdometryIncrement u;
      u.dx_m = chord + 1e-3 * n01(rng);
      u.dtheta_rad = w + 1e-3 * n01(rng);
      u.covariance = {1e-6, 0, 0, 0, 1e-8, 0, 0, 0, 1e-6};
      out.odometry.push_back(u);
      const double a = w * i;
      const hal::Pose2 p{std::cos(a), std::sin(a), hal::wrap_angle(a + std::numbers::pi / 2)};
      std::array<loc::RangeBearingMeasurement, 10> seen{};
      for (std::size_t l = 0; l < kLandmarks.size(); ++l) {
        auto& m = seen[l];
        m.landmark_x_m = kLandmarks[l][0];
        m.landmark_y_m = kLandmarks[l][1];
        const double dx = m.landmark_x_m - p.x_m, dy = m.landmark_y_m - p.y_m;
        m.range_m = std::hypot(dx, dy) + 0.05 * n01(rng);
        m.bearing_rad = hal::wrap_angle(std::atan2(dy, dx) - p.theta_rad + 0.02 * n01(rng));
        m.covariance = {0.0025, 0, 0, 4e-4};
      }
      out.seen.push_back(seen);
    }
    return out;
  }();
  return d;
}

loc::PoseEstimate start() {
  loc::PoseEstimate e;
  e.pose = {1.0, 0.0, std::numbers::pi / 2};
  e.covariance = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01};
  return e;
}

// The plain filter: the same equations with dynamic-size matrices.
class PlainEkf {
 public:
  PlainEkf() : PlainEkf(start()) {}
  explicit PlainEkf(const loc::PoseEstimate& e) : x_(3), p_(3, 3), floor_(3) {
    x_ << e.pose.x_m, e.pose.y_m, e.pose.theta_rad;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) p_(i, j) = e.covariance[static_cast<std::size_t>(i * 3 + j)];
    }
    floor_ << 1e4, 1e4, 1e5;
  }

  bool predict(const loc::OdometryIncrement& u) {
    if (!std::isfinite(u.dx_m) || !std::isfinite(u.dy_m) || !std::isfinite(u.dtheta_rad)) return false;
    const double h = x_(2) + u.dtheta_rad / 2;
    const double c = std::cos(h), s = std::sin(h);
    const double sx = u.dx_m * c - u.dy_m * s, sy = u.dx_m * s + u.dy_m * c;
    Eigen::MatrixXd fx = Eigen::MatrixXd::Identity(3, 3);
    fx(0, 2) = -sy;
    fx(1, 2) = sx;
    Eigen::MatrixXd fu(3, 3);
    fu << c, -s, -sy / 2, s, c, sx / 2, 0, 0, 1;
    Eigen::MatrixXd q(3, 3);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) q(i, j) = u.covariance[static_cast<std::size_t>(i * 3 + j)];
    }
    p_ = fx * p_ * fx.transpose() + fu * q * fu.transpose();
    x_(0) += sx;
    x_(1) += sy;
    x_(2) = hal::wrap_angle(x_(2) + u.dtheta_rad);
    condition();
    return true;
  }

  // nis and log_det (when given) receive the innovation's nu^T S^-1 nu and ln det S.
  bool update(const loc::RangeBearingMeasurement& m, double* nis = nullptr, double* log_det = nullptr) {
    const double dx = m.landmark_x_m - x_(0), dy = m.landmark_y_m - x_(1);
    const double q = dx * dx + dy * dy;
    if (!(q > 1e-6) || !std::isfinite(q)) return false;
    const double r = std::sqrt(q);
    Eigen::VectorXd nu(2);
    nu << m.range_m - r, hal::wrap_angle(m.bearing_rad - (std::atan2(dy, dx) - x_(2)));
    Eigen::MatrixXd h(2, 3);
    h << -dx / r, -dy / r, 0, dy / q, -dx / q, -1;
    Eigen::MatrixXd rm(2, 2);
    rm << m.covariance[0], m.covariance[1], m.covariance[2], m.covariance[3];
    const Eigen::MatrixXd s = h * p_ * h.transpose() + rm;
    const Eigen::LLT<Eigen::MatrixXd> llt(s);
    if (llt.info() != Eigen::Success) return false;
    const double d2 = nu.dot(llt.solve(nu));
    if (nis != nullptr) *nis = d2;
    if (log_det != nullptr) *log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
    if (!(d2 <= 13.816)) return false;
    const Eigen::MatrixXd k = p_ * h.transpose() * llt.solve(Eigen::MatrixXd::Identity(2, 2));
    const Eigen::MatrixXd ikh = Eigen::MatrixXd::Identity(3, 3) - k * h;
    const Eigen::MatrixXd p = ikh * p_ * ikh.transpose() + k * rm * k.transpose();
    Eigen::VectorXd x = x_ + k * nu;
    if (!x.allFinite() || !p.allFinite()) return false;
    x(2) = hal::wrap_angle(x(2));
    x_ = x;
    p_ = p;
    condition();
    return true;
  }

  const Eigen::VectorXd& state() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return p_; }

 private:
  void condition() {
    p_ = (0.5 * (p_ + p_.transpose())).eval();
    const Eigen::MatrixXd scaled = floor_.asDiagonal() * p_ * floor_.asDiagonal();
    const Eigen::LLT<Eigen::MatrixXd> above(scaled - Eigen::MatrixXd::Identity(3, 3));
    if (above.info() == Eigen::Success) return;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    const Eigen::VectorXd v = eig.eigenvalues().cwiseMax(1.0);
    const Eigen::VectorXd un = floor_.cwiseInverse();
    p_ = un.asDiagonal() * (eig.eigenvectors() * v.asDiagonal() * eig.eigenvectors().transpose()) * un.asDiagonal();
  }

  Eigen::VectorXd x_;
  Eigen::MatrixXd p_;
  Eigen::VectorXd floor_;
};

// The measured loop, the same for every filter: one odometry step and `landmarks`
// range-bearing updates per iteration, from the same recorded data. `accepted` says
// whether an update's result counts as accepted (an outcome, or the baseline's bool).
// Sets the accepted_share counter.
template <class Filter, class Accepted>
void run_cycles(benchmark::State& state, Filter& filter, std::size_t landmarks, Accepted accepted) {
  const Data& d = data();
  std::int64_t step = 0;
  std::uint64_t count = 0;
  for (auto _ : state) {
    const auto i = static_cast<std::size_t>(step % kSteps);
    ++step;
    const hal::Timestamp now = hal::Timestamp::from_ns(step * kStepNs);
    loc::OdometryIncrement u = d.odometry[i];
    u.stamp = now;
    filter.predict(u);
    for (std::size_t l = 0; l < landmarks; ++l) {
      loc::RangeBearingMeasurement m = d.seen[i][l];
      m.stamp = now;
      count += accepted(filter.update(m)) ? 1 : 0;
    }
    benchmark::ClobberMemory();
  }
  state.counters["accepted_share"] =
      static_cast<double>(count) / static_cast<double>(state.iterations() * static_cast<std::int64_t>(landmarks));
}

constexpr auto kOutcomeAccepted = [](loc::FilterOutcome o) { return o == loc::FilterOutcome::accepted; };
constexpr auto kBoolAccepted = [](bool b) { return b; };

void ekf_touchline(benchmark::State& state, std::size_t landmarks) {
  loc::FusingFilter filter;
  filter.reset(start(), hal::Timestamp{});
  run_cycles(state, filter, landmarks, kOutcomeAccepted);
}

void ekf_baseline(benchmark::State& state, std::size_t landmarks) {
  PlainEkf filter;
  run_cycles(state, filter, landmarks, kBoolAccepted);
}

// A predict, and one landmark update captured 10 steps ago: the filter files it in its
// step and replays the 10 steps since (each with its own on-time update).
void ekf_late(benchmark::State& state) {
  const Data& d = data();
  loc::FusingFilter filter;
  filter.reset(start(), hal::Timestamp{});
  std::int64_t step = 0;
  for (auto _ : state) {
    const auto i = static_cast<std::size_t>(step % kSteps);
    ++step;
    const hal::Timestamp now = hal::Timestamp::from_ns(step * kStepNs);
    loc::OdometryIncrement u = d.odometry[i];
    u.stamp = now;
    filter.predict(u);
    loc::RangeBearingMeasurement m = d.seen[i][0];
    m.stamp = now;
    filter.update(m);
    if (step > 10) {
      loc::RangeBearingMeasurement late = d.seen[static_cast<std::size_t>((step - 11) % kSteps)][1];
      late.stamp = hal::Timestamp::from_ns((step - 10) * kStepNs);
      filter.update(late);
    }
    benchmark::DoNotOptimize(filter.state());
  }
  state.counters["late"] = static_cast<double>(filter.counters().late);
}

// ---- The multi-hypothesis filter: one cycle is a predict and L landmark updates, for each
// of H hypotheses, with their weights, and the merge test of every pair.

// H hypotheses round the start, 2 cm and 0.01 rad apart: every one tracks the robot and
// accepts every landmark, so each cycle does the full work (merging and pruning are off:
// merged, they would be one).
loc::PoseEstimate seed(std::size_t k, std::size_t h) {
  loc::PoseEstimate e = start();
  const double a = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(h);
  e.pose.x_m += 0.02 * std::cos(a);
  e.pose.y_m += 0.02 * std::sin(a);
  e.pose.theta_rad += 0.01 * std::sin(a);
  return e;
}

// The plain multi-hypothesis filter: PlainEkfs in a std::vector, log weights in an
// Eigen::VectorXd, the same likelihood (NIS capped at the gate), normalisation and pair
// test with MatrixXd.
class PlainMultiHypothesis {
 public:
  explicit PlainMultiHypothesis(std::size_t h) : log_weights_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(h))) {
    for (std::size_t k = 0; k < h; ++k) hypotheses_.emplace_back(seed(k, h));
  }

  void predict(const loc::OdometryIncrement& u) {
    for (auto& f : hypotheses_) f.predict(u);
    // The merge test (never merging here, as in the touchline case).
    for (std::size_t i = 0; i < hypotheses_.size(); ++i) {
      for (std::size_t j = i + 1; j < hypotheses_.size(); ++j) {
        Eigen::VectorXd e = hypotheses_[i].state() - hypotheses_[j].state();
        e(2) = hal::wrap_angle(e(2));
        const Eigen::MatrixXd sum = hypotheses_[i].covariance() + hypotheses_[j].covariance();
        const Eigen::LLT<Eigen::MatrixXd> llt(sum);
        merge_tests_ += e.dot(llt.solve(e)) < 0.0;
      }
    }
  }

  bool update(const loc::RangeBearingMeasurement& m) {
    bool any = false;
    for (std::size_t i = 0; i < hypotheses_.size(); ++i) {
      double nis = 0.0, log_det = 0.0;
      any = hypotheses_[i].update(m, &nis, &log_det) || any;
      log_weights_(static_cast<Eigen::Index>(i)) += -0.5 * (std::min(nis, 13.816) + log_det + 2.0 * std::log(2.0 * std::numbers::pi));
    }
    log_weights_.array() -= log_weights_.maxCoeff();
    return any;
  }

  const Eigen::VectorXd& best_state() const {
    Eigen::Index best = 0;
    log_weights_.maxCoeff(&best);
    return hypotheses_[static_cast<std::size_t>(best)].state();
  }
  std::size_t merge_tests() const { return merge_tests_; }

 private:
  std::vector<PlainEkf> hypotheses_;
  Eigen::VectorXd log_weights_;
  std::size_t merge_tests_ = 0;
};

void mhf_touchline(benchmark::State& state, std::size_t h, std::size_t landmarks) {
  loc::MultiHypothesisConfig config;
  config.max_hypotheses = h;
  config.merge_chi2 = 0.0;
  config.prune_ratio = 0.0;
  auto filter = std::make_unique<loc::MultiHypothesisFilter>(config);
  filter->reset(seed(0, h), hal::Timestamp{});
  for (std::size_t k = 1; k < h; ++k) filter->add(seed(k, h), hal::Timestamp{});
  run_cycles(state, *filter, landmarks, kOutcomeAccepted);
  state.counters["hypotheses"] = static_cast<double>(filter->hypotheses());
}

void mhf_baseline(benchmark::State& state, std::size_t h, std::size_t landmarks) {
  PlainMultiHypothesis filter(h);
  run_cycles(state, filter, landmarks, kBoolAccepted);
  state.counters["hypotheses"] = static_cast<double>(h);
}

}  // namespace

BENCHMARK_CAPTURE(ekf_touchline, one, 1)->Name("EkfStep/touchline")->UseRealTime();
BENCHMARK_CAPTURE(ekf_baseline, one, 1)->Name("EkfStep/baseline")->UseRealTime();
BENCHMARK_CAPTURE(ekf_touchline, four, 4)->Name("EkfStep4Landmarks/touchline")->UseRealTime();
BENCHMARK_CAPTURE(ekf_baseline, four, 4)->Name("EkfStep4Landmarks/baseline")->UseRealTime();
BENCHMARK_CAPTURE(ekf_touchline, ten, 10)->Name("EkfStep10Landmarks/touchline")->UseRealTime();
BENCHMARK_CAPTURE(ekf_baseline, ten, 10)->Name("EkfStep10Landmarks/baseline")->UseRealTime();
BENCHMARK(ekf_late)->Name("EkfLateUpdate10Steps")->UseRealTime();
BENCHMARK_CAPTURE(mhf_touchline, h12l10, 12, 10)->Name("MhfCycle12Hyp10Landmarks/touchline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_baseline, h12l10, 12, 10)->Name("MhfCycle12Hyp10Landmarks/baseline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_touchline, h1l10, 1, 10)->Name("MhfCycle1Hyp10Landmarks/touchline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_baseline, h1l10, 1, 10)->Name("MhfCycle1Hyp10Landmarks/baseline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_touchline, h4l10, 4, 10)->Name("MhfCycle4Hyp10Landmarks/touchline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_baseline, h4l10, 4, 10)->Name("MhfCycle4Hyp10Landmarks/baseline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_touchline, h12l1, 12, 1)->Name("MhfCycle12Hyp1Landmark/touchline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_baseline, h12l1, 12, 1)->Name("MhfCycle12Hyp1Landmark/baseline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_touchline, h12l4, 12, 4)->Name("MhfCycle12Hyp4Landmarks/touchline")->UseRealTime();
BENCHMARK_CAPTURE(mhf_baseline, h12l4, 12, 4)->Name("MhfCycle12Hyp4Landmarks/baseline")->UseRealTime();

BENCHMARK_MAIN();
