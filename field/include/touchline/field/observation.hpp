#pragma once
// What perception reports of a landmark: which one, how far, at what bearing, how sure,
// and when. Produced by the vision pipeline on real frames, or by the percept oracle
// straight from the simulated world's truth; consumed by localization.

#include <cstdint>

#include "touchline/hal/time.hpp"

namespace touchline::field {

enum class LandmarkKind : std::uint8_t { pole, beacon, coded, corner, goal };

struct LandmarkObservation {
  LandmarkKind kind = LandmarkKind::pole;
  std::uint16_t index = 0;      // into the field's list of that kind
  double range_m = 0.0;         // from the robot's centre, in the floor plane
  double bearing_rad = 0.0;     // in the robot's frame, counter-clockwise from its heading
  double range_std_m = 0.0;     // the observer's own estimate of its noise
  double bearing_std_rad = 0.0;
  hal::Timestamp stamp;         // capture time
};

}  // namespace touchline::field
