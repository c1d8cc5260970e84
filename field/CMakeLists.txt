# field: the model of a robot's environment (lines, goals, poles, beacons, coded
# landmarks, walls), shared by the simulated world and localization.
touchline_library(field SOURCES src/field.cpp DEPENDS touchline::hal)
