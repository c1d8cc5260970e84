# plot: pictures of a run for people (the field, the paths, the ellipses, the sightings),
# drawn with OpenCV's anti-aliased primitives and written as PNG.
touchline_library(plot SOURCES src/run_plot.cpp
  DEPENDS touchline::boards touchline::image
  PRIVATE_DEPENDS touchline::opencv touchline::localization)
