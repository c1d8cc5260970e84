#pragma once
// NMEA 0183 heading sentences ($--HDM, $--HDT, $--HDG), as a marine compass or a KVH C100
// sends them. Allocation-free: bytes go into a fixed line buffer, a complete line is
// checked and parsed in place, and what is wrong with a line is counted, not thrown.
// docs/compass.md describes the sentences and what counts as a rejected line.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace touchline::drivers::nmea {

enum class HeadingType : unsigned char {
  magnetic,  // HDM: magnetic heading
  true_north,  // HDT: true heading
  sensor,    // HDG: magnetic sensor heading, with deviation and variation when known
};

// One heading sentence, in degrees clockwise from north as NMEA gives them, in [0, 360)
// (a sentence's 360.0 is 0). East deviation and variation are positive, west negative.
struct HeadingSentence {
  HeadingType type = HeadingType::magnetic;
  std::array<char, 2> talker{};  // "HC", "HE", "II", "GP": not checked against a list
  double heading_deg = 0.0;
  std::optional<double> deviation_deg;  // HDG only, when the field is filled in
  std::optional<double> variation_deg;  // HDG only, when the field is filled in
};

enum class RejectReason : unsigned char {
  bad_checksum,      // *HH does not match, or is not two hex digits
  missing_checksum,  // no *HH and the options require one
  truncated,         // cut short: a new '$' before the end of the line, a one-digit
                     // checksum, or fewer fields than the sentence has
  too_long,          // longer than kMaxSentenceLength: dropped up to the end of the line
  bad_character,     // a control or non-ASCII byte inside the sentence
  bad_field,         // a field that is not a number, out of range, or a wrong unit letter
  unknown_type,      // a well-formed sentence that is not a heading (GGA, proprietary $P...)
};
inline constexpr std::size_t kRejectReasonCount = 7;
std::string_view to_string(RejectReason reason);

struct RejectCounts {
  std::array<std::uint64_t, kRejectReasonCount> by_reason{};
  std::uint64_t noise_bytes = 0;  // bytes outside any sentence (line noise, other protocols)

  std::uint64_t operator[](RejectReason reason) const { return by_reason[static_cast<std::size_t>(reason)]; }
  // Every rejected line except unknown_type, which is a good line we do not use.
  std::uint64_t errors() const;
};

struct ParserOptions {
  // NMEA makes the checksum optional for most sentences, but a compass on a noisy robot
  // should send it; without one a corrupted digit is a wrong heading, so off by default.
  bool accept_missing_checksum = false;
};

// NMEA's limit: 82 characters from '$' through the line end. We keep '$' to the last
// checksum digit (CR LF are not stored), so this many fit, two more than the standard's 80.
inline constexpr std::size_t kMaxSentenceLength = 82;

// XOR of the characters between '$' and '*' (the body passed in, without either).
std::uint8_t checksum(std::string_view body);

// Parses one complete sentence, "$HCHDM,238.5,M*25" (no CR LF). Returns the heading, or
// the reason it is rejected in `*rejected`.
std::optional<HeadingSentence> parse_sentence(std::string_view sentence, const ParserOptions& options,
                                              RejectReason* rejected);

// Assembles lines from a byte stream and parses each. Feed it every byte read from the
// port; push() returns a heading when a byte completes a good heading sentence.
class HeadingParser {
 public:
  explicit HeadingParser(ParserOptions options = {}) : options_(options) {}

  std::optional<HeadingSentence> push(std::uint8_t byte);

  const RejectCounts& rejected() const { return counts_; }
  std::uint64_t accepted() const { return accepted_; }
  // Forgets a half-received line (after a reopen: the rest of it is gone). Keeps counts.
  void reset_line() { state_ = State::between_sentences; length_ = 0; }

 private:
  enum class State : unsigned char { between_sentences, in_sentence, skipping_long_line, skipping_bad_line };

  void reject(RejectReason reason) { ++counts_.by_reason[static_cast<std::size_t>(reason)]; }
  void start_sentence();

  ParserOptions options_;
  State state_ = State::between_sentences;
  std::array<char, kMaxSentenceLength> line_{};
  std::size_t length_ = 0;
  RejectCounts counts_;
  std::uint64_t accepted_ = 0;
};

}  // namespace touchline::drivers::nmea
