#pragma once
// Adaptive sampling (Ball Blaster 4.3.2): classify a sparse, uniform grid of the frame
// first, then only around the pixels that matter (the classes of interest: ball and goal),
// so the time spent follows the information. The frame is cut into blocks of `step` x
// `step` pixels; the grid is each block's top-left pixel. A block whose grid pixel is of
// interest is classified whole, and so is every neighbour (8-connected) of a whole block
// that holds a pixel of interest, until the blobs of interest and a one-block margin
// around them are classified. Pixels not classified are unknown. The 3x3 filter then
// sees whole blobs (the report's reason for not sampling a plain subset only).
//
// Set-up allocates (the block flags and work queue); run() allocates nothing.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

using ClassMask = std::array<bool, kMaxClasses>;

// The blocks a sampler classified whole: every pixel of interest lies in one of them, so
// the stages after sampling (filter, horizon, blobs) visit only these.
struct SampledBlocks {
  std::span<const std::int32_t> blocks;  // index by * blocks_across + bx
  int step = 1;
  int blocks_across = 1;
  int width = 0, height = 0;
  // The pixel rectangle of one block, clipped to the image: [u0, u1) x [v0, v1).
  void bounds(std::int32_t b, int& u0, int& v0, int& u1, int& v1) const {
    u0 = (b % blocks_across) * step;
    v0 = (b / blocks_across) * step;
    u1 = u0 + step < width ? u0 + step : width;
    v1 = v0 + step < height ? v0 + step : height;
  }
};

struct SamplingConfig {
  int step = 4;          // grid spacing in pixels, 1..16 (1: classify everything)
  ClassMask interesting{};
};

class AdaptiveSampler {
 public:
  // Throws std::invalid_argument for a step outside 1..16 or a size below 2 x 1.
  AdaptiveSampler(int width, int height, SamplingConfig config);

  // Classifies `frame` (of the set-up size) into `out` (cleared first). Returns how many
  // pixels were classified.
  std::size_t run(const ColourTable& table, const YuyvView& frame, ClassImage& out);

  // After run(): the blocks classified whole.
  SampledBlocks whole_blocks() const { return {{queue_.data(), whole_}, config_.step, bw_, width_, height_}; }
  int blocks_across() const { return bw_; }
  int blocks_down() const { return bh_; }

 private:
  bool classify_block(const ColourTable& table, const YuyvView& frame, ClassImage& out, int bx, int by);
  int width_, height_;
  SamplingConfig config_;
  int bw_, bh_;
  std::vector<std::uint8_t> done_;   // per block: classified whole
  std::vector<std::int32_t> queue_;  // blocks to classify whole
  std::size_t classified_ = 0;
  std::size_t whole_ = 0;
};

}  // namespace touchline::vision
