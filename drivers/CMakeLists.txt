# drivers: the real backends, each on its own system library.
touchline_library(drivers SOURCES
  src/monotonic_clock.cpp
  DEPENDS touchline::hal)
