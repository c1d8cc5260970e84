// USB discovery, the serial backends and hot-plug against a real USB device: an ACM
// gadget (usb_acm_gadget.sh: 0403:6014, serial TL-GADGET-1) on dummy_hcd, inside the
// kernel bench's guest. The host side is /dev/ttyACM0 through cdc_acm; the test plays the
// device on the gadget side, /dev/ttyGS0. Writing "" to the gadget's UDC file unplugs it;
// writing the UDC's name back plugs it in again.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <thread>

#include "touchline/boards/dynamixel_line.hpp"
#include "touchline/drivers/dynamixel_pan_tilt.hpp"
#include "touchline/drivers/nmea_compass.hpp"
#include "touchline/drivers/serial_port.hpp"
#include "touchline/drivers/usb_discovery.hpp"
#include "touchline/drivers/usb_hotplug.hpp"
#include "touchline/dynamixel/bus.hpp"
#include "touchline/dynamixel/control_table.hpp"
#include "touchline/mocks/dxl_bus_emulator.hpp"
#include "touchline/mocks/dxl_pty_emulator.hpp"

namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
namespace drivers = touchline::drivers;
namespace hal = touchline::hal;
namespace dxl = touchline::dynamixel;
namespace mocks = touchline::mocks;

const char* kName = "usb:0403:6014:TL-GADGET-1";

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::string s;
  std::getline(in, s);
  return s;
}

// Unplug and replug, through configfs.
void set_udc(const std::string& value) {
  std::ofstream udc(slurp("/run/usb-gadget") + "/UDC");
  udc << value << '\n';
  udc.flush();
  ASSERT_TRUE(udc.good()) << "writing '" << value << "' to the gadget's UDC";
}
void unplug() { set_udc(""); }
void replug() { set_udc(slurp("/run/usb-udc")); }

bool wait_for(const std::function<bool()>& done, std::chrono::seconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return done();
}

// The gadget side, /dev/ttyGS0: a real tty, so raw mode (no echo, no CR/NL mapping).
class GadgetTty {
 public:
  GadgetTty() { open(); }
  ~GadgetTty() {
    if (fd_ >= 0) ::close(fd_);
  }
  void reopen_quietly() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = ::open("/dev/ttyGS0", O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    termios t{};
    if (fd_ >= 0 && ::tcgetattr(fd_, &t) == 0) {
      ::cfmakeraw(&t);
      ::tcsetattr(fd_, TCSANOW, &t);
    }
  }
  void open() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = ::open("/dev/ttyGS0", O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    ASSERT_GE(fd_, 0) << "open /dev/ttyGS0: " << std::strerror(errno);
    termios t{};
    ASSERT_EQ(::tcgetattr(fd_, &t), 0);
    ::cfmakeraw(&t);
    ASSERT_EQ(::tcsetattr(fd_, TCSANOW, &t), 0);
  }
  // Written while the host may be away: a failed write is not an error here, but the
  // tty is opened again after one (in case the unbind left this descriptor hung up).
  void write(const std::string& s) {
    if (::write(fd_, s.data(), s.size()) < 0 && errno != EAGAIN) {
      ++failed_writes;
      reopen_quietly();
    }
  }
  int failed_writes = 0;

 private:
  int fd_ = -1;
};

std::string nmea(const std::string& body) {
  unsigned sum = 0;
  for (char c : body) sum ^= static_cast<unsigned char>(c);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X\r\n", sum);
  return "$" + body + tail;
}

