# behaviour: what the robot decides to do, from what it perceives and where it thinks it
# is: the Ball Blaster strategy, its potential field, the head's landmark search. Depends
# on hal.
touchline_library(behaviour SOURCES
  src/ball_blaster_strategy.cpp
  src/potential_field.cpp
  src/landmark_search.cpp
  src/stall_detector.cpp
  DEPENDS touchline::hal)
