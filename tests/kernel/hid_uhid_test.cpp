// The HID compass backend against the real kernel: virtual HID compasses made with
// /dev/uhid (modules uhid and hid_generic), found and read through hidapi's hidraw backend,
// in the kernel bench's guest. Runs only there; on the host there is no uhid.
//
// Two devices, one per layout:
//   16c0:05df serial TL-UHID-1   touchline's vendor report (report id 0x54)
//   1d6b:0105 serial HS-UHID-1   a HID sensor Compass 3D (Compensated Magnetic North)

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/input.h>
#include <linux/uhid.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <dirent.h>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "hid_compass_reports.hpp"
#include "touchline/drivers/hid_compass.hpp"
#include "touchline/drivers/hid_device.hpp"
#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/hal/geometry.hpp"

namespace drivers = touchline::drivers;
namespace hid = touchline::drivers::hid;
namespace hal = touchline::hal;
using namespace std::chrono_literals;
using ::testing::HasSubstr;
using Bytes = std::vector<std::uint8_t>;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// One virtual HID device on /dev/uhid. A thread answers the kernel's events (start, open,
// close; GET_REPORT is refused) so that its queue never fills.
class UhidDevice {
 public:
  UhidDevice(std::uint16_t vendor, std::uint16_t product, const char* name, const char* serial, Bytes descriptor)
      : vendor_(vendor), product_(product), name_(name), serial_(serial), descriptor_(std::move(descriptor)) {
    fd_ = ::open("/dev/uhid", O_RDWR | O_CLOEXEC | O_NONBLOCK);
    if (fd_ < 0) throw std::runtime_error(std::string("/dev/uhid: ") + std::strerror(errno));
    create();
    events_ = std::thread([this] { answer_events(); });
  }
  ~UhidDevice() {
    stop_ = true;
    events_.join();
    destroy();
    ::close(fd_);
  }
  UhidDevice(const UhidDevice&) = delete;
  UhidDevice& operator=(const UhidDevice&) = delete;

  void create() {
    uhid_event ev{};
    ev.type = UHID_CREATE2;
    std::snprintf(reinterpret_cast<char*>(ev.u.create2.name), sizeof ev.u.create2.name, "%s", name_);
    std::snprintf(reinterpret_cast<char*>(ev.u.create2.phys), sizeof ev.u.create2.phys, "kbench/uhid");
    std::snprintf(reinterpret_cast<char*>(ev.u.create2.uniq), sizeof ev.u.create2.uniq, "%s", serial_);
    ev.u.create2.rd_size = static_cast<std::uint16_t>(descriptor_.size());
    ev.u.create2.bus = BUS_USB;
    ev.u.create2.vendor = vendor_;
    ev.u.create2.product = product_;
    std::memcpy(ev.u.create2.rd_data, descriptor_.data(), descriptor_.size());
    write_event(ev);
    created_ = true;
  }
  void destroy() {
    if (!created_) return;
    uhid_event ev{};
    ev.type = UHID_DESTROY;
    write_event(ev);
    created_ = false;
  }
  void send(const Bytes& report) {
    uhid_event ev{};
    ev.type = UHID_INPUT2;
    ev.u.input2.size = static_cast<std::uint16_t>(report.size());
    std::memcpy(ev.u.input2.data, report.data(), report.size());
    write_event(ev);
  }
  // The hidraw node the kernel made for it, found in sysfs by HID_UNIQ; empty if none yet.
  std::string hidraw_node() const {
    std::string found;
    DIR* dir = ::opendir("/sys/class/hidraw");
    if (dir == nullptr) return found;
    while (const dirent* e = ::readdir(dir)) {
      if (std::strncmp(e->d_name, "hidraw", 6) != 0) continue;
      const std::string uevent = std::string("/sys/class/hidraw/") + e->d_name + "/device/uevent";
      FILE* f = std::fopen(uevent.c_str(), "r");
      if (f == nullptr) continue;
      char line[256];
      while (std::fgets(line, sizeof line, f) != nullptr) {
        if (std::string(line) == std::string("HID_UNIQ=") + serial_ + "\n") found = std::string("/dev/") + e->d_name;
      }
      std::fclose(f);
    }
    ::closedir(dir);
    return found;
  }
  std::string wait_for_node() const {
    for (int i = 0; i < 100; ++i) {
      auto node = hidraw_node();
      if (!node.empty() && ::access(node.c_str(), R_OK) == 0) return node;
      std::this_thread::sleep_for(50ms);
    }
    return {};
  }
  int opens() const { return opens_; }

