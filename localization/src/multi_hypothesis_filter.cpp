#include "touchline/localization/multi_hypothesis_filter.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace touchline::localization {

namespace {

// Refused by the checks of the input itself: no hypothesis would take it, whatever its state.
bool input_refused(FilterOutcome o) {
  return o == FilterOutcome::non_finite || o == FilterOutcome::bad_covariance || o == FilterOutcome::invalid_fix;
}

bool finite(double v) { return std::isfinite(v); }

// ln N(nu; 0, S) = -(nu^T S^-1 nu + ln det S + M ln 2 pi) / 2, with nu^T S^-1 nu capped at
// the gate of the measurement's dimension.
double log_likelihood(const Innovation& in, const FusingFilterConfig& config) {
  const double nis = std::min(in.nis, config.gate_chi2[static_cast<std::size_t>(in.dimension - 1)]);
  return -0.5 * (nis + in.log_det_s + in.dimension * std::log(2.0 * std::numbers::pi));
}

// The candidate a hypothesis takes from a symmetric measurement: the landmark as given or
// its mirror, whichever the hypothesis's state explains better.
struct Centre {
  double x = 0.0, y = 0.0;
};

BearingMeasurement associate(const BearingMeasurement& m, const Eigen::Vector3d& x, Symmetry symmetry,
                             Centre c) {
  if (symmetry == Symmetry::distinguishing) return m;
  BearingMeasurement mirror = m;
  mirror.landmark_x_m = 2.0 * c.x - m.landmark_x_m;
  mirror.landmark_y_m = 2.0 * c.y - m.landmark_y_m;
  auto miss = [&](const BearingMeasurement& b) {
    return std::abs(hal::wrap_angle(b.bearing_rad - (std::atan2(b.landmark_y_m - x(1), b.landmark_x_m - x(0)) - x(2))));
  };
  return miss(mirror) < miss(m) ? mirror : m;
}

RangeBearingMeasurement associate(const RangeBearingMeasurement& m, const Eigen::Vector3d& x, Symmetry symmetry,
                                  Centre c) {
  if (symmetry == Symmetry::distinguishing) return m;
  RangeBearingMeasurement mirror = m;
  mirror.landmark_x_m = 2.0 * c.x - m.landmark_x_m;
  mirror.landmark_y_m = 2.0 * c.y - m.landmark_y_m;
  // Where the hypothesis puts what it saw; the candidate nearer to that point.
  const double seen_x = x(0) + m.range_m * std::cos(x(2) + m.bearing_rad);
  const double seen_y = x(1) + m.range_m * std::sin(x(2) + m.bearing_rad);
  auto miss = [&](const RangeBearingMeasurement& r) {
    return std::hypot(r.landmark_x_m - seen_x, r.landmark_y_m - seen_y);
  };
  return miss(mirror) < miss(m) ? mirror : m;
}

PoseFixMeasurement mirror_fix(const PoseFixMeasurement& m, Centre c) {
  PoseFixMeasurement out = m;
  out.pose = {2.0 * c.x - m.pose.x_m, 2.0 * c.y - m.pose.y_m, hal::wrap_angle(m.pose.theta_rad + std::numbers::pi)};
  // J P J^T with J = diag(-1, -1, 1): the position-heading correlations change sign.
  for (std::size_t i : {2u, 5u, 6u, 7u}) out.covariance[i] = -m.covariance[i];
  return out;
}

PoseFixMeasurement associate(const PoseFixMeasurement& m, const Eigen::Vector3d& x, Symmetry symmetry, Centre c) {
  if (symmetry == Symmetry::distinguishing) return m;
  const PoseFixMeasurement mirror = mirror_fix(m, c);
  // Metres and radians added: both halves are metres apart, so the choice is never close.
  auto miss = [&](const PoseFixMeasurement& f) {
    const double dx = f.pose.x_m - x(0), dy = f.pose.y_m - x(1), dt = hal::wrap_angle(f.pose.theta_rad - x(2));
    return dx * dx + dy * dy + dt * dt;
  };
  return miss(mirror) < miss(m) ? mirror : m;
}

CompassMeasurement associate(const CompassMeasurement& m, const Eigen::Vector3d&, Symmetry, Centre) { return m; }

PoseEstimate estimate_of(const PoseFixMeasurement& m) {
  PoseEstimate e;
  e.pose = m.pose;
  e.covariance = m.covariance;
  return e;
}

}  // namespace

