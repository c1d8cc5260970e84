#pragma once
// The text a coded landmark (a QR code on a wall, SanBot paper sec. 3.1 and 4.1) carries: its
// id, its pose in the world and its printed size, so that the robot needs no map of the codes.
// The paper gives no encoding; this one is ours ("TL1", docs/vision.md):
//
//   TL1;id=<n>;x=<m>;y=<m>;th=<deg>;s=<m>*<CC>
//
//   TL1   format and version; anything else is not one of ours
//   id    0..9999, decimal digits only
//   x, y  the code's centre in the field frame, metres, |x|, |y| <= 1000
//   th    the direction the printed side faces, degrees counter-clockwise from +x, -360..360
//   s     the side of the module square (quiet zone not included), metres, 0.02..2.0
//   CC    CRC-8 (polynomial 0x07, initial 0) of every byte before '*', two upper-case hex digits
//
// Fields come in this order, each once; numbers are an optional '-', digits and at most one
// '.', at most 12 characters. QR's own error correction guards the modules; the CRC catches a
// code printed from a typo and a stranger's QR code that happens to start with "TL1". A payload
// that parses can still be implausible where the robot is: outside the field, or a size
// outside what the robot's codes use (PayloadLimits).
// Parsing never allocates and never throws: it runs on the camera thread for every code read.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace touchline::vision {

struct LandmarkPayload {
  int id = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double facing_rad = 0.0;  // normalised to (-pi, pi]
  double size_m = 0.0;
};

enum class PayloadError : std::uint8_t {
  none,
  too_long,        // more than kMaxPayloadBytes
  not_ours,        // does not start with "TL1;"
  bad_field,       // a field missing, out of order, repeated, or with the wrong name
  bad_number,      // not a number of the format's grammar
  out_of_range,    // a number outside the format's range
  bad_checksum,    // missing '*CC', or the CRC does not match
  implausible,     // well formed, but outside the limits of this robot's world
};
inline constexpr std::size_t kPayloadErrorCount = 8;
inline constexpr std::size_t kMaxPayloadBytes = 96;

// A one-line reason for an error (static storage, for logs and health messages).
const char* describe(PayloadError error);
// The error's name as the enumerator spells it ("bad_checksum"; static storage: summaries' keys).
const char* name(PayloadError error);

struct PayloadLimits {
  // The field's extent, centred on the origin (field::Field length_m along x, width_m along y),
  // plus a margin for codes on the outer walls. Zero: no bound on position.
  double half_length_m = 0.0;
  double half_width_m = 0.0;
  double margin_m = 0.05;
  double min_size_m = 0.05;
  double max_size_m = 0.5;
};

struct PayloadParse {
  std::optional<LandmarkPayload> payload;
  PayloadError error = PayloadError::none;
};

// The format's CRC-8 (polynomial 0x07, initial value 0, no reflection: CRC-8/SMBUS).
std::uint8_t payload_crc8(std::string_view bytes);

// Parses and checks one payload against the format and then against `limits`.
PayloadParse parse_payload(std::string_view text, const PayloadLimits& limits);

// Writes the payload of a landmark (for fields and tests): x, y and s with three decimals,
// th in whole degrees when it is one and with one decimal otherwise (set-up time: allocates).
std::string format_payload(const LandmarkPayload& p);

}  // namespace touchline::vision
