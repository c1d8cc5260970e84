#include "touchline/recording/log_schema.hpp"

#include <array>

namespace touchline::recording {

std::string encoding_name(Encoding encoding) {
  if (!encoding.deflate) return "raw";
  if (encoding.delta == 0) return "zlib";
  return "delta" + std::to_string(encoding.delta) + "+zlib";
}

std::optional<Encoding> encoding_from_name(std::string_view name) {
  if (name == "raw") return Encoding{};
  if (name == "zlib") return Encoding{true, 0};
  constexpr std::string_view prefix = "delta", suffix = "+zlib";
  if (!name.starts_with(prefix) || !name.ends_with(suffix)) return std::nullopt;
  const auto digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.empty() || digits.size() > 2) return std::nullopt;
  unsigned d = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    d = d * 10 + static_cast<unsigned>(c - '0');
  }
  if (d == 0) return std::nullopt;
  return Encoding{true, static_cast<std::uint8_t>(d)};
}

std::string_view to_string(Call call) {
  switch (call) {
    case Call::configure: return "configure";
    case Call::start: return "start";
    case Call::stop: return "stop";
    case Call::read_encoders: return "read_encoders";
    case Call::set_wheel_speeds: return "set_wheel_speeds";
    case Call::run_loops: return "run_loops";
    case Call::acquire: return "acquire";
    case Call::compass_read: return "compass_read";
    case Call::read_state: return "read_state";
    case Call::head_command: return "head_command";
    case Call::range_read: return "range_read";
    case Call::digital_read: return "digital_read";
    case Call::read_edges: return "read_edges";
    case Call::output_write: return "output_write";
  }
  return "unknown";
}

std::optional<Call> call_from_number(std::int64_t number) {
  if (number < static_cast<std::int64_t>(Call::configure) || number > static_cast<std::int64_t>(Call::output_write)) {
    return std::nullopt;
  }
  return static_cast<Call>(number);
}

std::optional<hal::ErrorCode> error_code_from_string(std::string_view name) {
  constexpr std::array codes = {hal::ErrorCode::timeout,          hal::ErrorCode::disconnected,
                                hal::ErrorCode::io,               hal::ErrorCode::protocol,
                                hal::ErrorCode::invalid_argument, hal::ErrorCode::not_supported,
                                hal::ErrorCode::device_fault};
  for (const auto code : codes) {
    if (hal::to_string(code) == name) return code;
  }
  return std::nullopt;
}

}  // namespace touchline::recording
