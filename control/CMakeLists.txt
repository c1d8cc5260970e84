# control: motion behaviours that turn a pose estimate into wheel commands. Depends on hal.
touchline_library(control SOURCES
  src/path_follower.cpp
  src/pid_wheel_drive.cpp
  src/step_test.cpp
  src/wheel_controller.cpp
  src/velocity_pid.cpp
  DEPENDS touchline::hal)
