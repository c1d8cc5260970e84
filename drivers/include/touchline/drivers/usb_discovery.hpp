#pragma once
// USB devices by identity: "usb:VVVV:PPPP[:SERIAL]" names a device by its vendor and
// product id (and serial string), whatever /dev node the kernel gave it this time.
// Enumeration goes through libusb (the device list and descriptors); everything else is
// read from sysfs, so that no device is opened to learn its strings or nodes:
//
//   bus 1, ports 1.4  ->  /sys/bus/usb/devices/1-1.4/{serial,manufacturer,product}
//                          /sys/bus/usb/devices/1-1.4/1-1.4:1.0/tty/ttyACM0   (cdc_acm)
//                          /sys/bus/usb/devices/1-1.4/1-1.4:1.0/ttyUSB0       (usb-serial: ftdi_sio, ...)
//                          /sys/bus/usb/devices/1-1.4/1-1.4:1.0/video4linux/video0
//                          /sys/bus/usb/devices/1-1.4/1-1.4:1.0/0003:...:.../hidraw/hidraw0
//
// The libusb side is behind UsbBackend and sysfs is a root directory, so tests run the
// same code on a fake device list and a fake tree. docs/serial.md describes the names.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "touchline/hal/result.hpp"

namespace touchline::drivers {

// A parsed "usb:VVVV:PPPP[:SERIAL]".
struct UsbName {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
  std::string serial;  // empty: any serial
  std::string text() const;  // back to "usb:0403:6014:A50285BI"
};

// True when `name` is meant as a USB identity (starts with "usb:"), valid or not.
bool is_usb_name(std::string_view name);

// Errors (invalid_argument) say which part is wrong and what was expected.
hal::Result<UsbName> parse_usb_name(std::string_view name);

enum class UsbNodeKind { serial, video, hidraw };
std::string_view to_string(UsbNodeKind kind);

struct UsbNode {
  UsbNodeKind kind;
  std::string path;  // "/dev/ttyACM0"
};

// One device as libusb lists it: ids and where it sits. Strings are libusb's fallback
// only (UsbBackend::descriptor_strings), when sysfs has none.
struct UsbListedDevice {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
  std::uint8_t bus = 0;
  std::vector<std::uint8_t> ports;  // root hub port first; empty for a root hub
};

struct UsbStrings {
  std::string serial, manufacturer, product;
};

// The libusb seam.
class UsbBackend {
 public:
  virtual ~UsbBackend() = default;
  virtual hal::Result<std::vector<UsbListedDevice>> list() = 0;
  // Opens the device to read its string descriptors (needs permission on its usbfs node).
  virtual UsbStrings descriptor_strings(const UsbListedDevice& device) = 0;
  // Whether libusb delivers hot-plug events on this system (LIBUSB_CAP_HAS_HOTPLUG).
  virtual bool has_hotplug() const { return false; }
};

// The real one: a fresh libusb context per call, so a list is always current (a context
// kept open only learns of changes through hot-plug events, which need udev or netlink).
std::unique_ptr<UsbBackend> make_libusb_backend();

struct UsbDevice {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
  std::string sysfs_name;  // "1-1.4"
  std::string sysfs_path;  // "/sys/bus/usb/devices/1-1.4"
  std::string serial, manufacturer, product_name;
  std::vector<UsbNode> nodes;  // by kind, then by number
  std::string id_text() const;  // "0403:6014"
  bool matches(const UsbName& name) const;
};

struct UsbDiscoveryRoots {
  std::string sysfs = "/sys";
  std::string dev = "/dev";  // node paths are made under this
};

class UsbDiscovery {
 public:
  UsbDiscovery(UsbBackend& backend, UsbDiscoveryRoots roots = {});

  // The connected devices, root hubs left out.
  hal::Result<std::vector<UsbDevice>> devices() const;

  // The nodes of `kind` of the one device `name` matches, in order. Errors:
  // disconnected (no such device, or it has no such node yet), invalid_argument (several
  // devices match and the name has no serial: the message lists their serials).
  hal::Result<std::vector<std::string>> resolve(const UsbName& name, UsbNodeKind kind) const;

  // The same, from a device list already taken.
  static hal::Result<std::vector<std::string>> resolve_in(const std::vector<UsbDevice>& devices, const UsbName& name,
                                                          UsbNodeKind kind);

  UsbBackend& backend() const { return backend_; }
  const UsbDiscoveryRoots& roots() const { return roots_; }

 private:
  UsbBackend& backend_;
  UsbDiscoveryRoots roots_;
};

}  // namespace touchline::drivers