 private:
  void write_event(const uhid_event& ev) {
    if (::write(fd_, &ev, sizeof ev) != static_cast<ssize_t>(sizeof ev)) {
      ADD_FAILURE() << "write /dev/uhid (event " << ev.type << "): " << std::strerror(errno);
    }
  }
  void answer_events() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      uhid_event ev{};
      if (::read(fd_, &ev, sizeof ev) <= 0) continue;
      if (ev.type == UHID_OPEN) ++opens_;
      if (ev.type == UHID_GET_REPORT) {
        uhid_event reply{};
        reply.type = UHID_GET_REPORT_REPLY;
        reply.u.get_report_reply.id = ev.u.get_report.id;
        reply.u.get_report_reply.err = EIO;
        write_event(reply);
      }
    }
  }

  std::uint16_t vendor_, product_;
  const char* name_;
  const char* serial_;
  Bytes descriptor_;
  int fd_ = -1;
  bool created_ = false;
  std::atomic<bool> stop_{false};
  std::atomic<int> opens_{0};
  std::thread events_;
};

// Reads until the compass has accepted `count` reports in all, or 5 s pass.
hal::Result<hal::CompassSample> read_until_accepted(drivers::HidCompass& compass, std::uint64_t count) {
  hal::Result<hal::CompassSample> last = compass.read();
  for (int i = 0; i < 500 && compass.accepted() < count; ++i) {
    std::this_thread::sleep_for(10ms);
    last = compass.read();
  }
  return last;
}

std::uint64_t rejected_after(drivers::HidCompass& compass, std::uint64_t count) {
  for (int i = 0; i < 500 && compass.rejected().errors() < count; ++i) {
    std::this_thread::sleep_for(10ms);
    (void)compass.read();
  }
  return compass.rejected().errors();
}

drivers::HidCompassConfig config_for(const char* device, drivers::HidCompassLayout layout) {
  std::string problem;
  drivers::HidCompassConfig c;
  c.device = *drivers::parse_hid_selector(device, &problem);
  c.layout = layout;
  c.north_offset_rad = 90.0 * kDeg;
  c.declination_rad = 2.5 * kDeg;
  c.hard_iron_offset_rad = 1.5 * kDeg;
  c.stale_after = 10s;  // emulated time: staleness is the unit tests' business
  c.reopen_interval = 200ms;
  return c;
}

// 238.50 + 2.5 - 1.5 = 239.5 clockwise from true north; field 90 - 239.5 = -149.5 degrees.
constexpr double kExpectedField = -149.5 * kDeg;

}  // namespace

TEST(Uhid, AVirtualDeviceAppearsAsHidrawAndItsReportComesBackRaw) {
  UhidDevice dev(0x16c0, 0x05df, "touchline uhid compass", "TL-UHID-1", touchline::testing::touchline_descriptor());
  const std::string node = dev.wait_for_node();
  ASSERT_FALSE(node.empty()) << "no /dev/hidrawN for the uhid device";
  const int fd = ::open(node.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(fd, 0) << node << ": " << std::strerror(errno);
  const Bytes report = touchline::testing::touchline_report(1, touchline::testing::kHeadingValidHigh, 23850);
  dev.send(report);
  pollfd p{fd, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 5000), 1);
  std::uint8_t buffer[64];
  const ssize_t n = ::read(fd, buffer, sizeof buffer);
  ::close(fd);
  ASSERT_EQ(n, static_cast<ssize_t>(report.size()));
  EXPECT_EQ(Bytes(buffer, buffer + n), report);
}

