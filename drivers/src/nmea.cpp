#include "touchline/drivers/nmea.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace touchline::drivers::nmea {

std::string_view to_string(RejectReason reason) {
  switch (reason) {
    case RejectReason::bad_checksum: return "bad_checksum";
    case RejectReason::missing_checksum: return "missing_checksum";
    case RejectReason::truncated: return "truncated";
    case RejectReason::too_long: return "too_long";
    case RejectReason::bad_character: return "bad_character";
    case RejectReason::bad_field: return "bad_field";
    case RejectReason::unknown_type: return "unknown_type";
  }
  return "unknown";
}

std::uint64_t RejectCounts::errors() const {
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < by_reason.size(); ++i) {
    if (i != static_cast<std::size_t>(RejectReason::unknown_type)) sum += by_reason[i];
  }
  return sum;
}

std::uint8_t checksum(std::string_view body) {
  std::uint8_t sum = 0;
  for (char c : body) sum = static_cast<std::uint8_t>(sum ^ static_cast<std::uint8_t>(c));
  return sum;
}

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;  // lower case is not the standard's, but harmless
  return -1;
}

// Walks the comma-separated fields of a sentence body without copying them.
class Fields {
 public:
  explicit Fields(std::string_view body) : rest_(body) {}

  // The next field, or nullopt when there are no more (an empty field is "", not nullopt).
  std::optional<std::string_view> next() {
    if (done_) return std::nullopt;
    const auto comma = rest_.find(',');
    if (comma == std::string_view::npos) {
      done_ = true;
      return rest_;
    }
    const auto field = rest_.substr(0, comma);
    rest_.remove_prefix(comma + 1);
    return field;
  }

 private:
  std::string_view rest_;
  bool done_ = false;
};

// A field's number. Empty is "not given" (nullopt, ok); anything that is not a whole
// finite decimal number is bad.
struct Number {
  std::optional<double> value;
  bool ok = true;
};
Number parse_number(std::string_view field) {
  if (field.empty()) return {};
  // from_chars also takes "inf", "nan" and hex floats with chars_format::general; NMEA
  // fields are plain decimals, so ask for fixed and check the result is finite.
  double value = 0.0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value, std::chars_format::fixed);
  if (ec != std::errc{} || end != field.data() + field.size() || !std::isfinite(value)) return {std::nullopt, false};
  return {value, true};
}

// An angle and its E/W letter (HDG's deviation and variation): east positive.
struct SignedAngle {
  std::optional<double> value;
  bool ok = true;
};
SignedAngle parse_east_west(std::string_view magnitude, std::string_view direction) {
  const Number n = parse_number(magnitude);
  if (!n.ok) return {std::nullopt, false};
  if (!n.value) return {std::nullopt, direction.empty() || direction == "E" || direction == "W"};
  if (*n.value < 0.0 || *n.value > 180.0) return {std::nullopt, false};
  if (direction == "E") return {*n.value, true};
  if (direction == "W") return {-*n.value, true};
  return {std::nullopt, false};  // a value with no direction is ambiguous: reject rather than guess
}

bool valid_heading(double deg) { return deg >= 0.0 && deg <= 360.0; }

}  // namespace

