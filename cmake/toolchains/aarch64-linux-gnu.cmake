# Cross-compiling touchline for arm64 (a Raspberry Pi 4 or 5, or another arm64 board on
# Debian 12 or Raspberry Pi OS) with Debian's crossbuild-essential-arm64, against a sysroot
# of Debian's arm64 -dev packages that scripts/arm64-sysroot unpacks with mmdebstrap
# (never multiarch -dev installs on the build machine: on Debian 12 some arm64 OpenCV -dev
# packages remove their amd64 twins). The sysroot's folder: TOUCHLINE_ARM64_SYSROOT,
# build-arm64/sysroot by default (make test-arm64 makes it). Tests run under qemu-aarch64
# (Debian's qemu-user) with -L at the sysroot: the CMake cross-compiling emulator, which
# gtest_discover_tests and ctest use.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(TOUCHLINE_ARM64_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../../build-arm64/sysroot" CACHE PATH
    "The arm64 sysroot (scripts/arm64-sysroot)")
get_filename_component(TOUCHLINE_ARM64_SYSROOT "${TOUCHLINE_ARM64_SYSROOT}" ABSOLUTE)
if(NOT EXISTS "${TOUCHLINE_ARM64_SYSROOT}/usr/include/aarch64-linux-gnu")
  message(FATAL_ERROR "no arm64 sysroot in ${TOUCHLINE_ARM64_SYSROOT}: make it with scripts/arm64-sysroot (make test-arm64 does)")
endif()

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_SYSROOT "${TOUCHLINE_ARM64_SYSROOT}")
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# Libraries, headers and CMake packages from the sysroot alone; programs from the build machine.
set(CMAKE_FIND_ROOT_PATH "${TOUCHLINE_ARM64_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config reads the sysroot's .pc files and prefixes the paths they give.
set(ENV{PKG_CONFIG_DIR} "")
set(ENV{PKG_CONFIG_LIBDIR} "${TOUCHLINE_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${TOUCHLINE_ARM64_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${TOUCHLINE_ARM64_SYSROOT}")

set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L "${TOUCHLINE_ARM64_SYSROOT}")

# make package for arm64 (cmake/TouchlinePackage.cmake): dpkg-shlibdeps knows only the
# build machine's packages, so the arm64 package's Depends are the amd64 package's, as
# dpkg-shlibdeps gives them there (the same Debian 12 libraries on both architectures).
set(TOUCHLINE_DEB_ARCHITECTURE arm64)
set(TOUCHLINE_DEB_RUNTIME_DEPENDS
    "libc6 (>= 2.35), libgcc-s1 (>= 3.4), libgpiod2 (>= 1.5.1), libhidapi-hidraw0 (>= 0.8.0~rc1+git20140201.3a66d4e+dfsg), libopencv-calib3d406 (>= 4.6.0+dfsg), libopencv-core406 (>= 4.6.0+dfsg), libopencv-imgproc406 (>= 4.6.0+dfsg), libopencv-ml406 (>= 4.6.0+dfsg), libqrencode4 (>= 3.2.0), libsqlite3-0 (>= 3.8.7), libstdc++6 (>= 12), libtomlplusplus3 (>= 3.2.0), libturbojpeg0 (>= 1:2.0.2), libusb-1.0-0 (>= 2:1.0.16), zlib1g (>= 1:1.2.0)")
