// usb: names, discovery and hot-plug, on a fake device list and a fake sysfs tree; and a
// serial port named by usb: identity over a pseudo-terminal, through unplug and replug.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "fake_usb.hpp"
#include "heap_counter.hpp"
#include "pty.hpp"
#include "touchline/drivers/serial_port.hpp"
#include "touchline/drivers/usb_discovery.hpp"
#include "touchline/drivers/usb_hotplug.hpp"

namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using touchline::testing::FakeUsbBackend;
using touchline::testing::FakeUsbTree;
using touchline::testing::listed;
namespace drivers = touchline::drivers;
namespace hal = touchline::hal;

std::string message(const hal::Error& e) { return std::string(e.message()); }

TEST(UsbName, ParsesVendorProductAndSerial) {
  auto n = drivers::parse_usb_name("usb:0403:6014");
  ASSERT_TRUE(n.ok()) << n.error().message();
  EXPECT_EQ(n->vendor, 0x0403);
  EXPECT_EQ(n->product, 0x6014);
  EXPECT_EQ(n->serial, "");
  auto s = drivers::parse_usb_name("usb:046D:C52b:A50285BI");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->vendor, 0x046d);
  EXPECT_EQ(s->product, 0xc52b);
  EXPECT_EQ(s->serial, "A50285BI");
  EXPECT_EQ(s->text(), "usb:046d:c52b:A50285BI");
}

TEST(UsbName, SaysWhichPartIsWrong) {
  struct Case {
    const char* name;
    const char* says;
  } cases[] = {
      {"usb:", "the vendor id '' is not 4 hex digits"},
      {"usb:403:6014", "the vendor id '403' is not 4 hex digits"},
      {"usb:04g3:6014", "the vendor id '04g3' is not 4 hex digits"},
      {"usb:0403", "no product id after the vendor id"},
      {"usb:0403:", "the product id '' is not 4 hex digits"},
      {"usb:0403:60145", "the product id '60145' is not 4 hex digits"},
      {"usb:0403:6014:", "empty serial after the product id"},
      {"usb:0403:6014:A B", "the serial has a space"},
      {"/dev/ttyUSB0", "not a USB name"},
  };
  for (const auto& c : cases) {
    auto n = drivers::parse_usb_name(c.name);
    ASSERT_FALSE(n.ok()) << c.name;
    EXPECT_EQ(n.error().code(), hal::ErrorCode::invalid_argument);
    EXPECT_THAT(message(n.error()), HasSubstr(c.says)) << c.name;
    EXPECT_THAT(message(n.error()), HasSubstr(c.name)) << "the message names what was given";
  }
  EXPECT_TRUE(drivers::is_usb_name("usb:zz"));
  EXPECT_FALSE(drivers::is_usb_name("/dev/usb"));
}

// An FTDI cable (usb-serial), an ACM gadget, a webcam with two nodes, a HID compass.
struct Bench {
  Bench() {
    tree.add_device("1-1", "A50285BI", "FTDI", "FT232R USB UART");
    tree.add_node("1-1", 0, "ttyUSB0/tty/ttyUSB0");
    tree.add_device("1-2.3", "0123", "touchline", "ACM gadget");
    tree.add_node("1-2.3", 0, "tty/ttyACM0");
    tree.add_node("1-2.3", 1, "");  // the data interface: no node
    tree.add_device("2-1", "", "Logitech", "C270");
    tree.add_node("2-1", 0, "video4linux/video11");
    tree.add_node("2-1", 0, "video4linux/video2");
    tree.add_device("1-4", "HC1", "", "HID compass");
    tree.add_node("1-4", 0, "0003:16C0:05DF.0001/hidraw/hidraw0");
    backend.devices = {listed(0x1d6b, 0x0002, 1, {}),  // a root hub: left out
                       listed(0x0403, 0x6001, 1, {1}), listed(0x0403, 0x6014, 1, {2, 3}),
                       listed(0x046d, 0x0825, 2, {1}), listed(0x16c0, 0x05df, 1, {4})};
  }
  FakeUsbTree tree;
  FakeUsbBackend backend;
};

