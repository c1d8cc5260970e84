# image: writing pictures for people (PNG, uncompressed). Standard library only.
touchline_library(image SOURCES src/png.cpp)
