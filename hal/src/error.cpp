#include "touchline/hal/error.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>

#include "touchline/hal/result.hpp"

namespace touchline::hal {

std::string_view to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::timeout: return "timeout";
    case ErrorCode::disconnected: return "disconnected";
    case ErrorCode::io: return "io";
    case ErrorCode::protocol: return "protocol";
    case ErrorCode::invalid_argument: return "invalid_argument";
    case ErrorCode::not_supported: return "not_supported";
    case ErrorCode::device_fault: return "device_fault";
  }
  return "unknown";
}

Error::Error(ErrorCode code, std::string_view device, std::string_view what) : code_(code) {
  append(device);
  append(": ");
  append(what);
}

Error Error::format(ErrorCode code, std::string_view device, const char* fmt, ...) {
  Error e;
  e.code_ = code;
  e.append(device);
  e.append(": ");
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(e.message_.data() + e.length_, e.message_.size() - e.length_, fmt, args);
  va_end(args);
  if (n > 0) e.length_ = std::min(e.length_ + static_cast<std::size_t>(n), kMessageCapacity);
  return e;
}

void Error::append(std::string_view s) {
  const std::size_t n = std::min(s.size(), kMessageCapacity - length_);
  std::copy_n(s.data(), n, message_.data() + length_);
  length_ += n;
  message_[length_] = '\0';
}

namespace detail {
void bad_result_access(const Error* error) {
  if (error != nullptr) {
    std::fprintf(stderr, "touchline: value() of a failed Result: %.*s\n",
                 static_cast<int>(error->message().size()), error->message().data());
  } else {
    std::fprintf(stderr, "touchline: error() of a good Result\n");
  }
  std::abort();
}
}  // namespace detail

}  // namespace touchline::hal
