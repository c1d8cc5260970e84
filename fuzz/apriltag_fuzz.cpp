// libFuzzer target for the AprilTag reader (vision/apriltag_landmark.hpp): whatever a
// camera shows it, a tag held up by anyone included.
//
// Input: byte 0 picks the frame's side (16 to 79 pixels) and whether its rows are padded;
// the rest are its GREY pixels, row by row (zeros where the input runs out). The frame is
// read with tags of 0.16 m through a camera of 60 degrees.
//
// Checked on every input: at most as many tags as there is room for; every tag's id in
// tag36h11's range (0..586), its corners, centre and pose finite, its hamming distance
// within the reader's max_hamming, its reprojection error not negative; a frame of another
// size is unreadable and counted.
// Any disagreement is __builtin_trap(), so libFuzzer reports it as a crash.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

#include "touchline/vision/apriltag_landmark.hpp"

namespace hal = touchline::hal;
namespace vision = touchline::vision;

namespace {

void check(bool condition) {
  if (!condition) __builtin_trap();
}

bool finite(const hal::Pixel& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint32_t side = 16 + (data[0] & 0x3f);
  const bool padded = (data[0] & 0x40) != 0;
  const std::uint32_t stride = side + (padded ? 3 : 0);
  std::vector<std::byte> pixels(static_cast<std::size_t>(stride) * side);
  for (std::size_t i = 1; i < size && i - 1 < pixels.size(); ++i) pixels[i - 1] = std::byte{data[i]};

  const auto k = hal::CameraIntrinsics::from_fov(static_cast<int>(side), static_cast<int>(side), std::numbers::pi / 3.0);
  vision::AprilTagReader reader({}, k);
  hal::FrameView frame;
  frame.data = pixels;
  frame.width = side;
  frame.height = side;
  frame.stride_bytes = stride;
  frame.pixel_format = hal::PixelFormat::grey;
  std::array<vision::AprilTagLandmark, 4> tags{};
  const auto n = reader.read(frame, tags);
  check(n <= tags.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto& t = tags[i];
    check(t.id >= 0 && t.id <= 586);
    check(t.hamming == 0);  // the reader's default max_hamming
    for (const auto& c : t.corners) check(finite(c));
    check(finite(t.center));
    for (const double v : t.translation_m) check(std::isfinite(v));
    for (const auto& row : t.rotation)
      for (const double v : row) check(std::isfinite(v));
    check(t.reprojection_px >= 0.0);
  }
  check(reader.unreadable_frames() == 0);

  // The same bytes as a frame of another size: unreadable, counted, nothing read.
  frame.width = side + 1;
  check(reader.read(frame, tags) == 0);
  check(reader.unreadable_frames() == 1);
  return 0;
}
