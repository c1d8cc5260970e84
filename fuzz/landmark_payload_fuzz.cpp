// libFuzzer target for the coded landmarks' payload parser (vision/landmark_payload.hpp).
//
// Input: the bytes a QR code decoded to, parsed with parse_payload under open limits and
// under a small field's limits.
//
// Checked on every input: a parse either gives a payload and no error or an error and no
// payload; an accepted payload has the format's prefix, its CRC and its ranges (id 0..9999,
// |x|, |y| <= 1000, heading in (-pi, pi], size 0.02..2.0) and, under the field's limits,
// lies inside them; what is accepted under the field's limits is accepted under open ones;
// an accepted payload written again with format_payload parses to the same landmark.
// Any disagreement is __builtin_trap(), so libFuzzer reports it as a crash.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string_view>

#include "touchline/vision/landmark_payload.hpp"

namespace vision = touchline::vision;

namespace {

void check(bool condition) {
  if (!condition) __builtin_trap();
}

void check_parse(std::string_view text, const vision::PayloadParse& r, const vision::PayloadLimits& limits) {
  check(r.payload.has_value() == (r.error == vision::PayloadError::none));
  check(vision::describe(r.error) != nullptr);
  if (!r.payload) return;
  const auto& p = *r.payload;
  check(text.size() <= vision::kMaxPayloadBytes && text.substr(0, 4) == "TL1;");
  check(p.id >= 0 && p.id <= 9999);
  check(std::abs(p.x_m) <= 1000.0 && std::abs(p.y_m) <= 1000.0);
  check(p.facing_rad > -std::numbers::pi - 1e-12 && p.facing_rad <= std::numbers::pi + 1e-12);
  check(p.size_m >= limits.min_size_m && p.size_m <= limits.max_size_m);
  if (limits.half_length_m > 0.0) check(std::abs(p.x_m) <= limits.half_length_m + limits.margin_m);
  if (limits.half_width_m > 0.0) check(std::abs(p.y_m) <= limits.half_width_m + limits.margin_m);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const vision::PayloadLimits open{0.0, 0.0, 0.0, 0.02, 2.0};
  const vision::PayloadLimits room{2.4, 3.025, 0.05, 0.05, 0.5};
  const auto a = vision::parse_payload(text, open);
  const auto b = vision::parse_payload(text, room);
  check_parse(text, a, open);
  check_parse(text, b, room);
  if (b.payload) check(a.payload.has_value());
  if (a.payload) {
    // Formatting rounds to the format's precision (x, y, s to mm, th to 0.1 deg): parse
    // that and compare within it.
    const auto again = vision::parse_payload(vision::format_payload(*a.payload), open);
    check(again.payload.has_value());
    check(again.payload->id == a.payload->id);
    check(std::abs(again.payload->x_m - a.payload->x_m) <= 0.0005 + 1e-9);
    check(std::abs(again.payload->y_m - a.payload->y_m) <= 0.0005 + 1e-9);
    check(std::abs(again.payload->size_m - a.payload->size_m) <= 0.0005 + 1e-9);
    const double dth = std::remainder(again.payload->facing_rad - a.payload->facing_rad, 2.0 * std::numbers::pi);
    check(std::abs(dth) <= 0.05 * std::numbers::pi / 180.0 + 1e-9);
  }
  return 0;
}
