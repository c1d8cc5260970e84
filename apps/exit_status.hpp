#pragma once
// The touchline command's exit status, the same for every subcommand: 0 done, 1 a failure
// at run time (a device, a file), 2 a usage or configuration error. Messages go to stderr.

#include <iostream>
#include <string>

namespace touchline::apps {

inline constexpr int kOk = 0;
inline constexpr int kFailure = 1;
inline constexpr int kUsage = 2;

// Prints "touchline: <message>" on stderr and returns `code`, for `return fail(..., kUsage);`.
inline int fail(const std::string& message, int code) {
  std::cerr << "touchline: " << message << '\n';
  return code;
}

}  // namespace touchline::apps