TEST(UsbDiscovery, ListsDevicesWithStringsAndNodesFromSysfs) {
  Bench b;
  drivers::UsbDiscovery discovery(b.backend, b.tree.roots());
  auto devices = discovery.devices();
  ASSERT_TRUE(devices.ok()) << devices.error().message();
  ASSERT_EQ(devices->size(), 4u);
  const auto dev = b.tree.roots().dev;
  const auto& ftdi = (*devices)[0];
  EXPECT_EQ(ftdi.sysfs_name, "1-1");
  EXPECT_EQ(ftdi.id_text(), "0403:6001");
  EXPECT_EQ(ftdi.serial, "A50285BI");
  EXPECT_EQ(ftdi.manufacturer, "FTDI");
  EXPECT_EQ(ftdi.product_name, "FT232R USB UART");
  ASSERT_EQ(ftdi.nodes.size(), 1u);
  EXPECT_EQ(ftdi.nodes[0].kind, drivers::UsbNodeKind::serial);
  EXPECT_EQ(ftdi.nodes[0].path, dev + "/ttyUSB0");
  const auto& acm = (*devices)[1];
  EXPECT_EQ(acm.sysfs_name, "1-2.3");
  ASSERT_EQ(acm.nodes.size(), 1u);
  EXPECT_EQ(acm.nodes[0].path, dev + "/ttyACM0");
  const auto& hid = (*devices)[2];
  ASSERT_EQ(hid.nodes.size(), 1u);
  EXPECT_EQ(hid.nodes[0].kind, drivers::UsbNodeKind::hidraw);
  EXPECT_EQ(hid.nodes[0].path, dev + "/hidraw0");
  const auto& cam = (*devices)[3];
  ASSERT_EQ(cam.nodes.size(), 2u);
  EXPECT_EQ(cam.nodes[0].path, dev + "/video2");  // by number, not by text
  EXPECT_EQ(cam.nodes[1].path, dev + "/video11");
  EXPECT_EQ(b.backend.descriptor_reads, 0) << "sysfs had the strings: no device was opened";
}

TEST(UsbDiscovery, FallsBackToDescriptorsOnlyWhereSysfsHasNoStrings) {
  FakeUsbTree tree;
  FakeUsbBackend backend;
  tree.add_device("3-1", "");  // a directory, no strings
  backend.devices = {listed(0x0403, 0x6014, 3, {1})};
  backend.strings = {"FROMDESC", "Maker", "Thing"};
  drivers::UsbDiscovery discovery(backend, tree.roots());
  auto devices = discovery.devices();
  ASSERT_TRUE(devices.ok());
  ASSERT_EQ(devices->size(), 1u);
  EXPECT_EQ((*devices)[0].serial, "FROMDESC");
  EXPECT_EQ((*devices)[0].product_name, "Thing");
  EXPECT_EQ(backend.descriptor_reads, 1);
}

TEST(UsbDiscovery, ResolvesANameToItsNode) {
  Bench b;
  drivers::UsbDiscovery discovery(b.backend, b.tree.roots());
  auto n = discovery.resolve(*drivers::parse_usb_name("usb:0403:6014"), drivers::UsbNodeKind::serial);
  ASSERT_TRUE(n.ok()) << n.error().message();
  EXPECT_THAT(*n, ::testing::ElementsAre(b.tree.roots().dev + "/ttyACM0"));
  auto with_serial = discovery.resolve(*drivers::parse_usb_name("usb:0403:6014:0123"), drivers::UsbNodeKind::serial);
  ASSERT_TRUE(with_serial.ok());
  auto wrong_serial = discovery.resolve(*drivers::parse_usb_name("usb:0403:6014:9999"), drivers::UsbNodeKind::serial);
  ASSERT_FALSE(wrong_serial.ok());
  EXPECT_EQ(wrong_serial.error().code(), hal::ErrorCode::disconnected);
  EXPECT_THAT(message(wrong_serial.error()), HasSubstr("usb:0403:6014:9999: no such USB device is plugged in"));
  auto no_tty = discovery.resolve(*drivers::parse_usb_name("usb:046d:0825"), drivers::UsbNodeKind::serial);
  ASSERT_FALSE(no_tty.ok());
  EXPECT_THAT(message(no_tty.error()), HasSubstr("USB 2-1 has no serial node"));
}