TEST(UsbGadget, LibusbListsItAndTheNameResolvesToTheAcmNode) {
  auto backend = drivers::make_libusb_backend();
  std::printf("libusb hot-plug capability: %s\n", backend->has_hotplug() ? "yes" : "no");
  auto listed = backend->list();
  ASSERT_TRUE(listed.ok()) << listed.error().message();
  const drivers::UsbListedDevice* gadget = nullptr;
  for (const auto& d : *listed) {
    std::printf("libusb: %04x:%04x bus %u, %zu port(s)\n", d.vendor, d.product, d.bus, d.ports.size());
    if (d.vendor == 0x0403 && d.product == 0x6014) gadget = &d;
  }
  ASSERT_NE(gadget, nullptr) << "libusb does not list 0403:6014";
  // The string descriptors through libusb itself (opens the device through usbfs).
  const auto strings = backend->descriptor_strings(*gadget);
  EXPECT_EQ(strings.serial, "TL-GADGET-1");
  EXPECT_EQ(strings.manufacturer, "touchline");
  EXPECT_EQ(strings.product, "ACM gadget");

  drivers::UsbDiscovery discovery(*backend);
  auto devices = discovery.devices();
  ASSERT_TRUE(devices.ok()) << devices.error().message();
  ASSERT_EQ(devices->size(), 1u);
  const auto& d = devices->front();
  EXPECT_EQ(d.id_text(), "0403:6014");
  EXPECT_EQ(d.serial, "TL-GADGET-1");
  EXPECT_EQ(d.manufacturer, "touchline");
  EXPECT_EQ(d.product_name, "ACM gadget");
  EXPECT_TRUE(std::filesystem::exists(d.sysfs_path + "/idVendor")) << d.sysfs_path;
  for (const char* name : {"usb:0403:6014", kName}) {
    auto nodes = discovery.resolve(*drivers::parse_usb_name(name), drivers::UsbNodeKind::serial);
    ASSERT_TRUE(nodes.ok()) << name << ": " << nodes.error().message();
    EXPECT_THAT(*nodes, ::testing::ElementsAre("/dev/ttyACM0")) << name;
  }
  auto wrong = discovery.resolve(*drivers::parse_usb_name("usb:0403:6014:OTHER"), drivers::UsbNodeKind::serial);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.error().code(), hal::ErrorCode::disconnected);
}

TEST(UsbGadget, TheNmeaCompassReadsThroughTheUsbNameAndSurvivesAnUnplug) {
  GadgetTty gadget;
  drivers::SerialOptions o;
  o.path = kName;
  o.baud = 4800;
  drivers::NmeaCompassConfig c;
  c.reopen_interval = 200ms;
  c.stale_after = 2s;
  drivers::NmeaCompass compass(
      "compass",
      [o]() -> hal::Result<std::unique_ptr<hal::ByteTransport>> {
        auto port = drivers::SerialPort::open(o);
        if (!port) return port.error();
        return std::unique_ptr<hal::ByteTransport>(std::move(*port));
      },
      c);
  ASSERT_TRUE(compass.configure().ok());
  ASSERT_TRUE(compass.start().ok());
  const std::string sentence = nmea("HCHDM,090.0,M");
  hal::Result<hal::CompassSample> got = hal::Error(hal::ErrorCode::timeout, "test", "not read yet");
  ASSERT_TRUE(wait_for(
      [&] {
        gadget.write(sentence);
        got = compass.read();
        return got.ok();
      },
      20s))
      << got.error().message();
  EXPECT_NEAR(got->heading_rad, -std::numbers::pi / 2, 1e-9) << "90 deg clockwise from north, field frame";
  const auto watch = drivers::UsbHotplugMonitor::system().watch(*drivers::parse_usb_name(kName));
  const auto generation = watch->generation();
  EXPECT_TRUE(watch->present());

  unplug();
  hal::Result<hal::CompassSample> lost = got;
  ASSERT_TRUE(wait_for(
      [&] {
        lost = compass.read();
        return !lost.ok() && lost.error().code() == hal::ErrorCode::disconnected;
      },
      20s));
  std::printf("unplugged: %.*s\n", static_cast<int>(lost.error().message().size()), lost.error().message().data());
  EXPECT_NE(compass.health().state, hal::HealthState::ok);
  ASSERT_TRUE(compass.health().last_error.has_value());
  EXPECT_EQ(compass.health().last_error->code(), hal::ErrorCode::disconnected);
  ASSERT_TRUE(wait_for([&] { return !watch->present(); }, 20s)) << "the hot-plug monitor saw it go";
  EXPECT_GT(watch->generation(), generation);

  replug();
  ASSERT_TRUE(wait_for([&] { return watch->present(); }, 20s)) << "the hot-plug monitor saw it come back";
  ASSERT_TRUE(wait_for(
      [&] {
        gadget.write(nmea("HCHDM,180.0,M"));
        got = compass.read();
        return got.ok();
      },
      30s))
      << got.error().message();
  EXPECT_NEAR(std::abs(got->heading_rad), std::numbers::pi, 1e-9);
  EXPECT_GE(compass.reopens(), 1u);
  {
    const auto backend = drivers::make_libusb_backend();
    drivers::UsbDiscovery discovery(*backend);
    auto node = discovery.resolve(*drivers::parse_usb_name(kName), drivers::UsbNodeKind::serial);
    ASSERT_TRUE(node.ok());
    std::printf("the compass reads again, from %s\n", node->front().c_str());
    // cdc_acm keeps a minor while it is open: the compass held ttyACM0 (lost, not yet
    // reopened, since the test did not read while it waited), so the device came back as
    // ttyACM1, and the usb: name followed it there.
    EXPECT_EQ(node->front(), "/dev/ttyACM1");
    auto& monitor = drivers::UsbHotplugMonitor::system();
    std::printf("hot-plug monitor: %s libusb events, %llu events, %llu scans\n",
                monitor.listening_to_libusb() ? "listening to" : "not listening to",
                static_cast<unsigned long long>(monitor.libusb_events()),
                static_cast<unsigned long long>(monitor.scans()));
  }
  std::printf("gadget-side writes that failed while unplugged: %d\n", gadget.failed_writes);
  // Good reads bring the health back to ok.
  for (int i = 0; i < 15; ++i) {
    gadget.write(nmea("HCHDM,180.0,M"));
    std::this_thread::sleep_for(30ms);
    (void)compass.read();
  }
  EXPECT_EQ(compass.health().state, hal::HealthState::ok);
  (void)compass.stop();
}

