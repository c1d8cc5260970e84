# executive: tasks, channels, rate groups, threads and clocks. Knows nothing of devices.
find_package(Threads REQUIRED)
touchline_library(executive SOURCES
  src/executive.cpp
  src/logical_clock.cpp
  src/realtime.cpp
  src/statistics.cpp
  src/stop_request.cpp
  src/trace_hash.cpp
  DEPENDS touchline::hal Threads::Threads)
