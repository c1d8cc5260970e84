#pragma once
// A pose with its covariance, as every localization method and filter publishes it.

#include <array>

#include "touchline/hal/geometry.hpp"
#include "touchline/hal/hash_append.hpp"

namespace touchline::localization {

struct PoseEstimate {
  hal::Pose2 pose;
  // Row-major 3x3 covariance of (x_m, y_m, theta_rad). A plain array, not an Eigen
  // matrix, so the estimate is trivially copyable and can travel on a channel.
  std::array<double, 9> covariance{};

  double cov(int row, int col) const { return covariance[static_cast<std::size_t>(row * 3 + col)]; }
};

template <class H> void hash_append(H& h, const PoseEstimate& e) {
  hash_append(h, e.pose);
  for (double c : e.covariance) hash_append(h, c);
}

}  // namespace touchline::localization
