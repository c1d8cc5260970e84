// libFuzzer target for the NMEA 0183 heading parser (drivers/nmea.hpp): what a serial
// compass's line can carry, noise included.
//
// Input: a byte stream, pushed byte by byte into a HeadingParser that wants the checksum
// and into one that accepts sentences without; each line of it (up to LF) is also parsed
// on its own with parse_sentence.
//
// Checked on every input: every heading is finite and in [0, 360); deviation and variation
// only on HDG and finite; the strict parser never accepts what the lenient one refuses,
// and accepts no more sentences; counts add up (each complete line is accepted or rejected
// once, and there are no more of them than line ends and '$'s); a sentence
// parse_sentence rejects names a reason.
// Any disagreement is __builtin_trap(), so libFuzzer reports it as a crash.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "touchline/drivers/nmea.hpp"

namespace nmea = touchline::drivers::nmea;

namespace {

void check(bool condition) {
  if (!condition) __builtin_trap();
}

void check_heading(const nmea::HeadingSentence& h) {
  check(std::isfinite(h.heading_deg) && h.heading_deg >= 0.0 && h.heading_deg < 360.0);
  if (h.type != nmea::HeadingType::sensor) check(!h.deviation_deg && !h.variation_deg);
  if (h.deviation_deg) check(std::isfinite(*h.deviation_deg));
  if (h.variation_deg) check(std::isfinite(*h.variation_deg));
}

std::uint64_t total(const nmea::RejectCounts& c) {
  std::uint64_t n = 0;
  for (const auto v : c.by_reason) n += v;
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nmea::HeadingParser strict;
  nmea::HeadingParser lenient({.accept_missing_checksum = true});
  std::uint64_t boundaries = 0;  // line ends and '$'s: each can end at most one line
  for (std::size_t i = 0; i < size; ++i) {
    const auto a = strict.push(data[i]);
    const auto b = lenient.push(data[i]);
    if (a) check_heading(*a);
    if (b) check_heading(*b);
    if (a) {
      // A sentence with a good checksum is good under either option, and read the same.
      check(b.has_value());
      check(a->heading_deg == b->heading_deg && a->type == b->type);
    }
    if (data[i] == '\n' || data[i] == '\r' || data[i] == '$') ++boundaries;
  }
  check(strict.accepted() <= lenient.accepted());
  check(strict.accepted() + total(strict.rejected()) <= boundaries + 1);
  check(lenient.accepted() + total(lenient.rejected()) <= boundaries + 1);
  check(strict.rejected().noise_bytes <= size && lenient.rejected().noise_bytes <= size);

  // Each line on its own, as parse_sentence gets it.
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t from = 0;
  while (from <= text.size()) {
    std::size_t end = text.find('\n', from);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(from, end - from);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    auto why_strict = nmea::RejectReason::unknown_type, why_lax = nmea::RejectReason::unknown_type;
    const auto strict_line = nmea::parse_sentence(line, {}, &why_strict);
    const auto lax_line = nmea::parse_sentence(line, {.accept_missing_checksum = true}, &why_lax);
    if (strict_line) {
      check_heading(*strict_line);
      check(lax_line.has_value() && lax_line->heading_deg == strict_line->heading_deg);
    } else {
      check(!nmea::to_string(why_strict).empty());
    }
    if (lax_line) check_heading(*lax_line);
    if (!lax_line) check(!nmea::to_string(why_lax).empty());
    from = end + 1;
  }
  return 0;
}
