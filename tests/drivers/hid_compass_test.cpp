// The HID compass backend against a scripted HID system at its seam (no hidapi, no
// devices), on a hand-driven clock: selection by ids, serial and path, both layouts, the
// conversion to the field frame, staleness, rejected reports, the unplug and the reopen.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "heap_counter.hpp"
#include "hid_compass_reports.hpp"
#include "touchline/drivers/hid_compass.hpp"
#include "touchline/drivers/hid_device.hpp"
#include "touchline/hal/geometry.hpp"

namespace drivers = touchline::drivers;
namespace hid = touchline::drivers::hid;
namespace hal = touchline::hal;
using hal::ErrorCode;
using namespace std::chrono_literals;
using ::testing::HasSubstr;
using Bytes = std::vector<std::uint8_t>;
using touchline::testing::kHeadingValidHigh;
using touchline::testing::sensor_compass_descriptor;
using touchline::testing::sensor_compass_report;
using touchline::testing::touchline_report;

namespace {

class HandClock final : public hal::Clock {
 public:
  hal::Timestamp now() const override { return now_; }
  void sleep_until(hal::Timestamp deadline) override { now_ = std::max(now_, deadline); }
  bool is_virtual() const override { return true; }
  void advance(hal::Duration d) { now_ += d; }

 private:
  hal::Timestamp now_ = hal::Timestamp::from_seconds(100.0);
};

// Devices that can be plugged and unplugged; each has a queue of input reports.
class ScriptedHid final : public drivers::HidSystem {
 public:
  struct Device {
    drivers::HidDeviceInfo info;
    Bytes descriptor;
    std::deque<Bytes> queue;
    bool plugged = true;
    int opens = 0;
  };

  Device& add(drivers::HidDeviceInfo info, Bytes descriptor) {
    auto& d = devices_[info.path];
    d.info = std::move(info);
    d.descriptor = std::move(descriptor);
    return d;
  }
  Device& at(const std::string& path) { return devices_.at(path); }
  void send(const std::string& path, Bytes report) { at(path).queue.push_back(std::move(report)); }

  hal::Result<std::vector<drivers::HidDeviceInfo>> enumerate() override {
    std::vector<drivers::HidDeviceInfo> out;
    for (const auto& [path, d] : devices_) {
      if (d.plugged) out.push_back(d.info);
    }
    return out;
  }
  hal::Result<std::unique_ptr<drivers::HidHandle>> open(const std::string& path) override {
    auto it = devices_.find(path);
    if (it == devices_.end() || !it->second.plugged) return hal::Error(ErrorCode::io, "scripted", "no such node");
    ++it->second.opens;
    std::unique_ptr<drivers::HidHandle> h = std::make_unique<Handle>(*this, path, it->second.opens);
    return h;
  }
  hal::Result<std::vector<std::uint8_t>> report_descriptor(const std::string& path) override {
    return at(path).descriptor;
  }

 private:
  class Handle final : public drivers::HidHandle {
   public:
    Handle(ScriptedHid& hid, std::string path, int generation) : hid_(hid), path_(std::move(path)), generation_(generation) {}
    int read(std::span<std::uint8_t> buffer) override {
      auto& d = hid_.at(path_);
      if (!d.plugged || d.opens != generation_) return -1;  // unplugged (a replug is a new open)
      if (d.queue.empty()) return 0;
      const Bytes r = std::move(d.queue.front());
      d.queue.pop_front();
      const std::size_t n = std::min(r.size(), buffer.size());
      std::copy_n(r.begin(), n, buffer.begin());
      return static_cast<int>(n);
    }
    std::string_view last_error() const override { return "hid_read_timeout: device disconnected"; }

   private:
    ScriptedHid& hid_;
    std::string path_;
    int generation_;
  };
  std::map<std::string, Device> devices_;
};

constexpr double kDeg = std::numbers::pi / 180.0;

drivers::HidSelector selector(const std::string& text) {
  std::string problem;
  auto s = drivers::parse_hid_selector(text, &problem);
  EXPECT_TRUE(s) << problem;
  return s.value_or(drivers::HidSelector{});
}

struct Rig {
  ScriptedHid hid;
  HandClock clock;
  std::unique_ptr<drivers::HidCompass> compass;

