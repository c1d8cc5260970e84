#pragma once
// One colour class per pixel (or per sampled pixel): what classification produces and
// what the feature detectors read. Its buffer is allocated once, at set-up, and reused
// frame after frame.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "touchline/vision/colour_class.hpp"

namespace touchline::vision {

class ClassImage {
 public:
  ClassImage() = default;
  ClassImage(int width, int height) { resize(width, height); }
  // Set-up time: allocates when the size grows. Every pixel becomes unknown.
  void resize(int width, int height) {
    width_ = width;
    height_ = height;
    labels_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), kUnknown);
  }
  void clear() { std::fill(labels_.begin(), labels_.end(), kUnknown); }

  int width() const { return width_; }
  int height() const { return height_; }
  ColourClass at(int u, int v) const { return labels_[index(u, v)]; }
  void set(int u, int v, ColourClass c) { labels_[index(u, v)] = c; }
  const ColourClass* row(int v) const { return labels_.data() + static_cast<std::size_t>(v) * width_; }
  ColourClass* row(int v) { return labels_.data() + static_cast<std::size_t>(v) * width_; }
  bool contains(int u, int v) const { return u >= 0 && v >= 0 && u < width_ && v < height_; }

 private:
  std::size_t index(int u, int v) const { return static_cast<std::size_t>(v) * width_ + static_cast<std::size_t>(u); }
  int width_ = 0;
  int height_ = 0;
  std::vector<ColourClass> labels_;
};

}  // namespace touchline::vision
