# A project of someone else's, built against an installed touchline (libtouchline-dev):
# tests/package/package_test.sh points CMAKE_PREFIX_PATH at a staged install.
cmake_minimum_required(VERSION 3.25)
project(touchline_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(touchline 0.1 REQUIRED)
add_executable(board-hash main.cpp)
target_link_libraries(board-hash PRIVATE touchline::boards)
