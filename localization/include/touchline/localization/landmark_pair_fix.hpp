#pragma once
// Two known landmarks, each seen with a range and a bearing, give the whole pose: the
// heading from the direction of the line between them (as seen, against as known), the
// position from either one's place minus its sighting, turned by that heading (their mean).
// Two corners of one goal make such a pair: the fix the multi-hypothesis filter spawns a
// hypothesis from when the robot was kidnapped. The covariance is the measurements'
// carried through the Jacobian of the whole computation (central differences).
//
// Allocates nothing.

#include "touchline/localization/fusing_filter.hpp"
#include "touchline/localization/pose_fix.hpp"

namespace touchline::localization {

struct LandmarkPairConfig {
  double min_baseline_m = 0.1;  // nearer landmarks: landmarks_too_close
};

// At the later of the two capture times. Statuses: bad_measurement (not finite, a range
// not positive, a covariance not positive definite), landmarks_too_close,
// ill_conditioned (the propagated covariance is not positive definite).
PoseFix landmark_pair_fix(const RangeBearingMeasurement& a, const RangeBearingMeasurement& b,
                          const LandmarkPairConfig& config = {});

}  // namespace touchline::localization
