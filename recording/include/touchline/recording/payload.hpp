#pragma once
// The bytes of a record's args and result: fixed-width little-endian fields, in the
// order docs/log-format.md lists for each call. The writer fills a caller's buffer (no
// allocation, for the control loop); the reader checks every length.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>

namespace touchline::recording {

static_assert(std::endian::native == std::endian::little,
              "the log's fields are the machine's own bytes, which must be little-endian");

class PayloadWriter {
 public:
  explicit PayloadWriter(std::span<std::byte> buffer) : buffer_(buffer) {}

  template <class T>
    requires std::is_arithmetic_v<T>
  void put(T value) {
    bytes(&value, sizeof value);
  }
  void put_bool(bool value) { put(static_cast<std::uint8_t>(value ? 1 : 0)); }
  void bytes(const void* data, std::size_t size) {
    if (size > buffer_.size() - used_) {
      overflow_ = true;
      return;
    }
    if (size > 0) std::memcpy(buffer_.data() + used_, data, size);
    used_ += size;
  }

  std::span<const std::byte> written() const { return buffer_.first(used_); }
  bool overflowed() const { return overflow_; }

 private:
  std::span<std::byte> buffer_;
  std::size_t used_ = 0;
  bool overflow_ = false;
};

class PayloadReader {
 public:
  explicit PayloadReader(std::span<const std::byte> data) : data_(data) {}

  // False (and the value untouched) when the payload is too short.
  template <class T>
    requires std::is_arithmetic_v<T>
  bool get(T& value) {
    if (sizeof value > data_.size() - at_) {
      short_ = true;
      return false;
    }
    std::memcpy(&value, data_.data() + at_, sizeof value);
    at_ += sizeof value;
    return true;
  }
  bool get_bool(bool& value) {
    std::uint8_t b = 0;
    if (!get(b)) return false;
    value = b != 0;
    return true;
  }
  // The next `size` bytes, in place; an empty span (and short()) when fewer are left.
  std::span<const std::byte> bytes(std::size_t size) {
    if (size > data_.size() - at_) {
      short_ = true;
      return {};
    }
    const auto out = data_.subspan(at_, size);
    at_ += size;
    return out;
  }

  // Every field read was there, and nothing is left over.
  bool complete() const { return !short_ && at_ == data_.size(); }
  bool is_short() const { return short_; }

 private:
  std::span<const std::byte> data_;
  std::size_t at_ = 0;
  bool short_ = false;
};

}  // namespace touchline::recording
