#include "touchline/vision/landmark_payload.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace touchline::vision {

const char* describe(PayloadError error) {
  switch (error) {
    case PayloadError::none: return "ok";
    case PayloadError::too_long: return "payload longer than 96 bytes";
    case PayloadError::not_ours: return "payload does not start with 'TL1;'";
    case PayloadError::bad_field: return "expected the fields id, x, y, th, s in this order, each once";
    case PayloadError::bad_number: return "a field's value is not a plain decimal number";
    case PayloadError::out_of_range: return "a field's value is outside the format's range";
    case PayloadError::bad_checksum: return "missing or wrong '*CC' CRC-8";
    case PayloadError::implausible: return "landmark outside the field or of a size this robot's codes do not have";
  }
  return "unknown payload error";
}

const char* name(PayloadError error) {
  switch (error) {
    case PayloadError::none: return "none";
    case PayloadError::too_long: return "too_long";
    case PayloadError::not_ours: return "not_ours";
    case PayloadError::bad_field: return "bad_field";
    case PayloadError::bad_number: return "bad_number";
    case PayloadError::out_of_range: return "out_of_range";
    case PayloadError::bad_checksum: return "bad_checksum";
    case PayloadError::implausible: return "implausible";
  }
  return "unknown";
}

std::uint8_t payload_crc8(std::string_view bytes) {
  std::uint8_t crc = 0;
  for (const char c : bytes) {
    crc ^= static_cast<std::uint8_t>(c);
    for (int bit = 0; bit < 8; ++bit) {
      crc = static_cast<std::uint8_t>((crc & 0x80) != 0 ? (crc << 1) ^ 0x07 : crc << 1);
    }
  }
  return crc;
}

namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;  // lower case is not the format's
}

// The grammar's number: '-'? digits ('.' digits?)? with at least one digit, at most 12 bytes.
// std::from_chars alone would also take "inf", "nan" and exponents.
bool plain_number(std::string_view s, bool allow_fraction) {
  if (s.empty() || s.size() > 12) return false;
  std::size_t i = s[0] == '-' ? 1 : 0;
  bool digit = false, dot = false;
  for (; i < s.size(); ++i) {
    if (s[i] >= '0' && s[i] <= '9') {
      digit = true;
    } else if (s[i] == '.' && allow_fraction && !dot && digit) {
      dot = true;
    } else {
      return false;
    }
  }
  return digit && s.back() != '.';
}

// Takes "<name>=<value>" up to the next ';' (or the end) off the front of `rest`.
bool take_field(std::string_view& rest, std::string_view name, std::string_view& value) {
  if (rest.size() <= name.size() || rest.substr(0, name.size()) != name || rest[name.size()] != '=') return false;
  rest.remove_prefix(name.size() + 1);
  const std::size_t end = rest.find(';');
  value = rest.substr(0, end);
  rest.remove_prefix(end == std::string_view::npos ? rest.size() : end + 1);
  return true;
}

PayloadError number(std::string_view s, double lo, double hi, double& out) {
  if (!plain_number(s, true)) return PayloadError::bad_number;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (ec != std::errc{} || ptr != s.data() + s.size()) return PayloadError::bad_number;
  if (!(out >= lo && out <= hi)) return PayloadError::out_of_range;
  return PayloadError::none;
}

PayloadParse fail(PayloadError e) { return {std::nullopt, e}; }

}  // namespace

PayloadParse parse_payload(std::string_view text, const PayloadLimits& limits) {
  if (text.size() > kMaxPayloadBytes) return fail(PayloadError::too_long);
  if (text.substr(0, 4) != "TL1;") return fail(PayloadError::not_ours);
  // The checksum first: a payload that fails it is noise, whatever its fields say.
  const std::size_t star = text.rfind('*');
  if (star == std::string_view::npos || star + 3 != text.size()) return fail(PayloadError::bad_checksum);
  const int hi = hex_digit(text[star + 1]), lo = hex_digit(text[star + 2]);
  if (hi < 0 || lo < 0 || payload_crc8(text.substr(0, star)) != hi * 16 + lo) return fail(PayloadError::bad_checksum);

  std::string_view rest = text.substr(4, star - 4);
  std::string_view id_s, x_s, y_s, th_s, s_s;
  if (!take_field(rest, "id", id_s) || !take_field(rest, "x", x_s) || !take_field(rest, "y", y_s) ||
      !take_field(rest, "th", th_s) || !take_field(rest, "s", s_s) || !rest.empty()) {
    return fail(PayloadError::bad_field);
  }
  // take_field stops at ';': the last one must not have swallowed a trailing separator.
  if (text[star - 1] == ';') return fail(PayloadError::bad_field);

  LandmarkPayload p;
  if (!plain_number(id_s, false) || id_s[0] == '-') return fail(PayloadError::bad_number);
  if (id_s.size() > 4) return fail(PayloadError::out_of_range);
  std::from_chars(id_s.data(), id_s.data() + id_s.size(), p.id);
  double th_deg = 0.0;
  struct Number {
    std::string_view text;
    double lo, hi;
    double* out;
  };
  const Number numbers[] = {{x_s, -1000.0, 1000.0, &p.x_m}, {y_s, -1000.0, 1000.0, &p.y_m},
                            {th_s, -360.0, 360.0, &th_deg}, {s_s, 0.02, 2.0, &p.size_m}};
  for (const Number& f : numbers) {
    if (const PayloadError e = number(f.text, f.lo, f.hi, *f.out); e != PayloadError::none) return fail(e);
  }
  double th = std::remainder(th_deg, 360.0);  // [-180, 180]
  if (th <= -180.0) th += 360.0;
  p.facing_rad = th * std::numbers::pi / 180.0;

  if (p.size_m < limits.min_size_m || p.size_m > limits.max_size_m) return fail(PayloadError::implausible);
  if (limits.half_length_m > 0.0 && std::abs(p.x_m) > limits.half_length_m + limits.margin_m) {
    return fail(PayloadError::implausible);
  }
  if (limits.half_width_m > 0.0 && std::abs(p.y_m) > limits.half_width_m + limits.margin_m) {
    return fail(PayloadError::implausible);
  }
  return {p, PayloadError::none};
}

std::string format_payload(const LandmarkPayload& p) {
  const double th = p.facing_rad * 180.0 / std::numbers::pi;
  char body[kMaxPayloadBytes + 1];
  const bool whole = std::abs(th - std::round(th)) < 1e-9;
  const int n = whole ? std::snprintf(body, sizeof body, "TL1;id=%d;x=%.3f;y=%.3f;th=%.0f;s=%.3f", p.id, p.x_m, p.y_m,
                                      std::round(th) + 0.0, p.size_m)
                      : std::snprintf(body, sizeof body, "TL1;id=%d;x=%.3f;y=%.3f;th=%.1f;s=%.3f", p.id, p.x_m, p.y_m, th,
                                      p.size_m);
  std::string out(body, static_cast<std::size_t>(n > 0 ? n : 0));
  char crc[4];
  std::snprintf(crc, sizeof crc, "*%02X", payload_crc8(out));
  return out + crc;
}

}  // namespace touchline::vision