std::optional<HeadingSentence> parse_sentence(std::string_view sentence, const ParserOptions& options,
                                              RejectReason* rejected) {
  auto fail = [rejected](RejectReason reason) -> std::optional<HeadingSentence> {
    if (rejected != nullptr) *rejected = reason;
    return std::nullopt;
  };
  if (sentence.empty() || sentence.front() != '$') return fail(RejectReason::truncated);
  if (sentence.size() > kMaxSentenceLength) return fail(RejectReason::too_long);
  for (char c : sentence) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte > 0x7e) return fail(RejectReason::bad_character);
  }

  std::string_view body = sentence.substr(1);
  const auto star = body.find('*');
  if (star != std::string_view::npos) {
    const std::string_view digits = body.substr(star + 1);
    body = body.substr(0, star);
    if (digits.size() < 2) return fail(RejectReason::truncated);
    if (digits.size() > 2) return fail(RejectReason::bad_checksum);
    const int high = hex_value(digits[0]);
    const int low = hex_value(digits[1]);
    if (high < 0 || low < 0 || checksum(body) != high * 16 + low) return fail(RejectReason::bad_checksum);
  } else if (!options.accept_missing_checksum) {
    return fail(RejectReason::missing_checksum);
  }

  Fields fields(body);
  const std::string_view address = *fields.next();
  // A talker sentence's address is two talker letters and three of the type; proprietary
  // sentences start with P and have their own layouts.
  if (address.size() != 5 || address[0] == 'P') return fail(RejectReason::unknown_type);
  const std::string_view type = address.substr(2);
  HeadingSentence out;
  out.talker = {address[0], address[1]};
  if (type == "HDM") {
    out.type = HeadingType::magnetic;
  } else if (type == "HDT") {
    out.type = HeadingType::true_north;
  } else if (type == "HDG") {
    out.type = HeadingType::sensor;
  } else {
    return fail(RejectReason::unknown_type);
  }

  const auto heading_field = fields.next();
  if (!heading_field) return fail(RejectReason::truncated);
  const Number heading = parse_number(*heading_field);
  // An empty heading is how a compass says "no data": still not a heading we can use.
  if (!heading.ok || !heading.value || !valid_heading(*heading.value)) return fail(RejectReason::bad_field);
  // Some compasses send north as 360.0: the same direction, given here as 0 so that every
  // heading is in [0, 360) (found by the NMEA fuzzer, fuzz/corpus/nmea/heading_360).
  out.heading_deg = *heading.value == 360.0 ? 0.0 : *heading.value;

  if (out.type == HeadingType::sensor) {
    const auto deviation = fields.next();
    const auto deviation_dir = fields.next();
    const auto variation = fields.next();
    const auto variation_dir = fields.next();
    if (!variation_dir) return fail(RejectReason::truncated);
    const SignedAngle dev = parse_east_west(*deviation, *deviation_dir);
    const SignedAngle var = parse_east_west(*variation, *variation_dir);
    if (!dev.ok || !var.ok) return fail(RejectReason::bad_field);
    out.deviation_deg = dev.value;
    out.variation_deg = var.value;
  } else {
    const auto unit = fields.next();
    if (!unit) return fail(RejectReason::truncated);
    const std::string_view expected = out.type == HeadingType::magnetic ? "M" : "T";
    if (!unit->empty() && *unit != expected) return fail(RejectReason::bad_field);
  }
  return out;
}

void HeadingParser::start_sentence() {
  state_ = State::in_sentence;
  line_[0] = '$';
  length_ = 1;
}

std::optional<HeadingSentence> HeadingParser::push(std::uint8_t byte) {
  const char c = static_cast<char>(byte);
  // A '$' always starts a sentence: one that cuts into another means the first lost its end.
  if (c == '$') {
    if (state_ == State::in_sentence) reject(RejectReason::truncated);
    start_sentence();
    return std::nullopt;
  }
  switch (state_) {
    case State::between_sentences:
      ++counts_.noise_bytes;
      return std::nullopt;
    case State::skipping_long_line:
    case State::skipping_bad_line:
      if (c == '\n') state_ = State::between_sentences;
      return std::nullopt;
    case State::in_sentence:
      break;
  }
  if (c == '\r') return std::nullopt;  // CR LF ends a line; a lone LF is accepted too
  if (c == '\n') {
    state_ = State::between_sentences;
    RejectReason reason{};
    auto heading = parse_sentence(std::string_view(line_.data(), length_), options_, &reason);
    if (heading) {
      ++accepted_;
    } else {
      reject(reason);
    }
    return heading;
  }
  if (byte < 0x20 || byte > 0x7e) {
    reject(RejectReason::bad_character);
    state_ = State::skipping_bad_line;
    return std::nullopt;
  }
  if (length_ == line_.size()) {
    reject(RejectReason::too_long);
    state_ = State::skipping_long_line;
    return std::nullopt;
  }
  line_[length_++] = c;
  return std::nullopt;
}

}  // namespace touchline::drivers::nmea
