# Common compile settings for every touchline target.
#
# touchline_library(NAME folder_name SOURCES ... DEPENDS ...) makes the library
# touchline_<name> with the alias touchline::<name>, public headers in <folder>/include.
# Its DEPENDS are PUBLIC, so a library that another one needs is named once, here. Each
# library is installed (component development) and exported as touchline::<name>.

function(touchline_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                         -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast)
  if(TOUCHLINE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(touchline_sanitize target)
  if(TOUCHLINE_SANITIZE)
    string(REPLACE ";" "," _san "${TOUCHLINE_SANITIZE}")
    target_compile_options(${target} PRIVATE -fsanitize=${_san} -fno-omit-frame-pointer
                           -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${_san})
    # Timing tests relax their deadlines under a sanitizer, which slows code several times.
    target_compile_definitions(${target} PRIVATE TOUCHLINE_UNDER_SANITIZER=1)
  endif()
endfunction()

# With TOUCHLINE_FUZZ, a library also gets libFuzzer's coverage instrumentation
# (fuzzer-no-link: no main), so that the fuzzers in fuzz/ are guided by its branches. The
# test programs of the same tree link it too: the sanitizer runtime has the hooks.
function(touchline_fuzz_instrument target)
  if(TOUCHLINE_FUZZ)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

function(touchline_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  add_library(touchline_${name} ${ARG_SOURCES})
  add_library(touchline::${name} ALIAS touchline_${name})
  target_include_directories(touchline_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(touchline_${name} PUBLIC ${ARG_DEPENDS} PRIVATE ${ARG_PRIVATE_DEPENDS})
  set_target_properties(touchline_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  touchline_warnings(touchline_${name})
  touchline_sanitize(touchline_${name})
  touchline_fuzz_instrument(touchline_${name})
  # libtouchline-dev (cmake/TouchlineInstall.cmake): the archive, its headers, and the
  # target in touchlineTargets, as touchline::<name> for find_package(touchline).
  install(TARGETS touchline_${name} EXPORT touchlineTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
    install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
  endif()
endfunction()

function(touchline_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPENDS})
  touchline_warnings(${name})
  touchline_sanitize(${name})
endfunction()
