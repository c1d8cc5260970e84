cmake_minimum_required(VERSION 3.25)
project(touchline VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Hardware abstraction, drivers and a deterministic executive for small soccer robots")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TOUCHLINE_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(TOUCHLINE_BUILD_TESTS "Build the GoogleTest suites" ON)
set(TOUCHLINE_SANITIZE "" CACHE STRING "Sanitizers to build with: '', 'address;undefined' or 'thread'")
option(TOUCHLINE_FUZZ "Build the libFuzzer targets in fuzz/ (clang only: CXX=clang++-14)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(TouchlineTarget)

# LLVM's linker where it is installed (scripts/install-deps installs it), with g++ and clang
# alike: the ~70 test programs each link the static libraries, and lld takes a third of GNU
# ld's time for one (measured: 0.9 s against 2.8 s). Not for the arm64 cross build.
include(CheckLinkerFlag)
if(NOT CMAKE_CROSSCOMPILING)
  check_linker_flag(CXX "-fuse-ld=lld" TOUCHLINE_HAVE_LLD)
  if(TOUCHLINE_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
endif()

# Every dependency comes from Debian's packages; nothing is fetched at configure time.
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(QRENCODE REQUIRED IMPORTED_TARGET libqrencode)
# A QR decoder for the tests that read rendered codes (Debian's OpenCV is built without
# one: its QRCodeDetector finds codes but cannot decode them).
pkg_check_modules(ZBAR REQUIRED IMPORTED_TARGET zbar)
# MJPEG frames from V4L2 cameras are decoded with libjpeg-turbo's TurboJPEG API.
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
# USB HID compasses through hidapi's hidraw backend (0.13: Debian 12).
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw>=0.13)
# USB discovery and hot-plug (drivers/usb_discovery, usb_hotplug).
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
# GPIO lines through libgpiod 1.6 (Debian 12's; its 2.x API is another backend, not yet written).
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET "libgpiod>=1.6")
# The vision pipeline's image processing, EM training, DNN path and calibration.
include(OpenCVComponents)
if(GPIOD_VERSION VERSION_GREATER_EQUAL 2)
  message(FATAL_ERROR "libgpiod ${GPIOD_VERSION}: touchline's GPIO backend is written for the 1.x API (drivers/src/gpiod_v1.cpp)")
endif()

# Folders are libraries, and the link graph is the dependency rule of docs/architecture.md:
#   apps -> boards -> executive, localization, control, drivers, mocks, recording -> hal
add_subdirectory(hal)
add_subdirectory(dynamixel)
add_subdirectory(field)
add_subdirectory(image)
add_subdirectory(vision)
add_subdirectory(executive)
add_subdirectory(localization)
add_subdirectory(control)
add_subdirectory(behaviour)
add_subdirectory(drivers)
add_subdirectory(mocks)
add_subdirectory(recording)
add_subdirectory(boards)
add_subdirectory(plot)
add_subdirectory(apps)

# make install and make package: the touchline package (the program, the boards, the
# service and the udev rules) and libtouchline-dev (the libraries for find_package).
include(TouchlineInstall)
include(TouchlinePackage)

if(TOUCHLINE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(TOUCHLINE_FUZZ)
  add_subdirectory(fuzz)
endif()