MultiHypothesisFilter::MultiHypothesisFilter(const MultiHypothesisConfig& config) : config_(config) {
  if (config.max_hypotheses < 1 || config.max_hypotheses > kMaxHypotheses) {
    throw std::invalid_argument("multi-hypothesis filter: max_hypotheses must be 1 to 12");
  }
  if (!finite(config.merge_chi2) || config.merge_chi2 < 0.0) {
    throw std::invalid_argument("multi-hypothesis filter: merge_chi2 must be finite and not negative");
  }
  if (!(config.prune_ratio >= 0.0 && config.prune_ratio < 1.0)) {
    throw std::invalid_argument("multi-hypothesis filter: prune_ratio must be in [0, 1)");
  }
  if (!(config.spawn_weight > 0.0 && config.spawn_weight <= 1.0)) {
    throw std::invalid_argument("multi-hypothesis filter: spawn_weight must be in (0, 1]");
  }
  if (config.validity_window < 1 || config.validity_window > 32) {
    throw std::invalid_argument("multi-hypothesis filter: validity_window must be 1 to 32");
  }
  if (!(config.healthy_validity >= 0.0 && config.healthy_validity <= 1.0)) {
    throw std::invalid_argument("multi-hypothesis filter: healthy_validity must be in [0, 1]");
  }
  if (!finite(config.centre_x_m) || !finite(config.centre_y_m)) {
    throw std::invalid_argument("multi-hypothesis filter: the field's centre must be finite");
  }
  const FusingFilter prototype(config.filter);  // throws for a bad filter configuration
  slots_ = std::make_unique<Slot[]>(kMaxHypotheses);
  for (std::size_t i = 0; i < kMaxHypotheses; ++i) slots_[i].filter = prototype;
}

void MultiHypothesisFilter::start_unknown() {
  for (std::size_t i = 0; i < kMaxHypotheses; ++i) slots_[i].active = false;
  active_ = 0;
  best_ = -1;
  odometry_count_ = 0;
}

FilterOutcome MultiHypothesisFilter::reset(const PoseEstimate& start, hal::Timestamp stamp, Symmetry symmetry) {
  start_unknown();
  const FilterOutcome outcome = spawn(start, stamp, 0.0);
  if (outcome != FilterOutcome::accepted) return refuse(outcome);
  if (symmetry == Symmetry::symmetric) {
    const PoseFixMeasurement m{stamp, start.pose, start.covariance};
    (void)spawn(estimate_of(mirror_fix(m, {config_.centre_x_m, config_.centre_y_m})), stamp, 0.0);
  }
  return FilterOutcome::accepted;
}

FilterOutcome MultiHypothesisFilter::add(const PoseEstimate& start, hal::Timestamp stamp) {
  const FilterOutcome outcome = spawn(start, stamp, 0.0);
  return outcome == FilterOutcome::accepted ? outcome : refuse(outcome);
}

FilterOutcome MultiHypothesisFilter::refuse(FilterOutcome reason) {
  switch (reason) {
    case FilterOutcome::non_finite: ++counters_.non_finite; break;
    case FilterOutcome::bad_covariance: ++counters_.bad_covariance; break;
    case FilterOutcome::implausible: ++counters_.implausible; break;
    case FilterOutcome::out_of_order: ++counters_.out_of_order; break;
    case FilterOutcome::invalid_fix: ++counters_.invalid_fix; break;
    case FilterOutcome::too_old: ++counters_.too_old; break;
    case FilterOutcome::not_started: ++counters_.not_started; break;
    default: break;
  }
  return reason;
}

