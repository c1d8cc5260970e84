# mocks: the simulated world and a simulated backend for each HAL interface.
touchline_library(mocks SOURCES
  src/sim_world.cpp
  src/sim_drive.cpp
  src/sim_compass.cpp
  src/sim_range_sensor.cpp
  src/sim_ball_sensors.cpp
  src/sim_digital_output.cpp
  src/sim_pan_tilt.cpp
  src/scene_renderer.cpp
  src/sim_camera.cpp
  src/percept_oracle.cpp
  DEPENDS touchline::hal touchline::field
  PRIVATE_DEPENDS PkgConfig::QRENCODE)