TEST(Uhid, HidapiEnumeratesWithoutUdevd) {
  UhidDevice a(0x16c0, 0x05df, "touchline uhid compass", "TL-UHID-1", touchline::testing::touchline_descriptor());
  UhidDevice b(0x1d6b, 0x0105, "sensor uhid compass", "HS-UHID-1", touchline::testing::sensor_compass_descriptor());
  ASSERT_FALSE(a.wait_for_node().empty());
  ASSERT_FALSE(b.wait_for_node().empty());
  auto devices = drivers::system_hid().enumerate();
  ASSERT_TRUE(devices.ok()) << devices.error().message();
  bool saw_a = false, saw_b = false;
  for (const auto& d : *devices) {
    std::printf("hidapi lists: %s [manufacturer '%s', product '%s', serial '%s']\n", drivers::describe(d).c_str(),
                d.manufacturer.c_str(), d.product.c_str(), d.serial.c_str());
    if (d.vendor_id == 0x16c0 && d.product_id == 0x05df) {
      saw_a = true;
      EXPECT_EQ(d.serial, "TL-UHID-1");
      EXPECT_EQ(d.path, a.hidraw_node());
    }
    if (d.vendor_id == 0x1d6b && d.product_id == 0x0105) {
      saw_b = true;
      EXPECT_EQ(d.serial, "HS-UHID-1");
    }
  }
  EXPECT_TRUE(saw_a);
  EXPECT_TRUE(saw_b);
  // By path too: the backend takes the node it is given.
  drivers::MonotonicClock clock;
  std::string problem;
  drivers::HidCompassConfig by_path;
  by_path.device = *drivers::parse_hid_selector(a.hidraw_node(), &problem);
  drivers::HidCompass compass("compass", drivers::system_hid(), clock, by_path);
  const auto configured = compass.configure();
  ASSERT_TRUE(configured.ok()) << configured.error().message();
  EXPECT_EQ(compass.path(), a.hidraw_node());
  // By a symlink to the node, as a udev rule would make (there is no udev here: by hand).
  ::unlink("/tmp/compass");
  ASSERT_EQ(::symlink(a.hidraw_node().c_str(), "/tmp/compass"), 0);
  drivers::HidCompassConfig by_link = by_path;
  by_link.device = *drivers::parse_hid_selector("/tmp/compass", &problem);
  drivers::HidCompass linked("compass", drivers::system_hid(), clock, by_link);
  const auto configured_link = linked.configure();
  ASSERT_TRUE(configured_link.ok()) << configured_link.error().message();
  EXPECT_EQ(linked.path(), a.hidraw_node());
  // And a device that is not there is named, with what is.
  drivers::HidCompassConfig absent = by_path;
  absent.device = *drivers::parse_hid_selector("hid:16c0:0001", &problem);
  drivers::HidCompass missing("compass", drivers::system_hid(), clock, absent);
  const auto refused = missing.configure();
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(std::string(refused.error().message()), HasSubstr("no HID device 16c0:0001; present: "));
  // Both, by ids and node: in full they would not fit in an Error's 159 characters.
  EXPECT_THAT(std::string(refused.error().message()), HasSubstr("16c0:05df (" + a.hidraw_node() + ")"));
  EXPECT_THAT(std::string(refused.error().message()), HasSubstr("1d6b:0105 (" + b.hidraw_node() + ")"));
  std::printf("absent: %s\n", std::string(refused.error().message()).c_str());
  // The descriptor the kernel has, as sysfs gives it, is the one uhid was given.
  auto descriptor = drivers::system_hid().report_descriptor(b.hidraw_node());
  ASSERT_TRUE(descriptor.ok()) << descriptor.error().message();
  EXPECT_EQ(*descriptor, touchline::testing::sensor_compass_descriptor());
}

TEST(Uhid, TheTouchlineLayoutByIdsAndSerialThroughHidapi) {
  UhidDevice dev(0x16c0, 0x05df, "touchline uhid compass", "TL-UHID-1", touchline::testing::touchline_descriptor());
  UhidDevice other(0x16c0, 0x05df, "touchline uhid compass", "TL-UHID-2", touchline::testing::touchline_descriptor());
  ASSERT_FALSE(dev.wait_for_node().empty());
  ASSERT_FALSE(other.wait_for_node().empty());
  drivers::MonotonicClock clock;
  drivers::HidCompass compass("compass", drivers::system_hid(), clock,
                              config_for("hid:16c0:05df:TL-UHID-1", drivers::HidCompassLayout::touchline));
  const auto configured = compass.configure();
  ASSERT_TRUE(configured.ok()) << configured.error().message();
  EXPECT_EQ(compass.path(), dev.hidraw_node());
  ASSERT_TRUE(compass.start().ok());

  dev.send(touchline::testing::touchline_report(1, touchline::testing::kHeadingValidHigh, 23850));
  other.send(touchline::testing::touchline_report(1, touchline::testing::kHeadingValidHigh, 4500));  // not ours
  const auto s = read_until_accepted(compass, 1);
  ASSERT_TRUE(s.ok()) << s.error().message();
  EXPECT_NEAR(s->heading_rad, kExpectedField, 1e-9);
  EXPECT_EQ(compass.accepted(), 1u);

  // A report shorter than the descriptor says never reaches hidraw: 6.1's hid-core drops
  // it ("Event data for report 84 was too short"). A longer one does, and the decoder
  // rejects it; so does a heading out of range. The old heading stays.
  dev.send(Bytes{0x54, 0x02, 0x83, 0x10});
  auto longer = touchline::testing::touchline_report(3, touchline::testing::kHeadingValidHigh, 100);
  longer.push_back(0x00);
  dev.send(longer);
  dev.send(touchline::testing::touchline_report(4, touchline::testing::kHeadingValidHigh, 36000));
  EXPECT_EQ(rejected_after(compass, 2), 2u);
  EXPECT_EQ(compass.rejected()[hid::RejectReason::wrong_length], 1u);
  EXPECT_EQ(compass.rejected()[hid::RejectReason::out_of_range], 1u);
  const auto kept = compass.read();
  ASSERT_TRUE(kept.ok());
  EXPECT_NEAR(kept->heading_rad, kExpectedField, 1e-9);
  // A good report again: it wins.
  dev.send(touchline::testing::touchline_report(4, touchline::testing::kHeadingValidHigh, 9000));
  const auto next = read_until_accepted(compass, 2);
  ASSERT_TRUE(next.ok());
  EXPECT_NEAR(next->heading_rad, hal::wrap_angle((90.0 - 91.0) * kDeg), 1e-9);
}