TEST(UsbDiscovery, SeveralMatchesWithoutASerialAreAnErrorListingThem) {
  Bench b;
  b.tree.add_device("1-5", "B7777", "FTDI", "FT232R USB UART");
  b.tree.add_node("1-5", 0, "ttyUSB1/tty/ttyUSB1");
  b.backend.devices.push_back(listed(0x0403, 0x6001, 1, {5}));
  drivers::UsbDiscovery discovery(b.backend, b.tree.roots());
  auto n = discovery.resolve(*drivers::parse_usb_name("usb:0403:6001"), drivers::UsbNodeKind::serial);
  ASSERT_FALSE(n.ok());
  EXPECT_EQ(n.error().code(), hal::ErrorCode::invalid_argument);
  EXPECT_THAT(message(n.error()), HasSubstr("2 devices match (1-1 serial A50285BI, 1-5 serial B7777): add the serial"));
  auto chosen = discovery.resolve(*drivers::parse_usb_name("usb:0403:6001:B7777"), drivers::UsbNodeKind::serial);
  ASSERT_TRUE(chosen.ok());
  EXPECT_THAT(*chosen, ::testing::ElementsAre(b.tree.roots().dev + "/ttyUSB1"));
}

TEST(UsbDiscovery, ALibusbFailureIsAnError) {
  FakeUsbTree tree;
  FakeUsbBackend backend;
  backend.fail = true;
  drivers::UsbDiscovery discovery(backend, tree.roots());
  auto n = discovery.resolve(*drivers::parse_usb_name("usb:0403:6014"), drivers::UsbNodeKind::serial);
  ASSERT_FALSE(n.ok());
  EXPECT_EQ(n.error().code(), hal::ErrorCode::io);
}

TEST(UsbHotplugMonitor, AGenerationPerIdentityCountsGoneAndBack) {
  FakeUsbTree tree;
  auto owned = std::make_unique<FakeUsbBackend>();
  auto& backend = *owned;
  tree.add_device("1-1", "S1");
  tree.add_node("1-1", 0, "tty/ttyACM0");
  backend.devices = {listed(0x0403, 0x6014, 1, {1})};
  drivers::UsbHotplugMonitor monitor(std::move(owned), tree.roots());
  auto w = monitor.watch(*drivers::parse_usb_name("usb:0403:6014"));
  auto other = monitor.watch(*drivers::parse_usb_name("usb:1234:5678"));
  EXPECT_EQ(monitor.watch(*drivers::parse_usb_name("usb:0403:6014")), w) << "one watch per identity";
  EXPECT_TRUE(w->present());
  EXPECT_FALSE(other->present());
  const auto g0 = w->generation();
  const auto other0 = other->generation();
  monitor.scan();
  EXPECT_EQ(w->generation(), g0) << "nothing changed";

  backend.set({});
  tree.remove_device("1-1");
  monitor.scan();
  EXPECT_EQ(w->generation(), g0 + 1);
  EXPECT_FALSE(w->present());

  // Back on another port, under another node number: a change again.
  tree.add_device("1-2", "S1");
  tree.add_node("1-2", 0, "tty/ttyACM1");
  backend.set({listed(0x0403, 0x6014, 1, {2})});
  monitor.scan();
  EXPECT_EQ(w->generation(), g0 + 2);
  EXPECT_TRUE(w->present());
  EXPECT_EQ(other->generation(), other0) << "the other identity saw nothing";
}

