#include "touchline/drivers/usb_hotplug.hpp"

#include <libusb.h>

#include <algorithm>

namespace touchline::drivers {

namespace {

// What a scan found for one identity: the matching devices and their nodes. Any change
// (gone, back, back on another port or under another node number) is a new generation.
std::string signature_of(const std::vector<UsbDevice>& devices, const UsbName& name) {
  std::string s;
  for (const auto& d : devices) {
    if (!d.matches(name)) continue;
    s += d.sysfs_name + "=" + d.serial;
    for (const auto& n : d.nodes) s += "," + n.path;
    s += ";";
  }
  return s;
}

struct EventSink {
  std::atomic<bool>* wake;
  std::atomic<std::uint64_t>* count;
};

int on_libusb_event(libusb_context*, libusb_device*, libusb_hotplug_event, void* sink) {
  auto* s = static_cast<EventSink*>(sink);
  s->count->fetch_add(1);
  s->wake->store(true);
  return 0;  // stay registered
}

}  // namespace

UsbHotplugMonitor::UsbHotplugMonitor(std::unique_ptr<UsbBackend> backend, UsbDiscoveryRoots roots, Options options)
    : backend_(std::move(backend)), discovery_(*backend_, std::move(roots)), options_(options) {}

UsbHotplugMonitor::~UsbHotplugMonitor() { stop(); }

UsbHotplugMonitor& UsbHotplugMonitor::system() {
  static UsbHotplugMonitor monitor(make_libusb_backend(), UsbDiscoveryRoots{}, Options{.start_on_watch = true});
  return monitor;
}

std::shared_ptr<const UsbWatch> UsbHotplugMonitor::watch(const UsbName& name) {
  std::shared_ptr<UsbWatch> w;
  {
    std::lock_guard lock(mutex_);
    for (const auto& existing : watches_) {
      if (existing->name_.text() == name.text()) return existing;
    }
    w = std::make_shared<UsbWatch>(name);
    watches_.push_back(w);
  }
  scan();
  if (options_.start_on_watch) start();
  return w;
}

void UsbHotplugMonitor::scan() {
  std::lock_guard lock(mutex_);
  ++scans_;
  if (watches_.empty()) return;
  auto devices = discovery_.devices();
  if (!devices) return;  // libusb failed this once: keep what is known
  for (auto& w : watches_) {
    std::string now = signature_of(*devices, w->name_);
    if (now == w->signature_) continue;
    w->signature_ = std::move(now);
    w->present_.store(!w->signature_.empty(), std::memory_order_release);
    w->generation_.fetch_add(1, std::memory_order_acq_rel);
  }
}

void UsbHotplugMonitor::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void UsbHotplugMonitor::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(wake_mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void UsbHotplugMonitor::run() {
  libusb_context* ctx = nullptr;
  libusb_hotplug_callback_handle handle{};
  EventSink sink{&event_, &libusb_events_};
  if (options_.use_libusb_events && backend_->has_hotplug() && libusb_init(&ctx) == 0) {
    const int events = LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED | LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT;
    listening_ = libusb_hotplug_register_callback(ctx, events, LIBUSB_HOTPLUG_NO_FLAGS, LIBUSB_HOTPLUG_MATCH_ANY,
                                                  LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY,
                                                  on_libusb_event, &sink, &handle) == LIBUSB_SUCCESS;
  }
  auto next_poll = std::chrono::steady_clock::now() + options_.poll_interval;
  while (!stop_) {
    if (listening_) {
      // Short slices, so that stop() is not kept waiting by a quiet bus.
      timeval slice{0, 200'000};
      libusb_handle_events_timeout_completed(ctx, &slice, nullptr);
    } else {
      std::unique_lock lock(wake_mutex_);
      wake_.wait_until(lock, next_poll, [this] { return stop_.load(); });
    }
    if (stop_) break;
    const auto now = std::chrono::steady_clock::now();
    if (event_.exchange(false) || now >= next_poll) {
      scan();
      next_poll = now + options_.poll_interval;
    }
  }
  if (listening_) libusb_hotplug_deregister_callback(ctx, handle);
  if (ctx != nullptr) libusb_exit(ctx);
  listening_ = false;
}

}  // namespace touchline::drivers
