// hidapi's hidraw backend behind the HidSystem seam, and board selectors.

#include "touchline/drivers/hid_device.hpp"

#include <hidapi/hidapi.h>
#include <limits.h>
#include <stdlib.h>

#include <cctype>
#include <charconv>
#include <cstdio>
#include <cwchar>
#include <fstream>
#include <iterator>

namespace touchline::drivers {

namespace {

constexpr std::string_view kBackend = "hidapi";

// hidapi's strings are wchar_t (UTF-32 on Linux); boards and messages are UTF-8.
std::string utf8(const wchar_t* text) {
  std::string out;
  if (text == nullptr) return out;
  for (; *text != L'\0'; ++text) {
    const auto c = static_cast<std::uint32_t>(*text);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      out += static_cast<char>(0xE0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (c >> 18));
      out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
  }
  return out;
}

class HidapiHandle final : public HidHandle {
 public:
  explicit HidapiHandle(hid_device* device) : device_(device) {}
  ~HidapiHandle() override { hid_close(device_); }
  HidapiHandle(const HidapiHandle&) = delete;
  HidapiHandle& operator=(const HidapiHandle&) = delete;

  int read(std::span<std::uint8_t> buffer) override {
    // A timeout of 0: poll once. hidraw's poll says POLLHUP/POLLERR once the device is
    // gone, which hidapi returns as -1.
    return hid_read_timeout(device_, buffer.data(), buffer.size(), 0);
  }
  std::string_view last_error() const override {
    const wchar_t* text = hid_error(device_);
    error_ = text != nullptr ? utf8(text) : std::string("unknown hidapi error");
    return error_;
  }

 private:
  hid_device* device_;
  mutable std::string error_;  // filled only on the error path
};

class HidapiSystem final : public HidSystem {
 public:
  hal::Result<std::vector<HidDeviceInfo>> enumerate() override {
    if (auto ready = init(); !ready) return ready.error();
    std::vector<HidDeviceInfo> out;
    hid_device_info* list = hid_enumerate(0, 0);
    for (const hid_device_info* d = list; d != nullptr; d = d->next) {
      // hidapi lists a device once per top-level usage; the board names the node.
      if (!out.empty() && d->path != nullptr && out.back().path == d->path) continue;
      out.push_back({d->path != nullptr ? d->path : "", d->vendor_id, d->product_id, utf8(d->serial_number),
                     utf8(d->manufacturer_string), utf8(d->product_string)});
    }
    hid_free_enumeration(list);
    return out;
  }

  hal::Result<std::unique_ptr<HidHandle>> open(const std::string& path) override {
    if (auto ready = init(); !ready) return ready.error();
    hid_device* device = hid_open_path(path.c_str());
    if (device == nullptr) {
      return hal::Error::format(hal::ErrorCode::io, kBackend, "cannot open %s: %s", path.c_str(),
                                utf8(hid_error(nullptr)).c_str());
    }
    if (hid_set_nonblocking(device, 1) != 0) {
      const std::string why = utf8(hid_error(device));
      hid_close(device);
      return hal::Error::format(hal::ErrorCode::io, kBackend, "%s: cannot make it non-blocking: %s", path.c_str(),
                                why.c_str());
    }
    std::unique_ptr<HidHandle> handle = std::make_unique<HidapiHandle>(device);
    return handle;
  }

  hal::Result<std::vector<std::uint8_t>> report_descriptor(const std::string& path) override {
    // hidapi 0.13 has no hid_get_report_descriptor; the kernel's copy is in sysfs, under
    // the hidraw node's name (a symlink to the node is followed first).
    char real[PATH_MAX];
    if (realpath(path.c_str(), real) == nullptr) {
      return hal::Error::format(hal::ErrorCode::disconnected, kBackend, "%s does not exist", path.c_str());
    }
    const std::string node(real);
    const auto slash = node.rfind('/');
    const std::string name = node.substr(slash + 1);
    if (name.rfind("hidraw", 0) != 0) {
      return hal::Error::format(hal::ErrorCode::invalid_argument, kBackend, "%s is not a hidraw node", path.c_str());
    }
    const std::string sysfs = "/sys/class/hidraw/" + name + "/device/report_descriptor";
    std::ifstream in(sysfs, std::ios::binary);
    if (!in) return hal::Error::format(hal::ErrorCode::io, kBackend, "cannot read %s", sysfs.c_str());
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return bytes;
  }