TEST(UsbHotplugMonitor, ItsThreadNoticesWithoutBeingAsked) {
  FakeUsbTree tree;
  auto owned = std::make_unique<FakeUsbBackend>();
  auto& backend = *owned;
  drivers::UsbHotplugMonitor monitor(std::move(owned), tree.roots(), {std::chrono::milliseconds(10), true, false});
  auto w = monitor.watch(*drivers::parse_usb_name("usb:0403:6014"));
  ASSERT_FALSE(w->present());
  monitor.start();
  EXPECT_FALSE(monitor.listening_to_libusb()) << "the fake has no hot-plug events: polling";
  tree.add_device("1-1", "S1");
  tree.add_node("1-1", 0, "tty/ttyACM0");
  backend.set({listed(0x0403, 0x6014, 1, {1})});
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (!w->present() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(5ms);
  EXPECT_TRUE(w->present());
  EXPECT_GE(w->generation(), 1u);
  monitor.stop();
  EXPECT_FALSE(monitor.running());
}

// The port of a usb: name reopens onto whatever node the device comes back as, and while
// it is away its reopen does not look (no device list) until the monitor saw a change.
TEST(SerialPortByUsbName, FollowsTheDeviceThroughUnplugAndReplug) {
  FakeUsbTree tree;
  auto owned = std::make_unique<FakeUsbBackend>();
  auto& backend = *owned;
  touchline::testing::Pty first;
  tree.add_device("1-1", "S1");
  tree.add_node("1-1", 0, "tty/ttyACM0");
  tree.link_dev("ttyACM0", first.slave_path());
  backend.devices = {listed(0x0403, 0x6014, 1, {1})};
  drivers::UsbHotplugMonitor monitor(std::move(owned), tree.roots());

  drivers::SerialOptions o;
  o.path = "usb:0403:6014:S1";
  o.baud = 115200;
  o.usb_monitor = &monitor;
  auto port = drivers::SerialPort::open(o);
  ASSERT_TRUE(port.ok()) << port.error().message();
  EXPECT_EQ((*port)->describe(), tree.dev("ttyACM0").string());
  const std::uint8_t ping[] = {0xFF, 0xFF, 0x01};
  ASSERT_TRUE((*port)->write_all(ping).ok());
  EXPECT_EQ(first.read(3), std::vector<std::uint8_t>(ping, ping + 3));

  // Unplugged: the tty hangs up, the device leaves the list and sysfs.
  first.close_master();
  backend.set({});
  tree.remove_device("1-1");
  std::uint8_t buf[8];
  auto lost = (*port)->read_some(buf, (*port)->now() + 100ms);
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code(), hal::ErrorCode::disconnected);
  auto gone = (*port)->reopen();
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.error().code(), hal::ErrorCode::disconnected);
  EXPECT_THAT(message(gone.error()), HasSubstr("no such USB device is plugged in"));
  monitor.scan();  // the monitor sees it gone: a change, so one more look
  EXPECT_FALSE((*port)->reopen().ok());
  const int lists = backend.lists;
  auto waiting = (*port)->reopen();
  ASSERT_FALSE(waiting.ok());
  EXPECT_THAT(message(waiting.error()), HasSubstr("usb:0403:6014:S1: not plugged in; waiting for the hot-plug monitor"));
  EXPECT_EQ(backend.lists, lists) << "no change seen: the reopen did not enumerate";
  // That is the reopen a lost port's owner makes from the control loop: no allocation.
  const auto heap_before = touchline::testing::heap_allocations();
  for (int i = 0; i < 10; ++i) EXPECT_FALSE((*port)->reopen().ok());
  EXPECT_EQ(touchline::testing::heap_allocations(), heap_before);

  // Back, as ttyACM1 on another port.
  touchline::testing::Pty second;
  tree.add_device("1-3", "S1");
  tree.add_node("1-3", 0, "tty/ttyACM1");
  tree.link_dev("ttyACM1", second.slave_path());
  backend.set({listed(0x0403, 0x6014, 1, {3})});
  monitor.scan();
  auto back = (*port)->reopen();
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ((*port)->describe(), tree.dev("ttyACM1").string());
  ASSERT_TRUE((*port)->write_all(ping).ok());
  EXPECT_EQ(second.read(3), std::vector<std::uint8_t>(ping, ping + 3));
}

TEST(SerialPortByUsbName, ABadNameIsRefusedBeforeAnythingIsOpened) {
  drivers::SerialOptions o;
  o.path = "usb:0403-6014";
  auto port = drivers::SerialPort::open(o);
  ASSERT_FALSE(port.ok());
  EXPECT_EQ(port.error().code(), hal::ErrorCode::invalid_argument);
  EXPECT_THAT(message(port.error()), HasSubstr("the vendor id '0403-6014' is not 4 hex digits"));
}

}  // namespace
