# localization: geometry, odometry, and (issues #8, #9) vision and the papers' methods.
# Depends on hal value types and Eigen; never on a driver or a mock.
# AVBSLS (paper 000) also needs the field model (poles, grid), the IBDMS distance of vision
# and toml++ for its calibration tables.
touchline_library(localization SOURCES
  src/wheel_odometry.cpp
  src/geometry.cpp
  src/pose_fix.cpp
  src/sauro.cpp
  src/sauro_method.cpp
  src/sanbot.cpp
  src/sanbot_method.cpp
  src/fusing_filter.cpp
  src/avbsls.cpp
  src/avbsls_bpn.cpp
  src/avbsls_method.cpp
  src/odometry_steps.cpp
  src/robot_localizer.cpp
  src/error_statistics.cpp
  src/stop_error_statistics.cpp
  src/ersow.cpp
  src/ersow_method.cpp
  src/multi_hypothesis_filter.cpp
  src/landmark_pair_fix.cpp
  src/ballblaster_ekf.cpp
  src/ballblaster_vision.cpp
  DEPENDS touchline::hal Eigen3::Eigen touchline::field touchline::vision
  PRIVATE_DEPENDS tomlplusplus::tomlplusplus)
