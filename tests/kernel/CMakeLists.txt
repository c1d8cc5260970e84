# Guest tests of the kernel bench (docs/kernel-bench.md): each runs inside Debian's kernel
# in QEMU. `ctest -L kernel --output-on-failure` runs them alone.

# The bench itself, against vivid: one capture node and one output node.
touchline_guest_test(vivid_smoke_test SOURCES vivid_smoke_test.cpp)
touchline_kernel_test(NAME kernel_vivid_smoke
                      TARGETS vivid_smoke_test
                      MODULES vivid
                      MODULE_ARGS "vivid n_devs=1 node_types=0x101"
                      TIMEOUT 120)

# The V4L2 backend against vivid: negotiation, 60 frames, controls, the output-to-capture
# loop, and vivid's Disconnect for the unplug and the reopen.
touchline_guest_test(v4l2_vivid_test SOURCES v4l2_vivid_test.cpp DEPENDS touchline::drivers)
touchline_kernel_test(NAME kernel_v4l2_vivid
                      TARGETS v4l2_vivid_test
                      MODULES vivid
                      MODULE_ARGS "vivid n_devs=1 node_types=0x101"
                      TIMEOUT 180)

# `touchline camera list|info|grab`, and boards/webcam.toml running on the real clock,
# against vivid.
touchline_guest_test(camera_cli_test SOURCES camera_cli_test.cpp)
touchline_kernel_test(NAME kernel_camera_cli
                      TARGETS camera_cli_test
                      MODULES vivid
                      MODULE_ARGS "vivid n_devs=1 node_types=0x101"
                      FILES "$<TARGET_FILE:touchline>"
                            "${PROJECT_SOURCE_DIR}/boards/webcam.toml=/kbench/boards/webcam.toml"
                            "${PROJECT_SOURCE_DIR}/boards/fields/ballblaster.toml=/kbench/boards/fields/ballblaster.toml"
                      TIMEOUT 180)
add_dependencies(camera_cli_test touchline)

# The HID compass backend through hidapi against virtual HID devices made with uhid: a
# touchline-layout compass and a HID sensor compass, headings, malformed reports, the
# unplug (UHID_DESTROY) and the replug.
touchline_guest_test(hid_uhid_test SOURCES hid_uhid_test.cpp DEPENDS touchline::drivers)
touchline_kernel_test(NAME kernel_hid_uhid
                      TARGETS hid_uhid_test
                      MODULES uhid hid_generic
                      TIMEOUT 180)

# A USB serial gadget (usb_acm_gadget.sh: 0403:6014 on dummy_hcd, /dev/ttyACM0 on the
# host side, /dev/ttyGS0 on the gadget side): libusb discovery of usb: names, the NMEA
# compass and the Dynamixel bus through the real USB serial path, unplug and replug by
# unbinding the gadget, and `touchline devices`.
touchline_guest_test(usb_gadget_test SOURCES usb_gadget_test.cpp
                     DEPENDS touchline::drivers touchline::boards touchline::mocks)
touchline_kernel_test(NAME kernel_usb_gadget
                      TARGETS usb_gadget_test
                      MODULES dummy_hcd libcomposite usb_f_acm cdc_acm
                      SETUP usb_acm_gadget.sh
                      FILES "$<TARGET_FILE:touchline>=/usr/bin/touchline"
                            "${PROJECT_SOURCE_DIR}/boards/sim.toml=/kbench/boards/sim.toml"
                            "${PROJECT_SOURCE_DIR}/boards/fields/ballblaster.toml=/kbench/boards/fields/ballblaster.toml"
                      TIMEOUT 240)
add_dependencies(usb_gadget_test touchline)

# `make bench-kernel`: the backend's cost per frame against OpenCV's own V4L2 capture, in
# the guest. Built only where OpenCV's videoio is installed (scripts/install-deps
# --bench-kernel); not a ctest test, since its initramfs carries OpenCV's 240 libraries.
# Debian's OpenCV component packages ship no CMake or pkg-config files (the libopencv-dev
# metapackage does, with the whole of OpenCV): find the two libraries directly.
find_path(TOUCHLINE_OPENCV_INCLUDE opencv2/videoio.hpp PATH_SUFFIXES opencv4)
find_library(TOUCHLINE_OPENCV_VIDEOIO opencv_videoio)
find_library(TOUCHLINE_OPENCV_CORE opencv_core)
if(TOUCHLINE_OPENCV_INCLUDE AND TOUCHLINE_OPENCV_VIDEOIO AND TOUCHLINE_OPENCV_CORE)
  find_package(benchmark REQUIRED)
  touchline_executable(v4l2_bench SOURCES v4l2_bench.cpp
    DEPENDS touchline::drivers benchmark::benchmark ${TOUCHLINE_OPENCV_VIDEOIO} ${TOUCHLINE_OPENCV_CORE})
  target_include_directories(v4l2_bench SYSTEM PRIVATE ${TOUCHLINE_OPENCV_INCLUDE})
endif()

# GPIO lines, the ball-sensor device and a robot on them, against gpio-sim: built out of
# tree from Debian's packages by build-gpio-sim (docs/kernel-bench.md), with a chip of 8
# named lines made by gpio_sim_chip.sh.
touchline_guest_test(gpio_sim_test SOURCES gpio_sim_test.cpp DEPENDS touchline::drivers touchline::boards)
# The wheel drive's GPIO parts (quadrature encoder, H-bridge direction) on a chip of their own.
touchline_guest_test(wheel_gpio_test SOURCES wheel_gpio_test.cpp DEPENDS touchline::drivers)
touchline_kernel_test(NAME kernel_gpio_sim
                      TARGETS gpio_sim_test wheel_gpio_test
                      BUILT_MODULES build-gpio-sim
                      SETUP gpio_sim_chip.sh
                      FILES "${PROJECT_SOURCE_DIR}/boards/sim.toml"
                            "${PROJECT_SOURCE_DIR}/boards/fields/ballblaster.toml"
                      TIMEOUT 240)