TEST(UsbGadget, TheDynamixelBusTalksToTheEmulatorThroughTheUsbSerialPath) {
  auto emulator = mocks::PtyEmulator::serve_tty(
      std::make_unique<mocks::DxlBusEmulator>(dxl::Protocol::v1,
                                              std::vector<mocks::EmulatedServo>{{"AX-12A", 1}, {"AX-12A", 2}}, 1'000'000),
      "/dev/ttyGS0");
  ASSERT_TRUE(emulator.ok()) << emulator.error().message();
  touchline::boards::DynamixelLine line{"usb:0403:6014", 1'000'000, dxl::Protocol::v1, nullptr, nullptr, {}};
  auto port = touchline::boards::open_dynamixel_line(line);
  ASSERT_TRUE(port.ok()) << port.error().message();
  // The node the name resolves to now: after the compass test's unplug the gadget came
  // back as ttyACM1 if the compass still held ttyACM0 open when it reappeared.
  const auto backend = drivers::make_libusb_backend();
  drivers::UsbDiscovery discovery(*backend);
  auto now = discovery.resolve(*drivers::parse_usb_name("usb:0403:6014"), drivers::UsbNodeKind::serial);
  ASSERT_TRUE(now.ok()) << now.error().message();
  EXPECT_EQ((*port)->describe(), now->front());
  std::printf("usb:0403:6014 is %s now\n", now->front().c_str());
  dxl::BusOptions options;
  options.protocol = dxl::Protocol::v1;
  options.latency_allowance = 200ms;  // emulated USB under QEMU: behaviour, not speed
  dxl::DynamixelBus bus(**port, options);
  auto ping = bus.ping(1);
  ASSERT_TRUE(ping.ok()) << ping.error().message();
  EXPECT_EQ(ping->model_number, 12) << "an AX-12A";
  const auto* model = dxl::find_model("AX-12A", dxl::Protocol::v1);
  ASSERT_NE(model, nullptr);
  const auto* goal = model->item("goal_position");
  ASSERT_TRUE(bus.write_item(2, *goal, 600).ok());
  auto back = bus.read_item(2, *goal);
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(*back, 600);
  EXPECT_EQ((*emulator)->bus().read_item(2, "goal_position"), 600) << "the write reached the emulated servo";
}

