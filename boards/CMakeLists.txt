# boards: board and field files, the backend registry, and the robot they assemble.
# The only library that names concrete backends.
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/touchline/version.hpp @ONLY)

touchline_library(boards SOURCES
  src/diagnostics.cpp
  src/schema.cpp
  src/board_loader.cpp
  src/field_loader.cpp
  src/registry.cpp
  src/builtin_backends.cpp
  src/omni_camera.cpp
  src/drive_geometry.cpp
  src/world_config.cpp
  src/wheel_loop_params.cpp
  src/dynamixel_backends.cpp
  src/v4l2_backends.cpp
  src/nmea_backends.cpp
  src/pid_backends.cpp
  src/hid_backends.cpp
  src/gpiod_backends.cpp
  src/vision_config.cpp
  src/localization_config.cpp
  src/route_file.cpp
  src/strategy_config.cpp
  src/paper_methods.cpp
  src/avbsls_calibration.cpp
  src/ersow_config.cpp
  src/robot.cpp
  src/run_summary.cpp
  src/run_track.cpp
  src/recorded_run.cpp
  DEPENDS touchline::hal touchline::field touchline::executive touchline::localization touchline::control touchline::behaviour
          touchline::drivers touchline::mocks touchline::vision
          touchline::recording
  PRIVATE_DEPENDS tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
target_include_directories(touchline_boards PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)
