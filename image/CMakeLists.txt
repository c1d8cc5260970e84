# image: writing pictures for people (PNG, stored or deflated by zlib) and reading and
# writing PPM/PGM.
find_package(ZLIB REQUIRED)
touchline_library(image SOURCES src/png.cpp src/ppm.cpp PRIVATE_DEPENDS ZLIB::ZLIB)
