#pragma once
// The multi-hypothesis filter (issue #9, item 4): several FusingFilters side by side, each
// a hypothesis of the robot's pose with a weight, as B-Human's self-locator keeps them.
//
//   weights   every measurement goes to every hypothesis; each one's weight is multiplied
//             by the measurement's Gaussian likelihood under it, N(nu; 0, S) from its own
//             innovation nu and innovation covariance S (FusingFilter::last_innovation),
//             with the normalised innovation squared capped at the gate: a gated
//             measurement counts as one at the edge of the gate, so one false positive
//             cannot end a good hypothesis;
//   merging   two hypotheses closer than a Mahalanobis distance (of the difference of
//             their means under the sum of their covariances) become one: the heavier
//             keeps its state, with the two weights added;
//   pruning   a hypothesis whose weight falls below a share of the best one's is dropped;
//   spawning  a pose fix that no hypothesis accepts (every one gates it out, or there is
//             none yet) starts a hypothesis of its own instead of being lost: that is how
//             the filter starts unknown and how it finds the robot again after a
//             kidnapping. A late fix is started at its capture time and the odometry since
//             is applied to it;
//   symmetry  the field is the same after a rotation by 180 degrees about its centre. A
//             measurement flagged Symmetry::symmetric (a fix from features that cannot tell
//             the halves apart, an uncoloured landmark) means "this, or its mirror": each
//             hypothesis takes the one nearer to itself, and a fix that spawns also spawns
//             its mirror, so both halves are tracked until a distinguishing measurement (a
//             compass, a coloured landmark) weighs them apart.
//
// The estimate is the best (heaviest) hypothesis's. Its validity, in [0, 1], is the share
// of the last `validity_window` measurements that reached its Kalman update and were
// accepted (a measurement it never saw counts as not accepted, so a new hypothesis starts
// at 0), times its share of the total weight (1/2 while two mirrored hypotheses are
// equally likely).
//
// The capacity is fixed (kMaxHypotheses); the hypotheses (about 72 KB each, for their
// history of late measurements) are allocated once, on the heap, by the constructor, and
// nothing allocates afterwards.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "touchline/hal/time.hpp"
#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/odometry_increment.hpp"
#include "touchline/localization/pose_estimate.hpp"
#include "touchline/localization/pose_fix.hpp"

namespace touchline::localization {

// Whether a measurement tells the two halves of the field apart.
enum class Symmetry : std::uint8_t {
  distinguishing,  // as given
  symmetric,       // as given, or rotated by 180 degrees about the field's centre
};

struct MultiHypothesisConfig {
  FusingFilterConfig filter;       // of every hypothesis
  std::size_t max_hypotheses = 12;  // at most kMaxHypotheses
  // Merged when the squared Mahalanobis distance of two means, under the sum of their
  // covariances, is below this (the 3-dof chi-square 95% quantile); 0: never merge.
  double merge_chi2 = 7.815;
  // Dropped when a hypothesis's weight is below this share of the best one's; 0: never.
  double prune_ratio = 1e-4;
  // A spawned hypothesis's weight as a share of the best one's.
  double spawn_weight = 0.1;
  // Measurements in the validity score's window (1 to 32).
  std::size_t validity_window = 20;
  // Health is ok at or above this validity, degraded below it.
  double healthy_validity = 0.6;
  // The centre of the field's symmetry (the field frame's origin).
  double centre_x_m = 0.0;
  double centre_y_m = 0.0;
};

struct MultiHypothesisCounters {
  std::uint64_t predictions = 0;
  std::uint64_t measurements = 0;   // reached the hypotheses
  std::uint64_t accepted = 0;       // by at least one hypothesis
  std::uint64_t rejected_by_all = 0;
  // Inputs refused before any hypothesis saw them, by reason (the FilterOutcome's).
  std::uint64_t non_finite = 0;
  std::uint64_t bad_covariance = 0;
  std::uint64_t implausible = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t invalid_fix = 0;
  std::uint64_t too_old = 0;      // a fix to spawn from, captured before the odometry kept
  std::uint64_t not_started = 0;  // a landmark or compass measurement with no hypothesis
  std::uint64_t spawned = 0;      // hypotheses started from fixes (mirrors included)
  std::uint64_t replaced = 0;     // spawned in the place of the weakest, at capacity
  std::uint64_t merged = 0;
  std::uint64_t pruned = 0;
};

// One hypothesis, as the caller sees it.
struct HypothesisView {
  PoseEstimate estimate;
  double weight = 0.0;   // share of the total, in (0, 1]
  double support = 0.0;  // share of the validity window accepted
  std::uint64_t id = 0;  // 1, 2, ... in order of creation; 0: none
};

class MultiHypothesisFilter {
 public:
  static constexpr std::size_t kMaxHypotheses = 12;
  // Odometry kept to bring a late fix's new hypothesis up to now: as far back as a
  // hypothesis's own history reaches.
  static constexpr std::size_t kOdometryKept = FusingFilter::kHistory;

