#pragma once
// The vocabulary of a touchline log (docs/log-format.md): the SQLite application id and
// schema version that identify one, and the device calls its records hold.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "touchline/hal/error.hpp"

namespace touchline::recording {

// A log that cannot be written or read: the message names the file, what was expected
// and what was found.
class LogError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

// PRAGMA application_id of every touchline log: "TLOG" in ASCII.
inline constexpr std::int32_t kApplicationId = 0x544c4f47;
// PRAGMA user_version: the schema's version. A reader refuses a newer one.
inline constexpr int kSchemaVersion = 1;

// One device call a record holds. The numbers are stored in the log: never renumber.
enum class Call : std::uint8_t {
  configure = 1,
  start = 2,
  stop = 3,
  read_encoders = 4,     // WheelDrive
  set_wheel_speeds = 5,  // WheelDrive (an output)
  run_loops = 6,         // WheelDrive
  acquire = 7,           // Camera (a frame, compressed)
  compass_read = 8,      // Compass
  read_state = 9,        // PanTiltHead
  head_command = 10,     // PanTiltHead (an output)
  range_read = 11,       // RangeSensor
  digital_read = 12,     // DigitalInputs
  read_edges = 13,       // DigitalInputs
  output_write = 14,     // DigitalOutput (an output)
};

// How a record's result is stored (column records.encoding): as it is ("raw"), deflated
// ("zlib"), or with each byte first replaced by its difference from the byte `delta`
// before it, modulo 256 ("delta4+zlib": the same component of the previous YUYV pixel
// pair), which leaves a camera's smooth and noisy pixels small numbers that Huffman
// coding alone packs well.
struct Encoding {
  bool deflate = false;
  std::uint8_t delta = 0;  // 0: none; only with deflate

  friend bool operator==(const Encoding&, const Encoding&) = default;
};
std::string encoding_name(Encoding encoding);
std::optional<Encoding> encoding_from_name(std::string_view name);

std::string_view to_string(Call call);
std::optional<Call> call_from_number(std::int64_t number);
// The inverse of hal::to_string(ErrorCode), for errors read back from a log.
std::optional<hal::ErrorCode> error_code_from_string(std::string_view name);

}  // namespace touchline::recording
