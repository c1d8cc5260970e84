#include "touchline/vision/colour_compensation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "touchline/vision/colour_space.hpp"

namespace touchline::vision {

namespace {

bool region_mean(const YuyvView& frame, const ImageRect& r, int step, std::array<double, 3>& mean) {
  if (r.width <= 0 || r.height <= 0 || r.u < 0 || r.v < 0 || r.u + r.width > frame.width() ||
      r.v + r.height > frame.height()) {
    return false;
  }
  double sum[3] = {0.0, 0.0, 0.0};
  int n = 0;
  for (int v = r.v; v < r.v + r.height; v += step) {
    for (int u = r.u; u < r.u + r.width; u += step) {
      const Rgb8 c = yuv_to_rgb(frame.at(u, v));
      sum[0] += c.r;
      sum[1] += c.g;
      sum[2] += c.b;
      ++n;
    }
  }
  for (int c = 0; c < 3; ++c) mean[static_cast<std::size_t>(c)] = sum[c] / n;
  return true;
}

std::uint8_t corrected(double c, double black, double white, const CompensationConfig& k) {
  const double out = k.black_level + (k.white_level - k.black_level) * (c - black) / (white - black);
  return static_cast<std::uint8_t>(std::lround(std::clamp(out, 0.0, 255.0)));
}

}  // namespace

double ReferenceReading::range() const {
  return std::min({white[0] - black[0], white[1] - black[1], white[2] - black[2]});
}

ReferenceReading read_reference(const YuyvView& frame, const CompensationConfig& config) {
  ReferenceReading r;
  const int step = std::max(1, config.sample_step);
  if (!region_mean(frame, config.black, step, r.black) || !region_mean(frame, config.white, step, r.white)) {
    r.status = CompensationStatus::bad_region;
    return r;
  }
  r.status = CompensationStatus::accepted;
  for (int c = 0; c < 3; ++c) {
    const auto i = static_cast<std::size_t>(c);
    if (r.white[i] - r.black[i] < config.min_range) {
      r.status = CompensationStatus::low_range;
      r.low_channel = c;
      break;
    }
  }
  return r;
}

Yuv compensate(Yuv observed, const ReferenceReading& reading, const CompensationConfig& config) {
  const Rgb8 c = yuv_to_rgb(observed);
  return rgb_to_yuv({corrected(c.r, reading.black[0], reading.white[0], config),
                     corrected(c.g, reading.black[1], reading.white[1], config),
                     corrected(c.b, reading.black[2], reading.white[2], config)});
}

CompensatedTable::CompensatedTable(const ColourTable& base, CompensationConfig config)
    : base_(&base), config_(config) {
  // Breadth-first from every named cell over the 26 neighbours: the Chebyshev distance.
  reach_.fill(255);
  std::vector<std::int32_t> queue;
  queue.reserve(kTableCells);
  for (std::size_t i = 0; i < kTableCells; ++i) {
    if (base.cell(i) != kUnknown) {
      reach_[i] = 0;
      queue.push_back(static_cast<std::int32_t>(i));
    }
  }
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int i = queue[head];
    const int y = i >> 10, u = (i >> 5) & 31, v = i & 31;
    const int next = reach_[static_cast<std::size_t>(i)] + 1;
    if (next >= 255) continue;
    for (int dy = -1; dy <= 1; ++dy)
      for (int du = -1; du <= 1; ++du)
        for (int dv = -1; dv <= 1; ++dv) {
          const int ny = y + dy, nu = u + du, nv = v + dv;
          if (ny < 0 || nu < 0 || nv < 0 || ny > 31 || nu > 31 || nv > 31) continue;
          const auto n = static_cast<std::size_t>((ny << 10) | (nu << 5) | nv);
          if (reach_[n] <= next) continue;
          reach_[n] = static_cast<std::uint8_t>(next);
          queue.push_back(static_cast<std::int32_t>(n));
        }
  }
}

bool CompensatedTable::update(const YuyvView& frame) {
  reading_ = read_reference(frame, config_);
  if (reading_.status != CompensationStatus::accepted) return false;
  bool moved = !built_;
  for (std::size_t c = 0; c < 3 && !moved; ++c) {
    moved = std::abs(reading_.black[c] - built_from_.black[c]) > config_.retable_tolerance ||
            std::abs(reading_.white[c] - built_from_.white[c]) > config_.retable_tolerance;
  }
  if (moved) rebuild();
  return true;
}

// An observed cell spans 8 levels per axis; where the correction stretches a channel (a dim
// one: the report's blue), its image spans several cells of the base table, and its centre
// alone may land in an unknown cell between known ones. So the cell takes the class most
// of eight points inside it (at the centres of its octants) map to, unknown only when all
// of them are.
void CompensatedTable::rebuild() {
  // Eqs 1-3 per channel as three 256-entry curves: the cells then cost integer arithmetic.
  for (std::size_t ch = 0; ch < 3; ++ch)
    for (int x = 0; x < 256; ++x) curve_[ch][static_cast<std::size_t>(x)] = corrected(x, reading_.black[ch], reading_.white[ch], config_);
  // How far the eight colours of a cell (+-2 levels on each axis) can land from where its
  // centre lands, in levels of Y, U or V: +-2 in YUV is at most 7.4 levels in R, G or B
  // (with rounding), stretched by the largest gain of eqs 1-3 (plus rounding), and back to
  // YUV at most 0.875 of that (plus rounding); clamping only brings colours closer.
  double gain = 0.0;
  for (std::size_t ch = 0; ch < 3; ++ch) {
    const double range = reading_.white[ch] - reading_.black[ch];
    gain = range > 0.0 ? std::max(gain, std::abs(config_.white_level - config_.black_level) / range) : 1e9;
  }
  const double spread = 0.875 * (7.4 * gain + 1.0) + 1.0;
  const double radius = std::floor(spread / 8.0) + 1.0;  // in cells, per axis
  for (std::size_t i = 0; i < kTableCells; ++i) {
    const Yuv c = table_cell_centre(i);
    const Rgb8 oc = yuv_to_rgb(c);
    const Yuv centre = rgb_to_yuv({curve_[0][oc.r], curve_[1][oc.g], curve_[2][oc.b]});
    if (reach_[table_index(centre.y, centre.u, centre.v)] > radius) {
      table_.set_cell(i, kUnknown);  // no class within reach of any of its eight colours
      continue;
    }
    std::array<std::uint8_t, kMaxClasses> votes{};
    for (int k = 0; k < 8; ++k) {
      const Yuv p{static_cast<std::uint8_t>(c.y + ((k & 1) ? 2 : -2)), static_cast<std::uint8_t>(c.u + ((k & 2) ? 2 : -2)),
                  static_cast<std::uint8_t>(c.v + ((k & 4) ? 2 : -2))};
      const Rgb8 o = yuv_to_rgb(p);
      ++votes[base_->classify(rgb_to_yuv({curve_[0][o.r], curve_[1][o.g], curve_[2][o.b]}))];
    }
    votes[kUnknown] = 0;
    const auto best = std::max_element(votes.begin(), votes.end());
    table_.set_cell(i, *best == 0 ? kUnknown : static_cast<ColourClass>(best - votes.begin()));
  }
  built_from_ = reading_;
  built_ = true;
  ++rebuilds_;
}

}  // namespace touchline::vision
