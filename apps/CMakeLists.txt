# apps: the touchline command.
touchline_executable(touchline SOURCES touchline.cpp stop_signals.cpp log_command.cpp dxl_command.cpp camera_command.cpp devices_command.cpp device_access.cpp pid_command.cpp calibrate_command.cpp localize_command.cpp vision_command.cpp step_plot.cpp
  DEPENDS touchline::boards touchline::plot touchline::recording touchline::image touchline::vision touchline::localization CLI11::CLI11)
