#include "touchline/executive/statistics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace touchline::executive {

void ExecHistogram::add(std::int64_t ns) {
  const auto us = static_cast<std::uint64_t>(std::max<std::int64_t>(ns, 0) / 1000);
  // us = 0 -> bucket 0; us in [2^(i-1), 2^i) -> bucket i.
  const std::size_t bucket = us == 0 ? 0 : static_cast<std::size_t>(std::bit_width(us));
  ++buckets_[std::min(bucket, kBuckets - 1)];
}

double ExecHistogram::bucket_upper_us(std::size_t i) { return std::ldexp(1.0, static_cast<int>(std::min(i, kBuckets - 2))); }

void LatencyHistogram::add(std::int64_t ns) {
  ns = std::max<std::int64_t>(ns, 0);
  const auto us = static_cast<std::size_t>(ns / 1000);
  ++bins_[std::min(us, kBins - 1)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
  sum_ns_ += ns;
}

double LatencyHistogram::percentile_us(double fraction) const {
  if (count_ == 0) return 0.0;
  const auto target = static_cast<std::uint64_t>(std::ceil(fraction * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBins; ++i) {
    seen += bins_[i];
    if (seen >= std::max<std::uint64_t>(target, 1)) {
      // The bin [i, i+1) us; the last bin is open-ended, so answer the exact maximum.
      return i == kBins - 1 ? max_us() : std::min(static_cast<double>(i + 1), max_us());
    }
  }
  return max_us();
}

}  // namespace touchline::executive
