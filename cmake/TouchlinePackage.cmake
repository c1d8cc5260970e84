# `make package`: Debian packages by CPack, from what TouchlineInstall.cmake installs, into
# build/packages/ (docs/deploy.md):
#   touchline_VERSION_ARCH.deb         the program, the boards, the service, the udev rules;
#                                      its dependencies from dpkg-shlibdeps
#   libtouchline-dev_VERSION_ARCH.deb  the libraries, headers and CMake package; it depends
#                                      on the -dev packages touchline builds with
# For arm64, the cross build of the arm64 preset (cmake/toolchains/aarch64-linux-gnu.cmake).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME touchline)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_CONTACT "touchline developers <touchline@localhost>")
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/packages)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime development)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
if(TOUCHLINE_DEB_ARCHITECTURE)  # the cross toolchain's
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${TOUCHLINE_DEB_ARCHITECTURE})
endif()

set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME touchline)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION misc)
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
    "touchline: runs a soccer robot from its board file\n The touchline command, the sample boards (/usr/share/touchline/boards), the\n systemd unit touchline@.service and udev rules for the robot's devices.")
# passwd: the postinst's useradd where systemd-sysusers is not there.
if(TOUCHLINE_DEB_RUNTIME_DEPENDS)
  # A cross build: dpkg-shlibdeps knows only this machine's packages. The list comes from
  # the toolchain file, as the amd64 package's dpkg-shlibdeps gives it.
  set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "passwd, ${TOUCHLINE_DEB_RUNTIME_DEPENDS}")
else()
  set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "passwd")  # dpkg-shlibdeps' list is added to it
  set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
endif()
# systemd-sysusers makes the service's user; udev and systemd read their new files.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "systemd, udev")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/postinst ${PROJECT_SOURCE_DIR}/deploy/debian/prerm
    ${PROJECT_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_STRICT_PERMISSION ON)

set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_NAME libtouchline-dev)
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_SECTION libdevel)
set(CPACK_COMPONENT_DEVELOPMENT_DESCRIPTION
    "touchline: the libraries, for find_package(touchline)\n Static libraries (touchline::hal ... touchline::boards), their headers and the\n CMake package.")
string(JOIN ", " CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS
  "libtomlplusplus-dev (>= 3.3)" "nlohmann-json3-dev (>= 3.11)" "libeigen3-dev (>= 3.4)" zlib1g-dev libsqlite3-dev
  "libzxing-dev (>= 1.4)" libapriltag-dev libqrencode-dev libturbojpeg0-dev "libhidapi-dev (>= 0.13)" libusb-1.0-0-dev
  "libgpiod-dev (>= 1.6)" "libgpiod-dev (<< 2)" libopencv-core-dev libopencv-imgproc-dev libopencv-ml-dev
  libopencv-dnn-dev libopencv-calib3d-dev libopencv-objdetect-dev pkg-config)

include(CPack)
