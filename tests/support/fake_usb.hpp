#pragma once
// A fake USB system for tests of usb: names: a device list at the libusb seam
// (drivers::UsbBackend) and the sysfs tree the kernel would make for it, in a temp dir:
//
//   <root>/sys/bus/usb/devices/1-2/{serial,manufacturer,product}
//   <root>/sys/bus/usb/devices/1-2/1-2:1.0/tty/ttyACM0
//   <root>/dev/ttyACM0            (a symlink to whatever the test wants: a pty's slave)

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include "touchline/drivers/usb_discovery.hpp"

namespace touchline::testing {

class FakeUsbBackend final : public drivers::UsbBackend {
 public:
  hal::Result<std::vector<drivers::UsbListedDevice>> list() override {
    std::lock_guard lock(mutex);
    ++lists;
    if (fail) return hal::Error(hal::ErrorCode::io, "usb", "libusb_init: fake failure");
    return devices;
  }
  drivers::UsbStrings descriptor_strings(const drivers::UsbListedDevice&) override {
    std::lock_guard lock(mutex);
    ++descriptor_reads;
    return strings;
  }

  void set(std::vector<drivers::UsbListedDevice> d) {
    std::lock_guard lock(mutex);
    devices = std::move(d);
  }

  std::mutex mutex;
  std::vector<drivers::UsbListedDevice> devices;
  drivers::UsbStrings strings;  // what opening a device would read
  bool fail = false;
  int lists = 0;
  int descriptor_reads = 0;
};

// The sysfs and /dev halves, under a fresh temp dir removed at the end.
class FakeUsbTree {
 public:
  FakeUsbTree() {
    root_ = std::filesystem::temp_directory_path() /
            ("touchline-usb-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++));
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(root_ / "sys/bus/usb/devices");
    std::filesystem::create_directories(root_ / "dev");
  }
  ~FakeUsbTree() {
    std::error_code ec;
    std::filesystem::remove_all(root_, ec);
  }
  FakeUsbTree(const FakeUsbTree&) = delete;
  FakeUsbTree& operator=(const FakeUsbTree&) = delete;

  drivers::UsbDiscoveryRoots roots() const { return {(root_ / "sys").string(), (root_ / "dev").string()}; }
  std::filesystem::path device_dir(const std::string& name) const { return root_ / "sys/bus/usb/devices" / name; }
  std::filesystem::path dev(const std::string& node) const { return root_ / "dev" / node; }

  // A device's sysfs directory with its strings (an empty one is left out).
  void add_device(const std::string& name, const std::string& serial, const std::string& manufacturer = "",
                  const std::string& product = "") {
    const auto dir = device_dir(name);
    std::filesystem::create_directories(dir);
    auto write = [&](const char* file, const std::string& value) {
      if (!value.empty()) std::ofstream(dir / file) << value << '\n';
    };
    write("serial", serial);
    write("manufacturer", manufacturer);
    write("product", product);
  }
  // A node under interface <name>:1.<interface>: "tty/ttyACM0", "ttyUSB0/tty/ttyUSB0",
  // "video4linux/video0", "0003:046D:C52B.0001/hidraw/hidraw0".
  void add_node(const std::string& name, int interface, const std::string& relative) {
    std::filesystem::create_directories(device_dir(name) / (name + ":1." + std::to_string(interface)) / relative);
  }
  void remove_device(const std::string& name) { std::filesystem::remove_all(device_dir(name)); }
  // /dev/<node> -> target.
  void link_dev(const std::string& node, const std::string& target) {
    std::error_code ec;
    std::filesystem::remove(dev(node), ec);
    std::filesystem::create_symlink(target, dev(node));
  }

 private:
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::filesystem::path root_;
};

inline drivers::UsbListedDevice listed(std::uint16_t vendor, std::uint16_t product, std::uint8_t bus,
                                       std::vector<std::uint8_t> ports) {
  return {vendor, product, bus, std::move(ports)};
}

}  // namespace touchline::testing