TEST(UsbGadget, ThePanTiltHeadReopensItsUsbLineAfterAnUnplug) {
  auto emulator = mocks::PtyEmulator::serve_tty(
      std::make_unique<mocks::DxlBusEmulator>(dxl::Protocol::v1,
                                              std::vector<mocks::EmulatedServo>{{"AX-12A", 1}, {"AX-12A", 2}}, 1'000'000),
      "/dev/ttyGS0");
  ASSERT_TRUE(emulator.ok()) << emulator.error().message();
  drivers::DynamixelPanTiltConfig c;
  c.protocol = dxl::Protocol::v1;
  c.model = dxl::find_model("AX-12A", dxl::Protocol::v1);
  const double middle = 150.0 * std::numbers::pi / 180.0;
  c.pan = {1, middle, 1};
  c.tilt = {2, middle, 1};
  c.limits = {-1.0, 1.0, -0.5, 0.5, 3.0};
  c.latency_allowance = 200ms;
  c.reopen_interval = 200ms;
  touchline::boards::DynamixelLine line{kName, 1'000'000, dxl::Protocol::v1, nullptr, nullptr, {}};
  drivers::DynamixelPanTilt head("pan_tilt", [line] { return touchline::boards::open_dynamixel_line(line); }, c);
  auto configured = head.configure();
  ASSERT_TRUE(configured.ok()) << configured.error().message();
  ASSERT_TRUE(head.start().ok());
  ASSERT_TRUE(head.command({0.2, 0.1, 1.0}).ok());
  auto state = head.read_state(1s);
  ASSERT_TRUE(state.ok()) << state.error().message();

  unplug();
  hal::Result<void> lost = hal::ok();
  ASSERT_TRUE(wait_for(
      [&] {
        lost = head.command({0.2, 0.1, 1.0});
        if (lost.ok()) {
          auto s = head.read_state(1s);
          if (!s) lost = s.error();
        }
        return !lost.ok() && lost.error().code() == hal::ErrorCode::disconnected;
      },
      20s));
  std::printf("unplugged: %.*s\n", static_cast<int>(lost.error().message().size()), lost.error().message().data());
  EXPECT_NE(head.health().state, hal::HealthState::ok);

  replug();
  hal::Result<void> again = lost;
  ASSERT_TRUE(wait_for(
      [&] {
        again = head.command({-0.3, 0.0, 1.0});
        return again.ok();
      },
      30s))
      << again.error().message();
  EXPECT_EQ(head.reopens(), 1u);
  auto after = head.read_state(1s);
  ASSERT_TRUE(after.ok()) << after.error().message();
  EXPECT_NEAR(after->commanded_pan_rad, -0.3, 1e-9);
  EXPECT_EQ((*emulator)->bus().read_item(1, "torque_enable"), 1) << "torque on again after the reopen";
  (void)head.stop();
}

// `touchline devices`, as a user runs it on the robot.
TEST(UsbGadget, TouchlineDevicesListsTheGadgetAndChecksABoard) {
  auto run = [](const std::string& args) {
    const std::string command = "/usr/bin/touchline " + args + " >/tmp/devices.out 2>&1";
    const int raw = std::system(command.c_str());
    std::ifstream in("/tmp/devices.out");
    std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::printf("$ touchline %s\n%s", args.c_str(), out.c_str());
    return std::pair(WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out);
  };
  auto [status, out] = run("devices");
  EXPECT_EQ(status, 0);
  EXPECT_THAT(out, HasSubstr("1 USB device connected:"));
  EXPECT_THAT(out, HasSubstr("0403:6014"));
  EXPECT_THAT(out, HasSubstr("serial TL-GADGET-1"));
  EXPECT_THAT(out, HasSubstr("touchline / ACM gadget"));
  EXPECT_THAT(out, HasSubstr("/sys/bus/usb/devices/"));
  EXPECT_THAT(out, HasSubstr("/dev/ttyACM0"));

  // The sim board with its compass on the gadget and its head on a missing adapter.
  std::ifstream sim("/kbench/boards/sim.toml");
  std::string text((std::istreambuf_iterator<char>(sim)), std::istreambuf_iterator<char>());
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("[devices.compass]\nbackend = \"sim\"\n",
          "[devices.compass]\nbackend = \"nmea\"\nport = \"usb:0403:6014:TL-GADGET-1\"\n[devices.compass.sim]\n");
  replace("[devices.pan_tilt]\nbackend = \"sim\"\n",
          "[devices.pan_tilt]\nbackend = \"dynamixel\"\nport = \"usb:0403:6001\"\n");
  std::ofstream("/kbench/boards/usb.toml") << text;
  auto [board_status, board_out] = run("devices --board /kbench/boards/usb.toml");
  EXPECT_EQ(board_status, 1) << "one entry is not satisfied";
  EXPECT_THAT(board_out, HasSubstr("satisfies [devices.compass] port = \"usb:0403:6014:TL-GADGET-1\""));
  EXPECT_THAT(board_out, HasSubstr("[devices.compass] port = \"usb:0403:6014:TL-GADGET-1\": ok: /dev/ttyACM0"));
  EXPECT_THAT(board_out, HasSubstr("[devices.pan_tilt] port = \"usb:0403:6001\": NOT SATISFIED: no connected USB "
                                   "device is usb:0403:6001"));
}

}  // namespace
