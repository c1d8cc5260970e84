#pragma once
// Errors are values. An Error carries a code and a message that names the device; the
// message lives in a fixed buffer, so making, copying and returning an Error never
// allocates, and control-loop code can fail without touching the heap.

#include <array>
#include <cstddef>
#include <cstdio>
#include <string_view>

namespace touchline::hal {

enum class ErrorCode : unsigned char {
  timeout,           // no answer within the stated timeout
  disconnected,      // the device is gone (unplugged, ENODEV)
  io,                // the operating system reported an I/O error
  protocol,          // the device answered, but not in its protocol (bad checksum, bad length)
  invalid_argument,  // the caller asked for something impossible (out of range, wrong state)
  not_supported,     // the device or backend cannot do this
  device_fault,      // the device itself reports a fault (overload, overheat)
};

// Stable lower-case name of a code, as used in logs and JSON ("timeout", "device_fault").
std::string_view to_string(ErrorCode code);

class Error {
 public:
  static constexpr std::size_t kMessageCapacity = 159;

  Error(ErrorCode code, std::string_view device, std::string_view what);

  // printf-style message; the device name is put in front: "pan_tilt: no status packet from ID 3".
  [[gnu::format(printf, 3, 4)]] static Error format(ErrorCode code, std::string_view device,
                                                    const char* fmt, ...);

  ErrorCode code() const { return code_; }
  // "device: what happened", cut to kMessageCapacity characters if longer.
  std::string_view message() const { return {message_.data(), length_}; }

 private:
  Error() = default;
  void append(std::string_view s);

  ErrorCode code_ = ErrorCode::io;
  std::size_t length_ = 0;
  std::array<char, kMessageCapacity + 1> message_{};
};

}  // namespace touchline::hal