TEST(Uhid, TheHidSensorLayoutFromTheKernelsDescriptorAndTheReplug) {
  UhidDevice dev(0x1d6b, 0x0105, "sensor uhid compass", "HS-UHID-1", touchline::testing::sensor_compass_descriptor());
  ASSERT_FALSE(dev.wait_for_node().empty());
  drivers::MonotonicClock clock;
  drivers::HidCompass compass("compass", drivers::system_hid(), clock,
                              config_for("hid:1d6b:0105", drivers::HidCompassLayout::hid_sensor));
  const auto configured = compass.configure();
  ASSERT_TRUE(configured.ok()) << configured.error().message();
  ASSERT_TRUE(compass.sensor_layout());
  EXPECT_EQ(compass.sensor_layout()->heading.usage, hid::usage::kCompensatedMagneticNorth);
  EXPECT_EQ(compass.sensor_layout()->heading_report_bytes, 10u);
  ASSERT_TRUE(compass.start().ok());

  dev.send(touchline::testing::sensor_compass_report(23850, 120, -40, 300));
  const auto s = read_until_accepted(compass, 1);
  ASSERT_TRUE(s.ok()) << s.error().message();
  EXPECT_NEAR(s->heading_rad, kExpectedField, 1e-9);
  dev.send(touchline::testing::sensor_compass_report(36500));  // beyond the logical maximum
  EXPECT_EQ(rejected_after(compass, 1), 1u);
  EXPECT_EQ(compass.rejected()[hid::RejectReason::out_of_range], 1u);

  // Unplugged: hidraw's poll says so, and hidapi's read fails.
  const std::string before = compass.path();
  dev.destroy();
  hal::Result<hal::CompassSample> lost = compass.read();
  for (int i = 0; i < 500 && lost.ok(); ++i) {
    std::this_thread::sleep_for(10ms);
    lost = compass.read();
  }
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code(), hal::ErrorCode::disconnected);
  EXPECT_THAT(std::string(lost.error().message()), HasSubstr("HID device 1d6b:0105 (" + before + ") disconnected"));
  EXPECT_EQ(compass.health().state, hal::HealthState::failed);
  std::printf("on the unplug: %s\n", std::string(lost.error().message()).c_str());

  // While it is away, the reopen says it is not there (and what is).
  std::this_thread::sleep_for(250ms);
  const auto absent = compass.read();
  ASSERT_FALSE(absent.ok());
  EXPECT_THAT(std::string(absent.error().message()), HasSubstr("no HID device 1d6b:0105"));

  // Plugged in again: found again, the descriptor parsed again, headings again.
  dev.create();
  ASSERT_FALSE(dev.wait_for_node().empty());
  hal::Result<hal::CompassSample> back = compass.read();
  for (int i = 0; i < 500 && compass.reopens() == 0; ++i) {
    std::this_thread::sleep_for(10ms);
    back = compass.read();
  }
  ASSERT_EQ(compass.reopens(), 1u) << back.error().message();
  dev.send(touchline::testing::sensor_compass_report(9000));
  const auto again = read_until_accepted(compass, 2);
  ASSERT_TRUE(again.ok()) << again.error().message();
  EXPECT_NEAR(again->heading_rad, hal::wrap_angle((90.0 - 91.0) * kDeg), 1e-9);
  EXPECT_EQ(compass.path(), dev.hidraw_node());
  for (int i = 0; i < 20; ++i) (void)compass.read();
  EXPECT_EQ(compass.health().state, hal::HealthState::ok);
}
