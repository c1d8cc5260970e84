#pragma once
// A percept oracle (as in B-Human): landmark observations made straight from the simulated
// world's truth, with configurable noise, recognition rate, false positives, field of view
// and maximum distance, so the filters of localization can be tested without rendering and
// without a vision pipeline.
//
// A landmark is seen when it lies within max_range_m and within the camera's horizontal
// field of view (centred on the robot's heading plus the head's pan, when use_head), and
// not behind an inner wall; a coded landmark only from its printed side (within 75
// degrees of its facing). Each one
// seen is reported with probability recognition_rate, its range with relative Gaussian
// noise and its bearing with absolute Gaussian noise. With probability false_positive_rate
// per call, one made-up observation of a random landmark is added.

#include <random>
#include <span>

#include "touchline/field/field.hpp"
#include "touchline/field/observation.hpp"
#include "touchline/mocks/sim_world.hpp"

namespace touchline::mocks {

struct PerceptOracleConfig {
  double max_range_m = 5.0;
  double fov_rad = 1.05;             // 60 degrees
  bool use_head = true;
  double range_noise_rel = 0.05;     // standard deviation, as a share of the range
  double bearing_noise_rad = 0.02;
  double recognition_rate = 0.9;
  double false_positive_rate = 0.02;
};

class PerceptOracle {
 public:
  PerceptOracle(SimWorld& world, field::Field field, PerceptOracleConfig config, std::uint64_t seed);

  // The observations at time `t`, into `out`; returns how many (at most out.size()).
  std::size_t observe(hal::Timestamp t, std::span<field::LandmarkObservation> out);

  // Where a landmark is, in the field frame's floor plane.
  std::array<double, 2> position(field::LandmarkKind kind, std::size_t index) const;
  std::size_t count(field::LandmarkKind kind) const;

 private:
  bool hidden_by_wall(double x0, double y0, double x1, double y1) const;

  SimWorld& world_;
  field::Field field_;
  PerceptOracleConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

}  // namespace touchline::mocks
