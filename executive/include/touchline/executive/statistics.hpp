#pragma once
// Fixed-size, allocation-free statistics for the control loop: execution times in
// power-of-two microsecond buckets, and wake-up latency in one-microsecond bins.

#include <array>
#include <cstdint>

namespace touchline::executive {

// Execution times: bucket 0 holds [0, 1) us, bucket i holds [2^(i-1), 2^i) us; the last
// bucket holds everything longer.
class ExecHistogram {
 public:
  static constexpr std::size_t kBuckets = 24;
  void add(std::int64_t ns);
  const std::array<std::uint64_t, kBuckets>& buckets() const { return buckets_; }
  // The upper bound of bucket i, in microseconds (the last bucket's is its lower bound).
  static double bucket_upper_us(std::size_t i);

 private:
  std::array<std::uint64_t, kBuckets> buckets_{};
};

// Latencies with 1 us resolution up to kBins - 1 us, and an exact maximum.
class LatencyHistogram {
 public:
  static constexpr std::size_t kBins = 5000;
  void add(std::int64_t ns);
  std::uint64_t count() const { return count_; }
  // The smallest latency (in us, bin resolution) at or below which `fraction` of the
  // samples lie; 0 when there are none.
  double percentile_us(double fraction) const;
  double max_us() const { return static_cast<double>(max_ns_) / 1e3; }
  double mean_us() const { return count_ ? static_cast<double>(sum_ns_) / static_cast<double>(count_) / 1e3 : 0.0; }

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
  std::int64_t sum_ns_ = 0;
};

}  // namespace touchline::executive
