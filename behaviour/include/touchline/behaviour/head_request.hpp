#pragma once
// What a behaviour asks of the pan/tilt head; the head task carries it out (a new goal
// only when it moved, so a servo on its way is not commanded again and again).

#include <cstdint>

namespace touchline::behaviour {

// Sweep the pan range on its own, or look at given angles.
struct HeadRequest {
  enum class Mode : std::uint8_t { sweep, look };
  Mode mode = Mode::sweep;
  double pan_rad = 0.0;   // left positive
  double tilt_rad = 0.0;  // up positive
};

}  // namespace touchline::behaviour