  Rig() {
    hid.add({"/dev/hidraw0", 0x046d, 0xc52b, "", "Logitech", "USB Receiver"}, {});
    hid.add({"/dev/hidraw1", 0x16c0, 0x05df, "TL-1", "touchline", "compass"}, touchline::testing::touchline_descriptor());
    hid.add({"/dev/hidraw2", 0x16c0, 0x05df, "TL-2", "touchline", "compass"}, touchline::testing::touchline_descriptor());
    hid.add({"/dev/hidraw3", 0x1d6b, 0x0105, "S-9", "Sensors", "Compass 3D"}, sensor_compass_descriptor());
  }
  drivers::HidCompass& make(drivers::HidCompassConfig c) {
    compass = std::make_unique<drivers::HidCompass>("compass", hid, clock, std::move(c));
    return *compass;
  }
  drivers::HidCompass& start(drivers::HidCompassConfig c) {
    auto& cmp = make(std::move(c));
    auto configured = cmp.configure();
    EXPECT_TRUE(configured.ok()) << configured.error().message();
    EXPECT_TRUE(cmp.start().ok());
    return cmp;
  }
};

drivers::HidCompassConfig config(const std::string& device, drivers::HidCompassLayout layout = drivers::HidCompassLayout::touchline) {
  drivers::HidCompassConfig c;
  c.device = selector(device);
  c.layout = layout;
  c.noise_std_rad = 1.0 * kDeg;
  return c;
}

}  // namespace

TEST(HidSelector, ParsesIdsSerialAndPaths) {
  const auto a = selector("hid:16c0:05DF");
  EXPECT_EQ(a.vendor_id, 0x16c0);
  EXPECT_EQ(a.product_id, 0x05df);
  EXPECT_TRUE(a.serial.empty());
  EXPECT_EQ(a.describe(), "16c0:05df");
  const auto b = selector("hid:16c0:05df:TL:7");
  EXPECT_EQ(b.serial, "TL:7");
  EXPECT_EQ(b.describe(), "16c0:05df serial TL:7");
  EXPECT_EQ(selector("/dev/hidraw4").path, "/dev/hidraw4");
  std::string problem;
  for (const char* bad : {"16c0:05df", "hid:16c0", "hid:16c0:5df", "hid:xyzw:05df", "hid:16c0:05df:", "usb:16c0:05df", ""}) {
    EXPECT_FALSE(drivers::parse_hid_selector(bad, &problem)) << bad;
    EXPECT_FALSE(problem.empty());
  }
}

TEST(HidCompass, FindsItsDeviceByIdsBySerialAndByPath) {
  Rig rig;
  EXPECT_EQ(rig.start(config("hid:16c0:05df")).path(), "/dev/hidraw1");  // the first of two
  EXPECT_EQ(rig.start(config("hid:16c0:05df:TL-2")).path(), "/dev/hidraw2");
  EXPECT_EQ(rig.start(config("/dev/hidraw2")).path(), "/dev/hidraw2");
}

TEST(HidCompass, APathMaySymlinkToTheNode) {
  // A real file stands for the node (the scripted system opens nothing), and a symlink to it.
  char dir_template[] = "/tmp/hid-compass-test-XXXXXX";
  ASSERT_NE(::mkdtemp(dir_template), nullptr);
  const std::string dir(dir_template);
  const std::string node = dir + "/hidraw5";
  std::fclose(std::fopen(node.c_str(), "w"));
  ASSERT_EQ(::symlink(node.c_str(), (dir + "/compass").c_str()), 0);
  Rig rig;
  rig.hid.add({node, 0x16c0, 0x05df, "TL-5", "", ""}, touchline::testing::touchline_descriptor());
  EXPECT_EQ(rig.start(config(dir + "/compass")).path(), node);
  std::remove((dir + "/compass").c_str());
  std::remove(node.c_str());
  ::rmdir(dir.c_str());
}

