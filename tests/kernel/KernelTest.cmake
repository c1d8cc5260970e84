# The kernel bench (docs/kernel-bench.md): GoogleTest binaries run inside a real Linux
# kernel (Debian's, booted in QEMU) against its virtual devices.
#
# touchline_guest_test(<target> SOURCES <src>... [DEPENDS <lib>...])
#   A GoogleTest program meant for the guest. Unlike touchline_test() its tests are not
#   discovered on the host: they need devices only the guest kernel has.
#
# touchline_kernel_test(NAME <name>
#                       TARGETS <guest test target>...
#                       [MODULES <module name or .ko path>...]
#                       [BUILT_MODULES <build script>...]
#                       [MODULE_ARGS "<module> <param>=<value>..."...]
#                       [SETUP <guest shell snippet>]
#                       [FILES <host path>[=<guest path>]...]
#                       [ENV <VAR>=<value>...]
#                       [TIMEOUT <seconds>])
#   One CTest test (label `kernel`) that boots the kernel once, loads MODULES (with their
#   dependencies, in order, by the guest's modprobe; MODULE_ARGS become modprobe.d
#   options), runs SETUP with `sh -e`, then every TARGETS binary, and passes only if each
#   one exits 0. An out-of-tree module is given as the path of its .ko (a generator
#   expression works), or as a script that builds it for the kernel booted and prints
#   the .ko's path (BUILT_MODULES, loaded after MODULES; tests/kernel/build-gpio-sim). FILES land in /kbench/files/<name> unless a guest path is given;
#   an executable among them brings its shared libraries. TIMEOUT (default 120) bounds
#   the boot and the run; the test fails with the guest's console when it is exceeded.
#   Relative SETUP and FILES paths are relative to the calling CMakeLists.txt.

function(touchline_guest_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS" ${ARGN})
  touchline_executable(${name} SOURCES ${ARG_SOURCES} DEPENDS ${ARG_DEPENDS} GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endfunction()

function(touchline_kernel_test)
  cmake_parse_arguments(ARG "" "NAME;SETUP;TIMEOUT" "TARGETS;MODULES;BUILT_MODULES;MODULE_ARGS;FILES;ENV" ${ARGN})
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "touchline_kernel_test: unexpected arguments: ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT ARG_NAME OR NOT ARG_TARGETS)
    message(FATAL_ERROR "touchline_kernel_test: NAME and TARGETS are required")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()

  # The cache is shared by every kernel test of this build tree: the kernel is fetched
  # and unpacked once; each test keeps its initramfs in tests/<name>/.
  set(cmd "${CMAKE_CURRENT_FUNCTION_LIST_DIR}/kbench" run
      --name ${ARG_NAME} --cache "${CMAKE_BINARY_DIR}/kernel-bench" --timeout ${ARG_TIMEOUT})
  foreach(t IN LISTS ARG_TARGETS)
    if(NOT TARGET ${t})
      message(FATAL_ERROR "touchline_kernel_test(${ARG_NAME}): ${t} is not a target")
    endif()
    list(APPEND cmd --test "$<TARGET_FILE:${t}>")
  endforeach()
  foreach(m IN LISTS ARG_MODULES)
    list(APPEND cmd --module "${m}")
  endforeach()
  foreach(b IN LISTS ARG_BUILT_MODULES)
    get_filename_component(_script "${b}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND cmd --module-build "${_script}")
  endforeach()
  foreach(a IN LISTS ARG_MODULE_ARGS)
    list(APPEND cmd --module-args "${a}")
  endforeach()
  if(ARG_SETUP)
    get_filename_component(_setup "${ARG_SETUP}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND cmd --setup "${_setup}")
  endif()
  foreach(f IN LISTS ARG_FILES)
    # A generator expression is left as it is: it names a built file by itself.
    if(NOT f MATCHES "^\\$<" AND NOT IS_ABSOLUTE "${f}")
      set(f "${CMAKE_CURRENT_SOURCE_DIR}/${f}")
    endif()
    list(APPEND cmd --file "${f}")
  endforeach()
  foreach(e IN LISTS ARG_ENV)
    list(APPEND cmd --env "${e}")
  endforeach()

  add_test(NAME ${ARG_NAME} COMMAND ${cmd})
  # CTest's own timeout is the last resort: the harness stops QEMU itself after TIMEOUT
  # and says why; the margin covers fetching the kernel on a cold cache (its download is
  # bounded at 300 s). QEMU runs two virtual CPUs on two host threads: PROCESSORS keeps
  # `ctest -j2` from running timing-sensitive host tests beside it.
  math(EXPR _ctest_timeout "${ARG_TIMEOUT} + 360")
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS kernel TIMEOUT ${_ctest_timeout} PROCESSORS 2)
endfunction()
