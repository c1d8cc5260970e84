# drivers: the real backends, each on its own system library.
touchline_library(drivers SOURCES
  src/monotonic_clock.cpp
  src/serial_port.cpp
  src/line_speed.cpp
  src/ftdi_latency.cpp
  src/dynamixel_pan_tilt.cpp
  src/nmea.cpp
  src/nmea_compass.cpp
  src/v4l2_camera.cpp
  src/v4l2_inspect.cpp
  src/debounce.cpp
  src/hid_report.cpp
  src/hid_device.cpp
  src/hid_compass.cpp
  src/usb_discovery.cpp
  src/usb_hotplug.cpp
  src/gpio.cpp
  src/gpiod_v1.cpp
  src/gpio_devices.cpp
  src/sysfs_pwm.cpp
  src/quadrature.cpp
  src/hbridge_motor.cpp
  src/quadrature_encoder.cpp
  DEPENDS touchline::hal touchline::dynamixel
  PRIVATE_DEPENDS PkgConfig::TURBOJPEG PkgConfig::HIDAPI PkgConfig::LIBUSB PkgConfig::GPIOD)
