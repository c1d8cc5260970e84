# recording: `touchline run --record` and `touchline replay`. Device inputs (and the
# commands sent to outputs) go into one SQLite file (docs/log-format.md) through
# recording decorators of the HAL interfaces; replay devices give them back in order.
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)

touchline_library(recording SOURCES
  src/log_schema.cpp
  src/sqlite.cpp
  src/recorder.cpp
  src/recording_devices.cpp
  src/log_file.cpp
  src/replay_devices.cpp
  DEPENDS touchline::hal
  PRIVATE_DEPENDS SQLite::SQLite3 ZLIB::ZLIB nlohmann_json::nlohmann_json)
