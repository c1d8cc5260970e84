# executive: tasks, channels, rate groups and clocks. Knows nothing of devices.
touchline_library(executive SOURCES
  src/executive.cpp
  src/trace_hash.cpp
  DEPENDS touchline::hal)