TEST(HidCompass, AMissingDeviceIsNamedWithWhatIsPresent) {
  Rig rig;
  auto& c = rig.make(config("hid:16c0:05df:NOPE"));
  const auto configured = c.configure();
  ASSERT_FALSE(configured.ok());
  EXPECT_EQ(configured.error().code(), ErrorCode::disconnected);
  // Four devices in full would not fit in an Error's 159 characters: ids and nodes only.
  EXPECT_EQ(std::string(configured.error().message()),
            "compass: no HID device 16c0:05df serial NOPE; present: 046d:c52b (/dev/hidraw0), 16c0:05df (/dev/hidraw1), "
            "16c0:05df (/dev/hidraw2), 1d6b:0105 (/dev/hidraw3)");
  ScriptedHid one;
  one.add({"/dev/hidraw0", 0x046d, 0xc52b, "", "Logitech", "USB Receiver"}, {});
  drivers::HidCompass alone("compass", one, rig.clock, config("hid:16c0:05df"));
  EXPECT_EQ(std::string(alone.configure().error().message()),
            "compass: no HID device 16c0:05df; present: 046d:c52b Logitech USB Receiver (/dev/hidraw0)");
  ScriptedHid many;
  for (int i = 0; i < 10; ++i) many.add({"/dev/hidraw" + std::to_string(i), 0x1234, 0x5678, "", "", ""}, {});
  const std::string crowded(drivers::HidCompass("compass", many, rig.clock, config("hid:16c0:05df")).configure().error().message());
  EXPECT_THAT(crowded, HasSubstr("1234:5678 (/dev/hidraw0), 1234:5678 (/dev/hidraw1)"));
  EXPECT_THAT(crowded, ::testing::MatchesRegex(".* and [0-9]+ more"));
  ScriptedHid empty;
  drivers::HidCompass none("compass", empty, rig.clock, config("hid:16c0:05df"));
  EXPECT_THAT(std::string(none.configure().error().message()), HasSubstr("no HID device 16c0:05df; present: none"));
}

TEST(HidCompass, TouchlineReportsBecomeFieldHeadingsNewestWins) {
  Rig rig;
  auto c = config("hid:16c0:05df:TL-1");
  c.north_offset_rad = 90.0 * kDeg;
  c.declination_rad = 2.5 * kDeg;
  c.hard_iron_offset_rad = 1.5 * kDeg;
  auto& compass = rig.start(c);
  rig.hid.send("/dev/hidraw1", touchline_report(1, kHeadingValidHigh, 1000));
  rig.hid.send("/dev/hidraw1", touchline_report(2, kHeadingValidHigh, 23850));
  rig.clock.advance(10ms);
  const auto s = compass.read();
  ASSERT_TRUE(s.ok()) << s.error().message();
  // 238.5 + 2.5 - 1.5 = 239.5 clockwise from true north; field = 90 - 239.5 = -149.5.
  EXPECT_NEAR(s->heading_rad, -149.5 * kDeg, 1e-9);
  EXPECT_NEAR(s->variance_rad2, kDeg * kDeg, 1e-15);
  EXPECT_EQ(s->stamp, rig.clock.now());
  EXPECT_EQ(compass.accepted(), 2u);
  EXPECT_EQ(compass.missed_reports(), 0u);
  // Nothing new: the same sample, same stamp.
  rig.clock.advance(10ms);
  EXPECT_EQ(compass.read()->stamp, s->stamp);
  // Sequence 2 -> 5: two reports were lost on the way.
  rig.hid.send("/dev/hidraw1", touchline_report(5, 0x82, 9000));
  const auto t = compass.read();
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->heading_rad, hal::wrap_angle((90.0 - 91.0) * kDeg), 1e-9);
  EXPECT_NEAR(t->variance_rad2, 4.0 * kDeg * kDeg, 1e-15);  // medium accuracy
  EXPECT_EQ(compass.missed_reports(), 2u);
}