 private:
  hal::Result<void> init() {
    if (!initialised_) {
      if (hid_init() != 0) {
        return hal::Error::format(hal::ErrorCode::io, kBackend, "hid_init failed: %s", utf8(hid_error(nullptr)).c_str());
      }
      initialised_ = true;
    }
    return hal::ok();
  }
  bool initialised_ = false;
};

bool parse_hex16(std::string_view text, std::uint16_t* out) {
  if (text.size() != 4) return false;
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (ec != std::errc{} || end != text.data() + text.size()) return false;
  *out = static_cast<std::uint16_t>(value);
  return true;
}

}  // namespace

HidSystem& system_hid() {
  static HidapiSystem system;
  return system;
}

std::string HidSelector::describe() const {
  if (!path.empty()) return path;
  char ids[16];
  std::snprintf(ids, sizeof ids, "%04x:%04x", vendor_id, product_id);
  return serial.empty() ? std::string(ids) : std::string(ids) + " serial " + serial;
}

bool HidSelector::matches(const HidDeviceInfo& device) const {
  if (!path.empty()) {
    if (device.path == path) return true;
    // A symlink to the node (a udev rule's /dev/compass): compare where it leads.
    char real[PATH_MAX];
    return realpath(path.c_str(), real) != nullptr && device.path == real;
  }
  return device.vendor_id == vendor_id && device.product_id == product_id && (serial.empty() || device.serial == serial);
}

std::optional<HidSelector> parse_hid_selector(std::string_view text, std::string* problem) {
  auto fail = [&](std::string why) -> std::optional<HidSelector> {
    if (problem != nullptr) *problem = std::move(why);
    return std::nullopt;
  };
  HidSelector s;
  if (!text.empty() && text.front() == '/') {
    s.path = std::string(text);
    return s;
  }
  constexpr std::string_view kPrefix = "hid:";
  if (text.substr(0, kPrefix.size()) != kPrefix) {
    return fail("expected \"hid:VVVV:PPPP\", \"hid:VVVV:PPPP:SERIAL\" or a /dev/hidraw path");
  }
  const std::string_view rest = text.substr(kPrefix.size());
  const auto colon = rest.find(':');
  const std::string_view vendor = rest.substr(0, colon);
  const std::string_view after = colon == std::string_view::npos ? std::string_view{} : rest.substr(colon + 1);
  const auto colon2 = after.find(':');
  const std::string_view product = after.substr(0, colon2);
  if (!parse_hex16(vendor, &s.vendor_id) || colon == std::string_view::npos || !parse_hex16(product, &s.product_id)) {
    return fail("the vendor and product ids must be four hex digits each (hid:16c0:05df)");
  }
  if (colon2 != std::string_view::npos) {
    s.serial = std::string(after.substr(colon2 + 1));
    if (s.serial.empty()) return fail("an empty serial after the ids (drop the last ':' to match any)");
  }
  return s;
}

std::string describe(const HidDeviceInfo& device) {
  char ids[16];
  std::snprintf(ids, sizeof ids, "%04x:%04x", device.vendor_id, device.product_id);
  std::string out(ids);
  if (!device.manufacturer.empty()) out += " " + device.manufacturer;
  if (!device.product.empty()) out += " " + device.product;
  if (!device.serial.empty()) out += " serial " + device.serial;
  return out + " (" + device.path + ")";
}

}  // namespace touchline::drivers