// A new hypothesis at `start`, in a free slot or in the weakest one's (never the best's,
// nor one spawned by the same call: `log_weight` above the weakest is what decides). A
// fix captured before the newest odometry step starts there and is brought up to now
// with the odometry kept; one captured after it starts at it (as FusingFilter applies
// such a measurement).
FilterOutcome MultiHypothesisFilter::spawn(const PoseEstimate& start, hal::Timestamp stamp, double log_weight) {
  hal::Timestamp at = stamp;
  std::size_t replay = 0;  // how many of the newest increments come after `at`
  if (odometry_count_ > 0) {
    const auto increment = [&](std::size_t age) -> const OdometryIncrement& {
      return odometry_[(odometry_newest_ + kOdometryKept - age) % kOdometryKept];
    };
    if (!(stamp < increment(0).stamp)) {
      at = increment(0).stamp;
    } else {
      while (replay < odometry_count_ && increment(replay).stamp > stamp) ++replay;
      if (replay == odometry_count_ && odometry_count_ == kOdometryKept) return FilterOutcome::too_old;
    }
  }
  Slot* slot = nullptr;
  for (std::size_t i = 0; i < config_.max_hypotheses && slot == nullptr; ++i) {
    if (!slots_[i].active) slot = &slots_[i];
  }
  bool replacing = false;
  if (slot == nullptr) {
    for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
      Slot& s = slots_[i];
      if (static_cast<int>(i) == best_ || s.log_weight >= log_weight) continue;
      if (slot == nullptr || s.log_weight < slot->log_weight) slot = &s;
    }
    if (slot == nullptr) return FilterOutcome::gated;  // every hypothesis outweighs the newcomer
    replacing = true;
  }
  // reset() checks the start and changes nothing when it refuses it.
  const FilterOutcome outcome = slot->filter.reset(start, at);
  if (outcome != FilterOutcome::accepted) return outcome;
  for (std::size_t age = replay; age-- > 0;) {
    (void)slot->filter.predict(odometry_[(odometry_newest_ + kOdometryKept - age) % kOdometryKept]);
  }
  if (replacing) {
    ++counters_.replaced;
  } else {
    ++active_;
  }
  slot->active = true;
  slot->log_weight = log_weight;
  slot->recent = 0;
  slot->recent_seen = 0;
  slot->id = next_id_++;
  ++counters_.spawned;
  normalise();
  return FilterOutcome::accepted;
}

FilterOutcome MultiHypothesisFilter::predict(const OdometryIncrement& u) {
  const FilterOutcome checked = FusingFilter::check(u, config_.filter);
  if (checked != FilterOutcome::accepted) return refuse(checked);
  if (odometry_count_ > 0 && !(u.stamp > odometry_[odometry_newest_].stamp)) return refuse(FilterOutcome::out_of_order);
  odometry_newest_ = (odometry_newest_ + 1) % kOdometryKept;
  odometry_[odometry_newest_] = u;
  odometry_count_ = std::min(odometry_count_ + 1, kOdometryKept);
  for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
    // A hypothesis started after this step's end (from a fix newer than the odometry)
    // refuses it as out of order: the motion was before its start.
    if (slots_[i].active) (void)slots_[i].filter.predict(u);
  }
  ++counters_.predictions;
  merge_and_prune();
  return FilterOutcome::accepted;
}