  // Throws std::invalid_argument for a configuration out of range (and for the filter's,
  // as FusingFilter does).
  explicit MultiHypothesisFilter(const MultiHypothesisConfig& config = {});

  // Forgets every hypothesis (and the odometry kept): the pose is unknown until a fix.
  void start_unknown();
  // Forgets every hypothesis and starts from `start` (and its mirror when symmetric).
  FilterOutcome reset(const PoseEstimate& start, hal::Timestamp stamp, Symmetry symmetry = Symmetry::distinguishing);
  // Adds a hypothesis with the best one's weight (e.g. to seed several over the field);
  // at capacity it replaces the weakest. `stamp` as for a fix.
  FilterOutcome add(const PoseEstimate& start, hal::Timestamp stamp);

  FilterOutcome predict(const OdometryIncrement& increment);
  // Each returns accepted when some hypothesis accepted the measurement (or, for a fix,
  // when it spawned one); otherwise the best hypothesis's outcome, or the reason the input
  // was refused before any hypothesis saw it.
  FilterOutcome update(const BearingMeasurement& m, Symmetry symmetry = Symmetry::distinguishing);
  FilterOutcome update(const RangeBearingMeasurement& m, Symmetry symmetry = Symmetry::distinguishing);
  FilterOutcome update(const CompassMeasurement& m);
  FilterOutcome update(const PoseFixMeasurement& m, Symmetry symmetry = Symmetry::distinguishing);
  FilterOutcome update(const PoseFix& fix, Symmetry symmetry = Symmetry::distinguishing);

  std::size_t hypotheses() const { return active_; }
  // The i-th hypothesis (i < hypotheses()), in slot order, not by weight.
  HypothesisView hypothesis(std::size_t i) const;
  // The best hypothesis's estimate (zeros when there is none) and its validity in [0, 1].
  PoseEstimate estimate() const;
  double validity() const;
  std::uint64_t best_id() const;

  const MultiHypothesisCounters& counters() const { return counters_; }
  // failed: no hypothesis; degraded: validity below healthy_validity; ok otherwise.
  FilterHealth health() const;
  const MultiHypothesisConfig& config() const { return config_; }

 private:
  struct Slot {
    FusingFilter filter;
    bool active = false;
    double log_weight = 0.0;     // relative: the best is 0 after every normalisation
    std::uint32_t recent = 0;    // bit i: the i-th latest measurement was accepted
    std::uint32_t recent_seen = 0;
    std::uint64_t id = 0;
  };

  template <class M>
  FilterOutcome fan_out(const M& m, Symmetry symmetry);
  FilterOutcome spawn(const PoseEstimate& start, hal::Timestamp stamp, double log_weight);
  FilterOutcome update_fix(const PoseFixMeasurement& m, Symmetry symmetry);
  void merge_and_prune();
  void normalise();
  void deactivate(Slot& s);
  int best_slot() const;
  FilterOutcome refuse(FilterOutcome reason);  // counts an input refused before the hypotheses
  PoseEstimate mirrored(const PoseEstimate& e) const;

  MultiHypothesisConfig config_;
  std::unique_ptr<Slot[]> slots_;  // kMaxHypotheses, allocated once
  std::size_t active_ = 0;
  int best_ = -1;
  std::uint64_t next_id_ = 1;
  std::array<OdometryIncrement, kOdometryKept> odometry_{};
  std::size_t odometry_newest_ = 0;
  std::size_t odometry_count_ = 0;
  MultiHypothesisCounters counters_;
};

}  // namespace touchline::localization
