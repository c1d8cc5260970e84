#pragma once
// The head's landmark search of AVBSLS (paper 000, section 3.2) and SAURO (paper 002, the
// navigation's step 2): look for a complete landmark by turning the head, and look at it
// still. The head steps across its pan range by less than the lens's view and holds
// still at each step until a frame exposed after it stopped has been seen (a moving
// camera smears what it sees); a landmark cut by the frame's edge, or partly hidden,
// re-centres the head on it for another still look. Allocation-free.

#include <array>
#include <cstddef>
#include <cstdint>

#include "touchline/behaviour/head_request.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::behaviour {

struct LandmarkSearchConfig {
  double pan_min_rad = -1.5;
  double pan_max_rad = 1.5;
  double tilt_rad = 0.0;
  double step_rad = 0.6;        // less than the view (60 degrees): successive looks overlap
  double hold_s = 0.15;         // still at least this long, and until a frame exposed after the stop
  double settled_rad = 0.02;    // the head is there
};

// What one frame showed: the landmarks found, each whole or cut, by bearing.
struct LandmarkView {
  static constexpr std::size_t kMax = 8;
  std::uint64_t frame = 0;  // changes with every processed frame
  hal::Timestamp capture_time;
  std::size_t count = 0;
  std::array<double, kMax> bearing_rad{};  // from the robot's heading, left positive
  std::array<bool, kMax> complete{};
};

struct LandmarkSearchCounters {
  std::uint64_t looks = 0;        // still looks, each with a frame exposed while still
  std::uint64_t recentred = 0;    // looks at a landmark that was cut
  std::uint64_t whole_seen = 0;   // still looks that saw a whole landmark
};

class LandmarkSearch {
 public:
  explicit LandmarkSearch(const LandmarkSearchConfig& config);

  // Where the head should look now, given its last read and the newest frame's landmarks.
  HeadRequest step(hal::Timestamp now, double head_pan_rad, bool head_moving, const LandmarkView& view);
  const LandmarkSearchCounters& counters() const { return counters_; }

 private:
  LandmarkSearchConfig config_;
  LandmarkSearchCounters counters_;
  double target_rad_ = 0.0;
  double direction_ = 1.0;
  bool holding_ = false;
  hal::Timestamp still_since_{};
  bool recentring_ = false;  // this look is a re-centre: no second one from it
  bool saw_still_frame_ = false;
  bool cut_seen_ = false;
  double cut_bearing_rad_ = 0.0;
  bool whole_seen_ = false;
  std::uint64_t last_frame_ = 0;
};

}  // namespace touchline::behaviour