// Every hypothesis takes the measurement (the best first: an input its checks refuse is
// refused for all); each weight is multiplied by the measurement's likelihood under it.
// A hypothesis the measurement never reached (too old for it, degenerate geometry) is
// given the best likelihood of the others: it learnt nothing, and is not punished for it.
template <class M>
FilterOutcome MultiHypothesisFilter::fan_out(const M& m, Symmetry symmetry) {
  const Centre centre{config_.centre_x_m, config_.centre_y_m};
  if (active_ == 0) {
    // No hypothesis: an inactive filter's checks still tell a bad input from a good one.
    const FilterOutcome o = slots_[0].filter.update(m);
    return refuse(input_refused(o) ? o : FilterOutcome::not_started);
  }
  std::array<double, kMaxHypotheses> ll{};
  std::array<bool, kMaxHypotheses> reached{};
  double best_ll = -std::numeric_limits<double>::infinity();
  bool any_reached = false, any_accepted = false;
  FilterOutcome best_outcome = FilterOutcome::accepted;
  const std::size_t first = static_cast<std::size_t>(best_);
  for (std::size_t n = 0; n < config_.max_hypotheses; ++n) {
    const std::size_t i = n == 0 ? first : (n <= first ? n - 1 : n);
    Slot& s = slots_[i];
    if (!s.active) continue;
    const FilterOutcome o = s.filter.update(associate(m, s.filter.state(), symmetry, centre));
    if (n == 0) {
      if (input_refused(o)) return refuse(o);
      best_outcome = o;
    }
    any_accepted = any_accepted || o == FilterOutcome::accepted;
    const Innovation& in = s.filter.last_innovation();
    if (in.dimension == 0) continue;
    reached[i] = true;
    any_reached = true;
    ll[i] = log_likelihood(in, config_.filter);
    best_ll = std::max(best_ll, ll[i]);
    s.recent = (s.recent << 1) | (o == FilterOutcome::accepted ? 1u : 0u);
    s.recent_seen = std::min<std::uint32_t>(s.recent_seen + 1, 32);
  }
  ++counters_.measurements;
  if (any_reached) {
    for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
      if (slots_[i].active) slots_[i].log_weight += reached[i] ? ll[i] : best_ll;
    }
    normalise();
  }
  if (any_accepted) {
    ++counters_.accepted;
    return FilterOutcome::accepted;
  }
  ++counters_.rejected_by_all;
  return best_outcome;
}

FilterOutcome MultiHypothesisFilter::update(const BearingMeasurement& m, Symmetry symmetry) {
  return fan_out(m, symmetry);
}
FilterOutcome MultiHypothesisFilter::update(const RangeBearingMeasurement& m, Symmetry symmetry) {
  return fan_out(m, symmetry);
}
FilterOutcome MultiHypothesisFilter::update(const CompassMeasurement& m) {
  return fan_out(m, Symmetry::distinguishing);
}
FilterOutcome MultiHypothesisFilter::update(const PoseFixMeasurement& m, Symmetry symmetry) {
  return update_fix(m, symmetry);
}
FilterOutcome MultiHypothesisFilter::update(const PoseFix& fix, Symmetry symmetry) {
  if (!fix.valid()) return refuse(FilterOutcome::invalid_fix);
  return update_fix(PoseFixMeasurement{fix.stamp, fix.estimate.pose, fix.estimate.covariance}, symmetry);
}

// A fix every hypothesis gates out (or that finds none) starts one of its own, and its
// mirror when it cannot tell the halves apart, at spawn_weight of the best one's weight.
FilterOutcome MultiHypothesisFilter::update_fix(const PoseFixMeasurement& m, Symmetry symmetry) {
  FilterOutcome outcome = FilterOutcome::not_started;
  const bool first = active_ == 0;
  if (!first) {
    outcome = fan_out(m, symmetry);
    if (outcome == FilterOutcome::accepted || input_refused(outcome)) return outcome;
  }
  const double log_weight = first ? 0.0 : std::log(config_.spawn_weight);
  const FilterOutcome spawned = spawn(estimate_of(m), m.stamp, log_weight);
  if (spawned != FilterOutcome::accepted) {
    // A refused start is a refused input; a full house of heavier hypotheses is not.
    if (spawned == FilterOutcome::gated) return outcome;
    return refuse(spawned);
  }
  if (symmetry == Symmetry::symmetric) {
    // The best is still at 0 after normalise() (or is the fix itself): the same weight.
    (void)spawn(estimate_of(mirror_fix(m, {config_.centre_x_m, config_.centre_y_m})), m.stamp, log_weight);
  }
  return FilterOutcome::accepted;
}

