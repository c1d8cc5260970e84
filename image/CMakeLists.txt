# image: writing pictures for people (PNG, uncompressed) and reading and writing PPM/PGM.
# Standard library only.
touchline_library(image SOURCES src/png.cpp src/ppm.cpp)
