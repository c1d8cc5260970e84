# What `cmake --install` puts where, in two components (docs/deploy.md):
#   runtime      the touchline program, the sample boards with their fields and routes
#                (share/touchline/boards), the systemd unit, the udev rules, the sysusers
#                file and docs/deploy.md: Debian package `touchline`
#   development  the static libraries, their headers and the CMake package touchline
#                (lib/cmake/touchline) for find_package(touchline): `libtouchline-dev`
# The libraries and headers are installed by touchline_library() (TouchlineTarget.cmake).
include(CMakePackageConfigHelpers)

install(TARGETS touchline RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(DIRECTORY boards/ DESTINATION ${CMAKE_INSTALL_DATADIR}/touchline/boards COMPONENT runtime
        FILES_MATCHING PATTERN "*.toml" PATTERN "*.csv"
        PATTERN "include" EXCLUDE PATTERN "src" EXCLUDE)
# Paths below lib/ and not CMAKE_INSTALL_LIBDIR: systemd and udev look there on every
# architecture (with the package's prefix /usr: /usr/lib/systemd/system, /usr/lib/udev/rules.d).
install(FILES deploy/systemd/touchline@.service DESTINATION lib/systemd/system COMPONENT runtime)
install(FILES deploy/udev/60-touchline.rules DESTINATION lib/udev/rules.d COMPONENT runtime)
install(FILES deploy/sysusers/touchline.conf DESTINATION lib/sysusers.d COMPONENT runtime)
install(FILES docs/deploy.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)

install(FILES ${PROJECT_BINARY_DIR}/boards/generated/touchline/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/touchline COMPONENT development)
# The archives are built with debug information (RelWithDebInfo: 270 MB of it); installed,
# they keep their symbols and lose that.
if(CMAKE_STRIP)
  install(CODE "
    file(GLOB _archives \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/libtouchline_*.a\")
    foreach(_a IN LISTS _archives)
      execute_process(COMMAND \"${CMAKE_STRIP}\" --strip-debug \"\${_a}\" RESULT_VARIABLE _rc)
      if(NOT _rc EQUAL 0)
        message(FATAL_ERROR \"${CMAKE_STRIP} --strip-debug \${_a} failed\")
      endif()
    endforeach()" COMPONENT development)
endif()

set(_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/touchline)
install(EXPORT touchlineTargets NAMESPACE touchline:: DESTINATION ${_cmake_dir} COMPONENT development)
configure_package_config_file(cmake/touchlineConfig.cmake.in ${PROJECT_BINARY_DIR}/touchlineConfig.cmake
                              INSTALL_DESTINATION ${_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/touchlineConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/touchlineConfig.cmake ${PROJECT_BINARY_DIR}/touchlineConfigVersion.cmake
        DESTINATION ${_cmake_dir} COMPONENT development)