// Pairs closer than the merge distance become the heavier of the two, with both weights;
// then hypotheses far lighter than the best are dropped.
void MultiHypothesisFilter::merge_and_prune() {
  for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
    if (!slots_[i].active) continue;
    for (std::size_t j = i + 1; j < config_.max_hypotheses && slots_[i].active; ++j) {
      if (!slots_[j].active) continue;
      const Eigen::Vector3d& xi = slots_[i].filter.state();
      const Eigen::Vector3d& xj = slots_[j].filter.state();
      const Eigen::Vector3d e(xi(0) - xj(0), xi(1) - xj(1), hal::wrap_angle(xi(2) - xj(2)));
      const Eigen::LLT<Eigen::Matrix3d> llt(slots_[i].filter.covariance() + slots_[j].filter.covariance());
      if (llt.info() != Eigen::Success) continue;  // cannot happen: both are above the floor
      const double d2 = llt.matrixL().solve(e).squaredNorm();
      if (!(d2 < config_.merge_chi2)) continue;
      Slot& keep = slots_[i].log_weight >= slots_[j].log_weight ? slots_[i] : slots_[j];
      Slot& drop = &keep == &slots_[i] ? slots_[j] : slots_[i];
      const double hi = std::max(keep.log_weight, drop.log_weight);
      const double lo = std::min(keep.log_weight, drop.log_weight);
      keep.log_weight = hi + std::log1p(std::exp(lo - hi));
      deactivate(drop);
      ++counters_.merged;
    }
  }
  normalise();
  if (config_.prune_ratio > 0.0) {
    const double floor = std::log(config_.prune_ratio);
    for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
      if (slots_[i].active && static_cast<int>(i) != best_ && slots_[i].log_weight < floor) {
        deactivate(slots_[i]);
        ++counters_.pruned;
      }
    }
  }
}

void MultiHypothesisFilter::deactivate(Slot& s) {
  s.active = false;
  --active_;
}

// The heaviest hypothesis is the best; every log weight is made relative to it, so none
// drifts towards underflow however many measurements pass.
void MultiHypothesisFilter::normalise() {
  best_ = -1;
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
    if (slots_[i].active && slots_[i].log_weight > top) {
      top = slots_[i].log_weight;
      best_ = static_cast<int>(i);
    }
  }
  if (best_ < 0) return;
  for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
    if (slots_[i].active) slots_[i].log_weight -= top;
  }
}

HypothesisView MultiHypothesisFilter::hypothesis(std::size_t n) const {
  double total = 0.0;
  for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
    if (slots_[i].active) total += std::exp(slots_[i].log_weight);
  }
  for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
    const Slot& s = slots_[i];
    if (!s.active || n-- > 0) continue;
    const std::uint32_t mask = config_.validity_window == 32 ? ~0u : (1u << config_.validity_window) - 1u;
    return {s.filter.estimate(), std::exp(s.log_weight) / total,
            static_cast<double>(std::popcount(s.recent & mask)) / static_cast<double>(config_.validity_window), s.id};
  }
  return {};
}

PoseEstimate MultiHypothesisFilter::estimate() const {
  return best_ < 0 ? PoseEstimate{} : slots_[static_cast<std::size_t>(best_)].filter.estimate();
}

std::uint64_t MultiHypothesisFilter::best_id() const {
  return best_ < 0 ? 0 : slots_[static_cast<std::size_t>(best_)].id;
}

double MultiHypothesisFilter::validity() const {
  if (best_ < 0) return 0.0;
  double total = 0.0;
  for (std::size_t i = 0; i < config_.max_hypotheses; ++i) {
    if (slots_[i].active) total += std::exp(slots_[i].log_weight);
  }
  const Slot& b = slots_[static_cast<std::size_t>(best_)];
  const std::uint32_t mask = config_.validity_window == 32 ? ~0u : (1u << config_.validity_window) - 1u;
  const double support = static_cast<double>(std::popcount(b.recent & mask)) / static_cast<double>(config_.validity_window);
  return support / total;  // the best's log weight is 0: its share is 1 / total
}

FilterHealth MultiHypothesisFilter::health() const {
  if (best_ < 0) return {hal::HealthState::failed, "no hypothesis: the pose is unknown until a fix"};
  if (validity() < config_.healthy_validity) {
    return {hal::HealthState::degraded, "best hypothesis weakly supported or ambiguous"};
  }
  return {hal::HealthState::ok, "tracking"};
}

}  // namespace touchline::localization
