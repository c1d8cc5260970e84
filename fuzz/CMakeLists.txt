# libFuzzer targets, built when TOUCHLINE_FUZZ is on. libFuzzer comes with clang only:
#   CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DTOUCHLINE_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
#   cmake --build build-fuzz --target dxl_packet_fuzz
#   build-fuzz/fuzz/dxl_packet_fuzz -max_total_time=180 /tmp/dxl-corpus fuzz/corpus/dxl_packet
#   cmake --build build-fuzz --target hid_report_fuzz
#   build-fuzz/fuzz/hid_report_fuzz -max_total_time=60 /tmp/hid-corpus fuzz/corpus/hid_report
#   cmake --build build-fuzz --target landmark_payload_fuzz
#   build-fuzz/fuzz/landmark_payload_fuzz -max_total_time=60 /tmp/payload-corpus fuzz/corpus/landmark_payload
# (new inputs go to the first directory, so the seed corpus in git stays as it is).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TOUCHLINE_FUZZ needs clang's libFuzzer; configure with CXX=clang++-14 "
                      "(this compiler is ${CMAKE_CXX_COMPILER_ID})")
endif()

set(TOUCHLINE_FUZZ_SANITIZERS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

# The code under test gets libFuzzer's coverage instrumentation (fuzzer-no-link: no main)
# and the same sanitizers, so the fuzzer is guided by its branches and its bugs trap.
foreach(library touchline_dynamixel touchline_hal)
  target_compile_options(${library} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
endforeach()

touchline_executable(dxl_packet_fuzz SOURCES dxl_packet_fuzz.cpp DEPENDS touchline::dynamixel)
target_compile_options(dxl_packet_fuzz PRIVATE ${TOUCHLINE_FUZZ_SANITIZERS})
target_link_options(dxl_packet_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# The HID report-descriptor parser and report decoders: pure code, compiled into the
# target itself with the fuzzer's instrumentation (the drivers library needs hidapi,
# libjpeg and more, none of which the parser uses).
touchline_executable(hid_report_fuzz SOURCES hid_report_fuzz.cpp ${PROJECT_SOURCE_DIR}/drivers/src/hid_report.cpp)
target_include_directories(hid_report_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/drivers/include)
target_compile_options(hid_report_fuzz PRIVATE ${TOUCHLINE_FUZZ_SANITIZERS})
target_link_options(hid_report_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# The coded landmarks' payload parser: pure code, compiled into the target (the vision
# library needs OpenCV and zxing-cpp, which the parser does not).
touchline_executable(landmark_payload_fuzz SOURCES landmark_payload_fuzz.cpp
                     ${PROJECT_SOURCE_DIR}/vision/src/landmark_payload.cpp)
target_include_directories(landmark_payload_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/vision/include)
target_compile_options(landmark_payload_fuzz PRIVATE ${TOUCHLINE_FUZZ_SANITIZERS})
target_link_options(landmark_payload_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

if(TOUCHLINE_BUILD_TESTS)
  # The seed corpora as regression tests: -runs=0 runs each file once and stops.
  add_test(NAME dxl_packet_fuzz_corpus
           COMMAND dxl_packet_fuzz -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/dxl_packet)
  add_test(NAME hid_report_fuzz_corpus
           COMMAND hid_report_fuzz -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/hid_report)
  add_test(NAME landmark_payload_fuzz_corpus
           COMMAND landmark_payload_fuzz -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/landmark_payload)
endif()
