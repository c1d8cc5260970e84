find_package(GTest REQUIRED)
include(GoogleTest)
# touchline_guest_test() and touchline_kernel_test(): the kernel bench, tests/kernel/.
include(kernel/KernelTest.cmake)

# touchline_test(NAME SOURCES ... DEPENDS ...): one GoogleTest program; each of its
# tests is a CTest test of its own.
# SERIAL: its tests run alone (timing on the real clock). COUNTS_ALLOCATIONS: it links the
# allocation counter (support/heap_counter.hpp).
# The sanitizer trees (make sanitize, docs/reliability.md) build suites of these programs:
# every program is in the `asan` suite (address and undefined-behaviour sanitizers) unless
# it says NO_ASAN; a THREADED one (threads of its own, or of the code it tests) is also in
# the `tsan` suite (the thread sanitizer). Their tests carry those labels.
add_custom_target(asan_suite)
add_custom_target(tsan_suite)
# The global operator new that counts allocations (support/heap_counter.hpp), compiled
# once for the programs that say COUNTS_ALLOCATIONS.
add_library(touchline_heap_counter OBJECT support/heap_counter.cpp)
target_include_directories(touchline_heap_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
touchline_warnings(touchline_heap_counter)
touchline_sanitize(touchline_heap_counter)
# A test program's own files build at -O1 in an optimised tree, less than the code they
# test: their compile time is gtest's code generation (run_test.cpp: 16 s at -O2, 11 s at
# -O1 with g++), their run time mostly the libraries'. The sanitizer trees are at -O1
# already; there, -O0 halved the compile but made the test code's own loops under ASan
# slower by more than it saved (measured: the asan run 3 minutes longer). A debug tree
# keeps its -O0.
if(CMAKE_BUILD_TYPE STREQUAL "Debug" OR TOUCHLINE_SANITIZE)
  set(TOUCHLINE_TEST_OPTIMISATION "")
else()
  set(TOUCHLINE_TEST_OPTIMISATION -O1)
endif()
function(touchline_test name)
  cmake_parse_arguments(ARG "SERIAL;NO_ASAN;THREADED;COUNTS_ALLOCATIONS" "" "SOURCES;DEPENDS" ${ARGN})
  touchline_executable(${name} SOURCES ${ARG_SOURCES} DEPENDS ${ARG_DEPENDS} GTest::gtest_main GTest::gmock)
  if(ARG_COUNTS_ALLOCATIONS)
    target_link_libraries(${name} PRIVATE touchline_heap_counter)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_options(${name} PRIVATE ${TOUCHLINE_TEST_OPTIMISATION})
  target_compile_definitions(${name} PRIVATE
    TOUCHLINE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TOUCHLINE_BINARY="$<TARGET_FILE:touchline>")
  set(_serial FALSE)
  if(ARG_SERIAL)
    set(_serial TRUE)
  endif()
  set(_labels "")
  if(NOT ARG_NO_ASAN)
    list(APPEND _labels asan)
    add_dependencies(asan_suite ${name})
  endif()
  if(ARG_THREADED)
    list(APPEND _labels tsan)
    add_dependencies(tsan_suite ${name})
  endif()
  # One label (a list does not survive gtest_discover_tests's PROPERTIES); ctest -L takes
  # a regular expression, so -L asan and -L tsan both find "asan,tsan".
  string(REPLACE ";" "," _labels "${_labels}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 RUN_SERIAL ${_serial} LABELS "${_labels}")
endfunction()

touchline_test(hal_test SOURCES unit/hal_test.cpp DEPENDS touchline::hal)
touchline_test(dxl_control_table_test COUNTS_ALLOCATIONS SOURCES unit/dxl_control_table_test.cpp DEPENDS touchline::dynamixel)
touchline_test(dxl_protocol_test COUNTS_ALLOCATIONS SOURCES unit/dxl_protocol_test.cpp DEPENDS touchline::dynamixel)
touchline_test(dxl_bus_test COUNTS_ALLOCATIONS SOURCES unit/dxl_bus_test.cpp DEPENDS touchline::dynamixel)
find_package(ZLIB REQUIRED)  # reads back the PNGs the tests write (support/png_decode.hpp)
touchline_test(image_test SOURCES unit/png_test.cpp DEPENDS touchline::image ZLIB::ZLIB)
touchline_test(executive_test THREADED SOURCES unit/executive_test.cpp DEPENDS touchline::executive touchline::drivers)
touchline_test(localization_test SOURCES unit/odometry_test.cpp unit/stop_error_statistics_test.cpp
               DEPENDS touchline::localization)
# Geometry, the pose fix, SAURO and SanBot fixes: exact geometry on the papers' fields,
# degenerate cases, and the percept oracle's noise against the fixes' covariances.
touchline_test(localization_fixes_test COUNTS_ALLOCATIONS SOURCES unit/localization_geometry_test.cpp unit/localization_sauro_test.cpp
               unit/localization_sauro_method_test.cpp unit/localization_sanbot_test.cpp
               DEPENDS touchline::localization touchline::boards touchline::mocks)
touchline_test(mocks_test SOURCES unit/sim_world_test.cpp unit/sim_devices_test.cpp unit/scene_renderer_test.cpp
               unit/sim_camera_test.cpp unit/sim_faults_test.cpp unit/percept_oracle_test.cpp
               DEPENDS touchline::mocks touchline::executive)
touchline_test(qr_render_test SOURCES unit/qr_render_test.cpp
               DEPENDS touchline::mocks PkgConfig::ZBAR)
touchline_test(debounce_test SOURCES unit/debounce_test.cpp DEPENDS touchline::drivers)
touchline_test(velocity_pid_test COUNTS_ALLOCATIONS SOURCES unit/velocity_pid_test.cpp DEPENDS touchline::control)
touchline_test(wheel_controller_test COUNTS_ALLOCATIONS SOURCES unit/wheel_controller_test.cpp
               DEPENDS touchline::control touchline::mocks touchline::executive)
touchline_test(behaviour_test COUNTS_ALLOCATIONS SOURCES unit/ball_blaster_strategy_test.cpp unit/potential_field_test.cpp unit/landmark_search_test.cpp
               unit/stall_detector_test.cpp
               DEPENDS touchline::behaviour)
touchline_test(control_test SOURCES unit/path_follower_test.cpp
               DEPENDS touchline::control touchline::mocks touchline::executive)
touchline_test(boards_test SOURCES boards/board_test.cpp boards/run_test.cpp boards/route_file_test.cpp
               DEPENDS touchline::boards)
# The run's track and its plot (touchline run --plot).
touchline_test(run_plot_test SOURCES plot/run_plot_test.cpp DEPENDS touchline::plot ZLIB::ZLIB)
# The fault matrix (issue #12): each simulated device's fault in the Ball Blaster's match.
touchline_test(fault_matrix_test SOURCES boards/fault_matrix_test.cpp DEPENDS touchline::boards)
# The soak (issue #12): random faults in the Ball Blaster's match; an hour with make soak,
# three minutes here. Not under ASan, whose quarantine keeps freed memory: the heap measure
# would mean nothing there.
touchline_test(soak_test NO_ASAN SOURCES boards/soak_test.cpp DEPENDS touchline::boards)
# Untrusted landmarks (issue #12): codes another team holds up in the SanBot's home.
touchline_test(untrusted_codes_test SOURCES boards/untrusted_codes_test.cpp DEPENDS touchline::boards)
touchline_test(steady_state_alloc_test COUNTS_ALLOCATIONS SOURCES boards/steady_state_alloc_test.cpp DEPENDS touchline::boards)
touchline_test(realtime_test SERIAL NO_ASAN SOURCES realtime/realtime_test.cpp DEPENDS touchline::boards)
# Over pseudo-terminals (openpty is in glibc's libc since 2.34: no -lutil).
touchline_test(serial_port_test COUNTS_ALLOCATIONS THREADED SOURCES drivers/serial_port_test.cpp drivers/line_speed_probe.cpp
               DEPENDS touchline::drivers)
# The Dynamixel bus emulator: in memory, and over a pseudo-terminal through the real serial port.
touchline_test(dxl_emulator_test COUNTS_ALLOCATIONS THREADED SOURCES unit/dxl_emulator_test.cpp
               DEPENDS touchline::mocks touchline::drivers)
# The bus over the real serial port on a pty, against every fault the emulator injects.
touchline_test(dxl_faults_test THREADED SOURCES drivers/dxl_faults_test.cpp DEPENDS touchline::drivers touchline::mocks)
# The pan/tilt head's driver against the emulator, in virtual time.
touchline_test(dynamixel_pan_tilt_test THREADED SOURCES drivers/dynamixel_pan_tilt_test.cpp
               DEPENDS touchline::drivers touchline::mocks touchline::executive)
# The V4L2 camera backend against a fake device at its syscall seam.
touchline_test(v4l2_camera_test COUNTS_ALLOCATIONS SOURCES drivers/v4l2_camera_test.cpp
               DEPENDS touchline::drivers PkgConfig::TURBOJPEG)
# usb: names, discovery and hot-plug on a fake device list and sysfs tree; a usb: serial port on a pty.
touchline_test(usb_discovery_test COUNTS_ALLOCATIONS THREADED SOURCES drivers/usb_discovery_test.cpp
               DEPENDS touchline::drivers)
# The NMEA 0183 parser, and the compass backend over a pseudo-terminal.
touchline_test(nmea_compass_test COUNTS_ALLOCATIONS THREADED SOURCES drivers/nmea_compass_test.cpp DEPENDS touchline::drivers)
touchline_test(sysfs_pwm_test COUNTS_ALLOCATIONS SOURCES drivers/sysfs_pwm_test.cpp DEPENDS touchline::drivers)
touchline_test(hbridge_motor_test SOURCES drivers/hbridge_motor_test.cpp DEPENDS touchline::drivers)
touchline_test(quadrature_test THREADED SOURCES unit/quadrature_test.cpp DEPENDS touchline::drivers)
touchline_test(vision_basics_test SOURCES unit/vision_basics_test.cpp DEPENDS touchline::vision)
touchline_test(head_history_test COUNTS_ALLOCATIONS SOURCES unit/head_history_test.cpp DEPENDS touchline::vision)
# The HID report layouts and descriptor parser, and the HID compass backend at its seam.
touchline_test(hid_compass_test COUNTS_ALLOCATIONS THREADED SOURCES drivers/hid_report_test.cpp drivers/hid_compass_test.cpp DEPENDS touchline::drivers)
# GPIO lines and the ball-sensor device against a fake of the GPIO seam.
touchline_test(gpio_test COUNTS_ALLOCATIONS THREADED SOURCES drivers/gpio_test.cpp DEPENDS touchline::drivers)
touchline_test(cli_test SOURCES cli/cli_test.cpp DEPENDS touchline::hal touchline::image ZLIB::ZLIB)
add_dependencies(cli_test touchline)
# SIGTERM stops `touchline run` safely (issue #11): a child process on the real clock, its log read back.
touchline_test(stop_signal_test SERIAL NO_ASAN SOURCES cli/stop_signal_test.cpp
               DEPENDS touchline::recording nlohmann_json::nlohmann_json)
add_dependencies(stop_signal_test touchline)
# The systemd unit (systemd-analyze verify, its ExecStart run) and the udev rules of deploy/.
touchline_test(deploy_files_test NO_ASAN SOURCES deploy/deploy_files_test.cpp DEPENDS touchline::hal)
add_dependencies(deploy_files_test touchline)
# The install the packages are made of, staged: its touchline runs its sim.toml, and an
# out-of-tree project builds on find_package(touchline) and plays the same match (about 10 s).
# Not under the sanitizers: their archives need their runtime in the consumer.
if(NOT TOUCHLINE_SANITIZE)
  add_test(NAME Package.AStagedInstallRunsAndBuildsAnOutOfTreeProject
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(Package.AStagedInstallRunsAndBuildsAnOutOfTreeProject PROPERTIES TIMEOUT 300)
endif()

# Tests inside a real Linux kernel in QEMU (label `kernel`).
add_subdirectory(kernel)

# Benchmarks (make bench): Google Benchmark programs, each case paired with its baseline.
find_package(benchmark REQUIRED)
touchline_executable(executive_bench SOURCES benchmarks/executive_bench.cpp
  DEPENDS touchline::executive benchmark::benchmark)
touchline_executable(bench-compare SOURCES benchmarks/bench_compare.cpp DEPENDS nlohmann_json::nlohmann_json)
touchline_executable(dxl_bench SOURCES benchmarks/dxl_bench.cpp
  DEPENDS touchline::drivers touchline::mocks benchmark::benchmark)
touchline_executable(render_bench SOURCES benchmarks/render_bench.cpp
  DEPENDS touchline::mocks touchline::executive benchmark::benchmark)
# The landmark pole (AVBSLS 3.2) on rendered frames of the AVBSLS field.
touchline_test(pole_detector_test COUNTS_ALLOCATIONS SOURCES unit/pole_detector_test.cpp DEPENDS touchline::vision touchline::mocks touchline::boards)
# The SAURO infrared beacons: drawn anti-aliased discs and the rendered SAURO room.
touchline_test(beacon_detector_test COUNTS_ALLOCATIONS SOURCES unit/beacon_detector_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
# The lens model (OpenCV's five coefficients) and its inverse through a table, against OpenCV.
touchline_test(undistort_table_test COUNTS_ALLOCATIONS SOURCES unit/undistort_table_test.cpp
               DEPENDS touchline::vision touchline::opencv)
# Chessboard calibration (library and `touchline calibrate camera`) on views the test renders.
touchline_test(camera_calibration_test SOURCES unit/camera_calibration_test.cpp DEPENDS touchline::vision touchline::opencv)
add_dependencies(camera_calibration_test touchline)
# Coded landmarks (issue #8): the TL1 payload and QR codes read with zxing-cpp on rendered frames.
touchline_test(qr_landmark_test SOURCES vision/qr_landmark_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
# QR reading, zxing-cpp against OpenCV's QRCodeDetector on the same rendered frames.
touchline_executable(qr_bench SOURCES benchmarks/qr_bench.cpp
  DEPENDS touchline::vision touchline::mocks touchline::opencv benchmark::benchmark)
# AprilTag landmarks (issue #8): tags the test draws, their ids, corners and poses.
touchline_test(apriltag_landmark_test SOURCES vision/apriltag_landmark_test.cpp
               DEPENDS touchline::vision PkgConfig::APRILTAG)
# Omnidirectional landmark candidates (issue #8) on the sim-sanbot board's cone-mirror camera.
touchline_test(omni_candidates_test SOURCES vision/omni_candidates_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
# L-shaped line corners (issue #8) on rendered frames of the ERSOW field.
touchline_test(l_corner_test SOURCES vision/l_corner_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
# The hybrid system (issue #8): omnidirectional candidates guide the front camera's QR reading.
touchline_test(hybrid_read_test SOURCES vision/hybrid_read_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
# The DNN path (issue #8): an SSD through cv::dnn, on a network the test writes.
touchline_test(ssd_detector_test SOURCES vision/ssd_detector_test.cpp DEPENDS touchline::vision)
touchline_executable(vision_bench SOURCES benchmarks/vision_bench.cpp
  DEPENDS touchline::vision touchline::mocks touchline::boards touchline::opencv benchmark::benchmark)
target_compile_definitions(vision_bench PRIVATE TOUCHLINE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
touchline_test(colour_table_test COUNTS_ALLOCATIONS SOURCES unit/colour_table_test.cpp unit/colour_compensation_test.cpp
  unit/colour_pipeline_test.cpp unit/goal_corners_test.cpp unit/frame_pipeline_test.cpp
  DEPENDS touchline::vision touchline::mocks touchline::boards touchline::executive)
touchline_test(ppm_test SOURCES unit/ppm_test.cpp DEPENDS touchline::image)
touchline_test(vision_train_test SOURCES cli/vision_train_test.cpp
  DEPENDS touchline::vision touchline::mocks touchline::boards touchline::image)
add_dependencies(vision_train_test touchline)
# The omni camera's pixel radius to floor distance (issue #8, item 5): the mirror model on the
# sim-ersow and sim-sanbot cameras, and the fitted forms on line radii measured in rendered frames.
touchline_test(omni_range_test COUNTS_ALLOCATIONS SOURCES vision/omni_range_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
add_dependencies(omni_range_test touchline)
# The omni camera's floor view (issue #8): the ERSOW robot's L corners on the floor, through its mirror.
touchline_test(omni_floor_view_test COUNTS_ALLOCATIONS SOURCES vision/omni_floor_view_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
# The ERSOW robot's omni L-corner stage (issue #10): corners at their pixels in rendered frames, no allocation.
touchline_test(omni_l_corners_test COUNTS_ALLOCATIONS SOURCES vision/omni_l_corners_test.cpp
               DEPENDS touchline::vision touchline::mocks touchline::boards)
# The fusing filter (issue #9, item 3): exact updates, guards, late measurements, 10^6
# random steps, and NEES consistency over noisy runs.
touchline_test(localization_ekf_test COUNTS_ALLOCATIONS SOURCES unit/localization_ekf_test.cpp unit/localization_ekf_nees_test.cpp DEPENDS touchline::localization touchline::mocks)
# Odometry composed into the fusing filter's steps (issue #9): exact against every increment.
touchline_test(odometry_steps_test COUNTS_ALLOCATIONS SOURCES unit/odometry_steps_test.cpp
               DEPENDS touchline::localization)
# The robot's localization task (method "fused") and the run summary's error statistics.
touchline_test(robot_localizer_test COUNTS_ALLOCATIONS SOURCES unit/robot_localizer_test.cpp unit/landmark_pair_fix_test.cpp
               DEPENDS touchline::localization)
# The fusing filter's step against the same filter with dynamic-size matrices (make bench).
touchline_executable(localization_bench SOURCES benchmarks/localization_bench.cpp
  DEPENDS touchline::localization benchmark::benchmark)
# AVBSLS (paper 000): modes, calibration tables from a file, eq 17 with its covariance, grid accuracy.
touchline_test(avbsls_test COUNTS_ALLOCATIONS SOURCES unit/avbsls_test.cpp
               DEPENDS touchline::localization touchline::boards touchline::mocks)
# The AVBSLS BPN (sec. 3.6) and `touchline localize train-bpn`.
touchline_test(avbsls_bpn_test COUNTS_ALLOCATIONS SOURCES unit/avbsls_bpn_test.cpp DEPENDS touchline::localization)
add_dependencies(avbsls_bpn_test touchline)
# ERSOW (paper 001): two L corners in the omni image; exact geometry, pixel-noise NEES, eq. 3's
# line against the better fits, every refusal, and corners found in rendered omni frames.
touchline_test(localization_ersow_test COUNTS_ALLOCATIONS SOURCES unit/localization_ersow_test.cpp
               DEPENDS touchline::localization touchline::boards touchline::mocks touchline::vision)
# The multi-hypothesis filter (issue #9, item 4): weights, merging, pruning, spawning from fixes,
# the field's symmetry, kidnapping and NEES on the simulated world, no allocation per cycle.
touchline_test(localization_multi_hypothesis_test COUNTS_ALLOCATIONS SOURCES unit/localization_multi_hypothesis_test.cpp DEPENDS touchline::localization touchline::mocks)
# Ball Blaster localization (paper 004, section 5): goal corners, triangulation on exact
# pixels, Jacobians against numeric ones, the EKF on exact data and its NEES with noise.
touchline_test(localization_ballblaster_test COUNTS_ALLOCATIONS SOURCES unit/localization_ballblaster_test.cpp
               DEPENDS touchline::localization touchline::boards touchline::mocks)
# The Ball Blaster EKF on rendered frames through the frame pipeline's goal corners.
touchline_test(localization_ballblaster_frames_test COUNTS_ALLOCATIONS SOURCES unit/localization_ballblaster_frames_test.cpp DEPENDS touchline::localization touchline::vision touchline::mocks touchline::boards)
# Record and replay (issue #10, item 5): logs of sim.toml and the paper boards replay to
# their trace hashes; log info; foreign, newer, damaged and changed logs.
find_package(SQLite3 REQUIRED)
touchline_test(record_replay_test SOURCES recording/record_replay_test.cpp
               DEPENDS touchline::boards touchline::recording SQLite::SQLite3)
add_dependencies(record_replay_test touchline)  # a run killed while recording
