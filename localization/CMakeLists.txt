# localization: geometry, odometry, and (issues #8, #9) vision and the papers' methods.
# Depends on hal value types and Eigen; never on a driver or a mock.
touchline_library(localization SOURCES
  src/wheel_odometry.cpp
  src/geometry.cpp
  src/pose_fix.cpp
  src/sauro.cpp
  src/sanbot.cpp
  src/fusing_filter.cpp
  DEPENDS touchline::hal Eigen3::Eigen)
