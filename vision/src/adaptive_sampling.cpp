#include "touchline/vision/adaptive_sampling.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace touchline::vision {

AdaptiveSampler::AdaptiveSampler(int width, int height, SamplingConfig config)
    : width_(width), height_(height), config_(config) {
  if (config.step < 1 || config.step > 16) {
    throw std::invalid_argument("adaptive sampling: step " + std::to_string(config.step) + ", expected 1 to 16");
  }
  if (width < 2 || height < 1) throw std::invalid_argument("adaptive sampling: a frame of at least 2 x 1 pixels");
  bw_ = (width + config.step - 1) / config.step;
  bh_ = (height + config.step - 1) / config.step;
  done_.assign(static_cast<std::size_t>(bw_) * static_cast<std::size_t>(bh_), 0);
  queue_.assign(done_.size(), 0);
}

bool AdaptiveSampler::classify_block(const ColourTable& table, const YuyvView& frame, ClassImage& out, int bx, int by) {
  const int u0 = bx * config_.step, v0 = by * config_.step;
  const int u1 = std::min(u0 + config_.step, width_), v1 = std::min(v0 + config_.step, height_);
  bool any = false;
  for (int v = v0; v < v1; ++v) {
    const std::uint8_t* row = frame.row(v);
    ColourClass* o = out.row(v);
    for (int u = u0; u < u1; ++u) {
      const std::uint8_t* pair = row + static_cast<std::size_t>(u & ~1) * 2;
      const ColourClass c = table.classify({pair[(u & 1) * 2], pair[1], pair[3]});
      o[u] = c;
      any = any || config_.interesting[c];
    }
  }
  classified_ += static_cast<std::size_t>((u1 - u0) * (v1 - v0));
  return any;
}

std::size_t AdaptiveSampler::run(const ColourTable& table, const YuyvView& frame, ClassImage& out) {
  if (frame.width() != width_ || frame.height() != height_ || out.width() != width_ || out.height() != height_) {
    throw std::invalid_argument("adaptive sampling: set up for " + std::to_string(width_) + " x " +
                                std::to_string(height_) + ", given a frame of " + std::to_string(frame.width()) +
                                " x " + std::to_string(frame.height()));
  }
  out.clear();
  std::fill(done_.begin(), done_.end(), 0);
  classified_ = 0;
  whole_ = 0;
  std::size_t head = 0, tail = 0;
  const int s = config_.step;
  // The sparse grid.
  for (int by = 0; by < bh_; ++by) {
    const int v = by * s;
    const std::uint8_t* row = frame.row(v);
    ColourClass* o = out.row(v);
    for (int bx = 0; bx < bw_; ++bx) {
      const int u = bx * s;
      const std::uint8_t* pair = row + static_cast<std::size_t>(u & ~1) * 2;
      const ColourClass c = table.classify({pair[(u & 1) * 2], pair[1], pair[3]});
      o[u] = c;
      ++classified_;
      if (config_.interesting[c]) {
        const std::size_t b = static_cast<std::size_t>(by) * bw_ + bx;
        done_[b] = 1;
        queue_[tail++] = static_cast<std::int32_t>(b);
      }
    }
  }
  // Grow around what is of interest, block by block.
  while (head < tail) {
    const int b = queue_[head++];
    const int bx = b % bw_, by = b / bw_;
    --classified_;  // its grid pixel was counted with the grid
    if (!classify_block(table, frame, out, bx, by)) continue;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = bx + dx, ny = by + dy;
        if (nx < 0 || ny < 0 || nx >= bw_ || ny >= bh_) continue;
        const std::size_t n = static_cast<std::size_t>(ny) * bw_ + nx;
        if (done_[n]) continue;
        done_[n] = 1;
        queue_[tail++] = static_cast<std::int32_t>(n);
      }
  }
  whole_ = tail;
  return classified_;
}

}  // namespace touchline::vision
