# OpenCV from Debian's component packages (libopencv-core-dev, -imgproc-dev, ...): they
# ship no CMake or pkg-config files (only the libopencv-dev metapackage does, with the
# whole of OpenCV), so the headers and each library are found directly. Makes the
# interface target touchline::opencv with the components the vision library uses.
find_path(TOUCHLINE_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
if(NOT TOUCHLINE_OPENCV_INCLUDE_DIR)
  message(FATAL_ERROR "OpenCV headers not found: install libopencv-core-dev (scripts/install-deps)")
endif()
add_library(touchline_opencv INTERFACE)
add_library(touchline::opencv ALIAS touchline_opencv)
# Installed, the static libraries that link it privately still need its libraries: by
# name there (-lopencv_core, from the -dev packages libtouchline-dev depends on), as the
# paths found here are this machine's (or a sysroot's).
set_target_properties(touchline_opencv PROPERTIES EXPORT_NAME opencv)
target_include_directories(touchline_opencv SYSTEM INTERFACE $<BUILD_INTERFACE:${TOUCHLINE_OPENCV_INCLUDE_DIR}>)
foreach(component core imgproc ml dnn calib3d objdetect)
  find_library(TOUCHLINE_OPENCV_${component} opencv_${component})
  if(NOT TOUCHLINE_OPENCV_${component})
    message(FATAL_ERROR "libopencv_${component} not found: install libopencv-${component}-dev (scripts/install-deps)")
  endif()
  target_link_libraries(touchline_opencv INTERFACE
    $<BUILD_INTERFACE:${TOUCHLINE_OPENCV_${component}}> $<INSTALL_INTERFACE:opencv_${component}>)
endforeach()
install(TARGETS touchline_opencv EXPORT touchlineTargets COMPONENT development)
