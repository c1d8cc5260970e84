# vision: colour classification, features and coded landmarks in camera frames, camera
# models and calibration (issue #8, docs/vision.md). On hal, field and OpenCV.
# Coded landmarks: QR codes read with zxing-cpp (Debian's libzxing-dev, 1.4).
find_package(ZXing 1.4 REQUIRED)
# AprilTags (tag36h11) with Debian's libapriltag-dev (3.3).
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET GLOBAL apriltag>=3.1)  # GLOBAL: the tests draw tags with it
touchline_library(vision SOURCES
  src/colour_class.cpp
  src/head_history.cpp
  src/pole_detector.cpp
  src/beacon_detector.cpp
  src/undistort_table.cpp
  src/camera_calibration.cpp
  src/ibdms.cpp
  src/landmark_payload.cpp
  src/qr_landmark.cpp
  src/qr_corner_refinement.cpp
  src/apriltag_landmark.cpp
  src/omni_candidates.cpp
  src/l_corner.cpp
  src/omni_ground_model.cpp
  src/radial_distance_fit.cpp
  src/radial_curve_toml.cpp
  src/ssd_detector.cpp
  src/colour_space.cpp
  src/colour_table.cpp
  src/colour_compensation.cpp
  src/colour_training.cpp
  src/adaptive_sampling.cpp
  src/class_filter.cpp
  src/ball_detector.cpp
  src/goal_corners.cpp
  src/frame_pipeline.cpp
  src/omni_floor_view.cpp
  src/omni_l_corners.cpp
  src/csv_numbers.cpp
  DEPENDS touchline::hal touchline::field
  PRIVATE_DEPENDS touchline::opencv ZXing::ZXing PkgConfig::APRILTAG touchline::image tomlplusplus::tomlplusplus)
