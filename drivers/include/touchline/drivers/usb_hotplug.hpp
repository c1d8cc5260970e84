#pragma once
// Hot-plug: a thread of its own watches the USB devices and tells each usb: identity a
// device asked about when its device went away or came back. The notice is a generation
// counter and a present flag per identity, both atomics: the control loop reads them
// without a lock or an allocation, and a lost port's rate-limited reopen path uses them
// to skip looking while nothing changed and to look again as soon as something did.
//
// The thread rescans the device list (through UsbDiscovery) every poll interval, and at
// once when libusb reports a hot-plug event (where libusb_has_capability says it can).
// It always polls as well: libusb's events come from udev or the kernel's netlink, and a
// system without udevd (the kernel bench, minimal images) sends none.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "touchline/drivers/usb_discovery.hpp"

namespace touchline::drivers {

class UsbWatch {
 public:
  explicit UsbWatch(UsbName name) : name_(std::move(name)) {}
  // Bumped each time the set of matching devices (or their nodes) changes.
  std::uint64_t generation() const { return generation_.load(std::memory_order_acquire); }
  // A matching device was there at the last scan.
  bool present() const { return present_.load(std::memory_order_acquire); }
  const UsbName& name() const { return name_; }

 private:
  friend class UsbHotplugMonitor;
  UsbName name_;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<bool> present_{false};
  std::string signature_;  // the monitor's own: what the last scan found
};

class UsbHotplugMonitor {
 public:
  struct Options {
    std::chrono::milliseconds poll_interval{1000};
    bool use_libusb_events = true;  // also wake on libusb hot-plug events, where libusb has them
    bool start_on_watch = false;    // start the thread with the first watch() (the process's monitor)
  };

  // Uses `backend` for every list. The thread starts on start() (the process's monitor:
  // on the first watch()).
  UsbHotplugMonitor(std::unique_ptr<UsbBackend> backend, UsbDiscoveryRoots roots, Options options);
  UsbHotplugMonitor(std::unique_ptr<UsbBackend> backend, UsbDiscoveryRoots roots)
      : UsbHotplugMonitor(std::move(backend), std::move(roots), Options{}) {}
  ~UsbHotplugMonitor();
  UsbHotplugMonitor(const UsbHotplugMonitor&) = delete;
  UsbHotplugMonitor& operator=(const UsbHotplugMonitor&) = delete;

  // The process's monitor: libusb, /sys, /dev; its thread starts with the first watch().
  static UsbHotplugMonitor& system();

  // The watch of one identity (one per identity; set-up time: allocates, locks). Its
  // present flag is filled in by a scan before this returns.
  std::shared_ptr<const UsbWatch> watch(const UsbName& name);

  // Resolves a name now (a fresh device list): the reopen path, not the control loop.
  hal::Result<std::vector<std::string>> resolve(const UsbName& name, UsbNodeKind kind) const {
    return discovery_.resolve(name, kind);
  }
  const UsbDiscovery& discovery() const { return discovery_; }

  // One scan, now, on the caller's thread (the thread's loop; tests).
  void scan();
  std::uint64_t scans() const { return scans_.load(); }

  void start();  // no-op when running
  void stop();
  bool running() const { return thread_.joinable(); }
  bool listening_to_libusb() const { return listening_.load(); }
  // libusb hot-plug events received (each one wakes a scan).
  std::uint64_t libusb_events() const { return libusb_events_.load(); }

 private:
  void run();

  std::unique_ptr<UsbBackend> backend_;
  UsbDiscovery discovery_;
  Options options_;
  mutable std::mutex mutex_;  // guards watches_ and the scan itself
  std::vector<std::shared_ptr<UsbWatch>> watches_;
  std::atomic<std::uint64_t> scans_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> event_{false};  // a libusb event came: rescan now
  std::atomic<bool> listening_{false};
  std::atomic<std::uint64_t> libusb_events_{0};
  std::thread thread_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
};

}  // namespace touchline::drivers