TEST(HidCompass, TheMagnetometerPathSubtractsTheHardIronOffsetInXY) {
  Rig rig;
  auto c = config("hid:16c0:05df:TL-1");
  c.touchline.heading_from_magnetometer = true;
  c.touchline.hard_iron_x_ut = 10.0;
  c.touchline.hard_iron_y_ut = -10.0;
  auto& compass = rig.start(c);
  // Raw (30, -30) uT; less the offset: (20, -20): heading 45 clockwise; field -45.
  rig.hid.send("/dev/hidraw1", touchline_report(1, 0xC3, 0, 300, -300));
  const auto s = compass.read();
  ASSERT_TRUE(s.ok()) << s.error().message();
  EXPECT_NEAR(s->heading_rad, -45.0 * kDeg, 1e-9);
}

TEST(HidCompass, HidSensorCompassFromItsDescriptor) {
  Rig rig;
  auto c = config("hid:1d6b:0105", drivers::HidCompassLayout::hid_sensor);
  c.declination_rad = -3.0 * kDeg;
  auto& compass = rig.start(c);
  ASSERT_TRUE(compass.sensor_layout());
  EXPECT_EQ(compass.sensor_layout()->heading.bit_offset, 56u);
  rig.hid.send("/dev/hidraw3", sensor_compass_report(4500));
  rig.hid.send("/dev/hidraw3", Bytes{0x04, 0x02});  // the device's other sensor
  const auto s = compass.read();
  ASSERT_TRUE(s.ok()) << s.error().message();
  EXPECT_NEAR(s->heading_rad, -(45.0 - 3.0) * kDeg, 1e-9);
  EXPECT_EQ(compass.rejected()[hid::RejectReason::other_report], 1u);
  EXPECT_EQ(compass.rejected().errors(), 0u);
}

TEST(HidCompass, ADescriptorWithoutAHeadingFailsConfigureNamingThePath) {
  Rig rig;
  auto& c = rig.make(config("hid:16c0:05df:TL-1", drivers::HidCompassLayout::hid_sensor));
  const auto configured = c.configure();
  ASSERT_FALSE(configured.ok());
  EXPECT_EQ(configured.error().code(), ErrorCode::not_supported);
  EXPECT_THAT(std::string(configured.error().message()), HasSubstr("/dev/hidraw1: report descriptor byte"));
  EXPECT_THAT(std::string(configured.error().message()), HasSubstr("no heading"));
}

TEST(HidCompass, BadReportsAreCountedAndTheGoodOnesStillCount) {
  Rig rig;
  auto& compass = rig.start(config("/dev/hidraw1"));
  rig.hid.send("/dev/hidraw1", Bytes{0x54, 0x01, 0x83});             // short
  rig.hid.send("/dev/hidraw1", touchline_report(1, 0x83, 40000));     // out of range
  const auto none = compass.read();
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code(), ErrorCode::timeout);
  EXPECT_THAT(std::string(none.error().message()), HasSubstr("2 reports rejected, last out_of_range"));
  rig.hid.send("/dev/hidraw1", touchline_report(2, 0x83, 18000));
  rig.hid.send("/dev/hidraw1", touchline_report(3, 0x03, 9000));      // not valid: the 180 stays
  const auto s = compass.read();
  ASSERT_TRUE(s.ok());
  EXPECT_NEAR(std::abs(s->heading_rad), std::numbers::pi, 1e-9);
  EXPECT_EQ(compass.rejected()[hid::RejectReason::wrong_length], 1u);
  EXPECT_EQ(compass.rejected()[hid::RejectReason::out_of_range], 1u);
  EXPECT_EQ(compass.rejected()[hid::RejectReason::not_valid], 1u);
  EXPECT_EQ(compass.accepted(), 1u);
}

