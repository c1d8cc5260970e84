# mocks: the simulated world, a simulated backend for each HAL interface, and the Dynamixel
# bus emulator (on the dynamixel library's codecs and control tables).
touchline_library(mocks SOURCES
  src/sim_world.cpp
  src/sim_drive.cpp
  src/sim_wheel_io.cpp
  src/sim_compass.cpp
  src/sim_range_sensor.cpp
  src/sim_ball_sensors.cpp
  src/sim_digital_output.cpp
  src/sim_pan_tilt.cpp
  src/scene_renderer.cpp
  src/sim_camera.cpp
  src/percept_oracle.cpp
  src/dxl_bus_emulator.cpp
  src/dxl_emulator_transport.cpp
  src/dxl_pty_emulator.cpp
  DEPENDS touchline::hal touchline::field touchline::dynamixel
  PRIVATE_DEPENDS PkgConfig::QRENCODE)
