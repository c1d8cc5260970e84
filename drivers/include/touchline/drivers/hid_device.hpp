#pragma once
// HID devices behind one seam: hidapi's hidraw backend on a robot and in the kernel bench
// (system_hid()), a scripted device in unit tests. And how a board names one device.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "touchline/hal/result.hpp"

namespace touchline::drivers {

struct HidDeviceInfo {
  std::string path;  // /dev/hidrawN
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial;  // UTF-8; empty when the device has none
  std::string manufacturer;
  std::string product;
};

// One open device. Not thread-safe.
class HidHandle {
 public:
  virtual ~HidHandle() = default;
  // One queued input report into `buffer`, without waiting: its size, 0 when nothing is
  // queued, -1 when the device failed (unplugged). Allocates nothing.
  virtual int read(std::span<std::uint8_t> buffer) = 0;
  // What went wrong with the last read that returned -1.
  virtual std::string_view last_error() const = 0;
};

class HidSystem {
 public:
  virtual ~HidSystem() = default;
  // Every HID device present (set-up time: may allocate).
  virtual hal::Result<std::vector<HidDeviceInfo>> enumerate() = 0;
  virtual hal::Result<std::unique_ptr<HidHandle>> open(const std::string& path) = 0;
  // The device's report descriptor, as the kernel has it.
  virtual hal::Result<std::vector<std::uint8_t>> report_descriptor(const std::string& path) = 0;
};

// hidapi (hidraw backend); descriptors from /sys/class/hidraw/hidrawN/device/report_descriptor.
HidSystem& system_hid();

// A board's name for one device: "hid:VVVV:PPPP", "hid:VVVV:PPPP:SERIAL" (hex ids), or a
// hidraw path ("/dev/hidraw0", "/dev/hidraw-compass").
struct HidSelector {
  std::string path;  // set: by path; empty: by ids
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial;  // empty: any

  // What it names, for messages: "16c0:05df", "16c0:05df serial TL-1", "/dev/hidraw0".
  std::string describe() const;
  bool matches(const HidDeviceInfo& device) const;
};

// Parses a selector; on failure, says what is wrong in `*problem`.
std::optional<HidSelector> parse_hid_selector(std::string_view text, std::string* problem);

// "046d:c52b Logitech USB Receiver (/dev/hidraw0)"
std::string describe(const HidDeviceInfo& device);

}  // namespace touchline::drivers