TEST(HidCompass, StaleHeadingsAreTimeouts) {
  Rig rig;
  auto c = config("/dev/hidraw1");
  c.stale_after = 200ms;
  auto& compass = rig.start(c);
  rig.hid.send("/dev/hidraw1", touchline_report(1, 0x83, 100));
  ASSERT_TRUE(compass.read().ok());
  rig.clock.advance(200ms);
  EXPECT_TRUE(compass.read().ok());  // exactly stale_after: still good
  rig.clock.advance(1ms);
  const auto stale = compass.read();
  ASSERT_FALSE(stale.ok());
  EXPECT_EQ(stale.error().code(), ErrorCode::timeout);
  EXPECT_THAT(std::string(stale.error().message()), HasSubstr("no heading for 201 ms"));
  EXPECT_NE(compass.health().state, hal::HealthState::ok);
}

TEST(HidCompass, StartDropsReportsQueuedWhileStopped) {
  Rig rig;
  auto& compass = rig.make(config("/dev/hidraw1"));
  ASSERT_TRUE(compass.configure().ok());
  rig.hid.send("/dev/hidraw1", touchline_report(1, 0x83, 100));
  ASSERT_TRUE(compass.start().ok());
  EXPECT_EQ(compass.read().error().code(), ErrorCode::timeout);
  EXPECT_EQ(compass.accepted(), 0u);
}

TEST(HidCompass, AnUnplugIsDisconnectedAndTheReopenIsRateLimited) {
  Rig rig;
  auto c = config("hid:16c0:05df:TL-1");
  c.reopen_interval = 500ms;
  auto& compass = rig.start(c);
  rig.hid.send("/dev/hidraw1", touchline_report(1, 0x83, 100));
  ASSERT_TRUE(compass.read().ok());

  rig.hid.at("/dev/hidraw1").plugged = false;
  const auto lost = compass.read();
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code(), ErrorCode::disconnected);
  EXPECT_THAT(std::string(lost.error().message()),
              HasSubstr("HID device 16c0:05df serial TL-1 (/dev/hidraw1) disconnected: hid_read_timeout"));
  EXPECT_EQ(compass.health().state, hal::HealthState::failed);
  EXPECT_EQ(compass.health().last_error->code(), ErrorCode::disconnected);

  rig.clock.advance(100ms);
  const auto early = compass.read();
  EXPECT_THAT(std::string(early.error().message()), HasSubstr("next reopen in 400 ms"));
  rig.clock.advance(400ms);
  const auto absent = compass.read();  // tried: not there
  EXPECT_THAT(std::string(absent.error().message()), HasSubstr("no HID device 16c0:05df serial TL-1"));

  // It comes back at another node: found again by its serial.
  auto info = rig.hid.at("/dev/hidraw1").info;
  info.path = "/dev/hidraw7";
  rig.hid.add(info, touchline::testing::touchline_descriptor());
  rig.hid.send("/dev/hidraw7", touchline_report(9, 0x83, 27000));
  rig.clock.advance(100ms);
  EXPECT_EQ(compass.read().error().code(), ErrorCode::disconnected);  // too soon
  rig.clock.advance(400ms);
  const auto back = compass.read();
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_NEAR(back->heading_rad, hal::wrap_angle(-270.0 * kDeg), 1e-9);
  EXPECT_EQ(compass.path(), "/dev/hidraw7");
  EXPECT_EQ(compass.reopens(), 1u);
  EXPECT_EQ(compass.missed_reports(), 0u);  // the sequence starts afresh after a reopen
}

TEST(HidCompass, TheSteadyPathAllocatesNothing) {
  Rig rig;
  auto& compass = rig.start(config("/dev/hidraw1"));
  std::vector<Bytes> reports;
  for (int i = 0; i < 100; ++i) rig.hid.send("/dev/hidraw1", touchline_report(static_cast<std::uint8_t>(i), 0x83, 100));
  // The scripted queue's own pops free, never allocate; the reads must not either.
  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 20; ++i) {
    rig.clock.advance(1ms);
    EXPECT_TRUE(compass.read().ok());
  }
  EXPECT_EQ(touchline::testing::heap_allocations(), before);
  EXPECT_EQ(compass.accepted(), 100u);
}
