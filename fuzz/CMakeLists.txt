# libFuzzer targets, built in the asan preset's tree (clang 14, address and
# undefined-behaviour sanitizers, TOUCHLINE_FUZZ on): `make fuzz` runs each for minutes,
# `make sanitize` (CI) for seconds, from its seed corpus in fuzz/corpus/NAME (new inputs go
# to build-asan/fuzz/corpus/NAME, so the corpus in git stays as it is). docs/reliability.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TOUCHLINE_FUZZ needs clang's libFuzzer; configure with CXX=clang++-14 "
                      "(this compiler is ${CMAKE_CXX_COMPILER_ID})")
endif()

if(NOT "address" IN_LIST TOUCHLINE_SANITIZE)
  message(FATAL_ERROR "TOUCHLINE_FUZZ needs TOUCHLINE_SANITIZE=\"address;undefined\" (the asan preset)")
endif()

# Every library of this tree has the fuzzer's coverage instrumentation and the sanitizers
# (cmake/TouchlineTarget.cmake); a fuzzer adds libFuzzer's main. fuzzers builds them all.
add_custom_target(fuzzers)
set(TOUCHLINE_FUZZERS "")
function(touchline_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS;INCLUDES" ${ARGN})
  touchline_executable(${name} SOURCES ${ARG_SOURCES} DEPENDS ${ARG_DEPENDS})
  target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
  if(TOUCHLINE_BUILD_TESTS)
    # The seed corpus as a regression test: -runs=0 runs each file once and stops.
    string(REGEX REPLACE "_fuzz$" "" corpus ${name})
    add_test(NAME ${name}_corpus COMMAND ${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
    set_tests_properties(${name}_corpus PROPERTIES LABELS "asan;fuzz")
  endif()
endfunction()

# Dynamixel status and instruction packets, protocols 1.0 and 2.0 (dynamixel/protocol.hpp).
touchline_fuzzer(dxl_packet_fuzz SOURCES dxl_packet_fuzz.cpp DEPENDS touchline::dynamixel)
# HID report descriptors and compass reports (drivers/hid_report.hpp).
touchline_fuzzer(hid_report_fuzz SOURCES hid_report_fuzz.cpp DEPENDS touchline::drivers)
# NMEA 0183 heading sentences from a serial compass (drivers/nmea.hpp).
touchline_fuzzer(nmea_fuzz SOURCES nmea_fuzz.cpp DEPENDS touchline::drivers)
# The TL1 payload of a QR landmark (vision/landmark_payload.hpp).
touchline_fuzzer(landmark_payload_fuzz SOURCES landmark_payload_fuzz.cpp DEPENDS touchline::vision)
# AprilTags: what the reader makes of any small GREY frame (vision/apriltag_landmark.hpp).
touchline_fuzzer(apriltag_fuzz SOURCES apriltag_fuzz.cpp DEPENDS touchline::vision)
# Board files and field files (boards/board.hpp): TOML, the schema, every check.
touchline_fuzzer(board_file_fuzz SOURCES board_file_fuzz.cpp DEPENDS touchline::boards)
target_compile_definitions(board_file_fuzz PRIVATE TOUCHLINE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
touchline_fuzzer(field_file_fuzz SOURCES field_file_fuzz.cpp DEPENDS touchline::boards)
# Recorded logs (recording/log_file.hpp): the file, its meta, its devices and records.
touchline_fuzzer(log_fuzz SOURCES log_fuzz.cpp DEPENDS touchline::recording)
