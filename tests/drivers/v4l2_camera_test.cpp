// The V4L2 backend's own logic against a fake device at the syscall seam: negotiation and
// what it reports, controls, zero-copy streaming, drops, timeouts, unplug and reopen,
// MJPEG decoding. The kernel bench runs it against the real kernel's vivid.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <turbojpeg.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "fake_usb.hpp"
#include "fake_v4l2.hpp"
#include "heap_counter.hpp"
#include "touchline/drivers/usb_hotplug.hpp"
#include "touchline/drivers/v4l2_camera.hpp"

namespace drivers = touchline::drivers;
namespace hal = touchline::hal;
using ::testing::HasSubstr;
using touchline::testing::FakeV4l2;
using namespace std::chrono_literals;

namespace {
drivers::V4l2CameraConfig config(hal::CameraFormat f = {320, 240, hal::PixelFormat::yuyv, 15.0}) {
  drivers::V4l2CameraConfig c;
  c.device = "/dev/video9";
  c.request = f;
  c.reopen_interval = 20ms;
  return c;
}
}  // namespace

TEST(V4l2Camera, NegotiatesWhatWasAskedAndSaysValid) {
  FakeV4l2 dev;
  drivers::V4l2Camera cam("head_camera", config(), dev);
  auto r = cam.configure();
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r->outcome, hal::ConfigureReport::Outcome::valid);
  EXPECT_EQ(cam.format(), (hal::CameraFormat{320, 240, hal::PixelFormat::yuyv, 15.0}));
  EXPECT_EQ(dev.pix.pixelformat, static_cast<std::uint32_t>(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(dev.storage.size(), 4u);  // the default four buffers
  EXPECT_EQ(dev.queued_count(), 4u);
  EXPECT_EQ(cam.card(), "Fake Camera");
}

TEST(V4l2Camera, ReportsWhatTheDriverAdjusted) {
  FakeV4l2 dev;
  drivers::V4l2Camera cam("head_camera", config({300, 200, hal::PixelFormat::mjpeg, 20.0}), dev);
  auto r = cam.configure();
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(r->outcome, hal::ConfigureReport::Outcome::adjusted);
  EXPECT_EQ(r->adjustments, "format MJPG -> YUYV (not offered); size 300x200 -> 320x240; rate 20 -> 15 fps");
  EXPECT_EQ(cam.format(), (hal::CameraFormat{320, 240, hal::PixelFormat::yuyv, 15.0}));
}

TEST(V4l2Camera, RefusesWhatCannotWork) {
  FakeV4l2 meta;
  meta.capture = false;
  drivers::V4l2Camera a("head_camera", config(), meta);
  EXPECT_EQ(a.configure().error().code(), hal::ErrorCode::not_supported);
  FakeV4l2 odd;
  odd.formats = {V4L2_PIX_FMT_NV12};
  drivers::V4l2Camera b("head_camera", config(), odd);
  auto rb = b.configure();
  ASSERT_FALSE(rb.ok());
  EXPECT_THAT(std::string(rb.error().message()), HasSubstr("offers none of YUYV, MJPG, GREY, RGB3 (it has: NV12)"));
  FakeV4l2 elsewhere;
  auto c = config();
  c.device = "/dev/video3";
  drivers::V4l2Camera missing("head_camera", c, elsewhere);
  auto rm = missing.configure();
  ASSERT_FALSE(rm.ok());
  EXPECT_EQ(rm.error().code(), hal::ErrorCode::disconnected);
  EXPECT_THAT(std::string(rm.error().message()), HasSubstr("/dev/video3"));
}

TEST(V4l2Camera, SetsControlsAutoFirstAndNamesTheMissingOnes) {
  FakeV4l2 dev;
  auto c = config();
  c.controls = {{"exposure", 300}, {"auto_exposure", 1}, {"gain", 10}, {"brightness", 999},
                {"auto_white_balance", 0}};
  drivers::V4l2Camera cam("head_camera", c, dev);
  auto r = cam.configure();
  ASSERT_TRUE(r.ok()) << r.error().message();
  // Automatic exposure and white balance off before the manual exposure is written.
  EXPECT_THAT(dev.control_writes, ::testing::ElementsAre(V4L2_CID_EXPOSURE_AUTO, V4L2_CID_AUTO_WHITE_BALANCE,
                                                         V4L2_CID_EXPOSURE_ABSOLUTE, V4L2_CID_BRIGHTNESS));
  EXPECT_EQ(dev.controls[V4L2_CID_EXPOSURE_AUTO].value, 1);
  EXPECT_EQ(dev.controls[V4L2_CID_EXPOSURE_ABSOLUTE].value, 300);
  EXPECT_EQ(dev.controls[V4L2_CID_BRIGHTNESS].value, 255);  // clamped, and reported
  EXPECT_THAT(r->adjustments, HasSubstr("control brightness 999 -> 255"));
  ASSERT_EQ(cam.warnings().size(), 1u);
  EXPECT_EQ(cam.warnings()[0], "/dev/video9 (Fake Camera) has no control 'gain'; left as it is");
  EXPECT_EQ(cam.controls().size(), 4u);
}

TEST(V4l2Camera, FramesPointIntoTheMappedBuffersUntilReleased) {
  FakeV4l2 dev;
  dev.padding = 16;
  drivers::V4l2Camera cam("head_camera", config(), dev);
  ASSERT_TRUE(cam.configure().ok());
  ASSERT_TRUE(cam.start().ok());
  dev.pending.push_back({7, 1'500'000'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, {}, 0x42});
  auto f = cam.acquire(100ms);
  ASSERT_TRUE(f.ok()) << f.error().message();
  EXPECT_EQ(static_cast<const void*>(f->data.data()), static_cast<const void*>(dev.storage[f->buffer_index].data()));
  EXPECT_EQ(f->stride_bytes, 320u * 2 + 16);
  EXPECT_EQ(f->sequence, 7u);
  EXPECT_EQ(f->capture_time, hal::Timestamp::from_ns(1'500'000'000));
  EXPECT_EQ(std::to_integer<int>(f->row(100)[5]), 0x42);
  EXPECT_EQ(dev.queued_count(), 3u);  // out with the pipeline
  cam.release(*f);
  EXPECT_EQ(dev.queued_count(), 4u);
}

TEST(V4l2Camera, CountsDroppedFramesFromTheSequence) {
  FakeV4l2 dev;
  drivers::V4l2Camera cam("head_camera", config(), dev);
  ASSERT_TRUE(cam.configure().ok());
  ASSERT_TRUE(cam.start().ok());
  for (std::uint32_t s : {0u, 1u, 4u, 5u, 9u}) dev.pending.push_back({s, s * 66'666'667LL, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, {}, 0});
  for (int i = 0; i < 5; ++i) {
    auto f = cam.acquire(100ms);
    ASSERT_TRUE(f.ok());
    cam.release(*f);
  }
  EXPECT_EQ(cam.dropped_frames(), 2u + 3u);
}

TEST(V4l2Camera, NoFrameIsATimeoutAfterTheTimeoutAndNoLater) {
  FakeV4l2 dev;
  drivers::V4l2Camera cam("head_camera", config(), dev);
  ASSERT_TRUE(cam.configure().ok());
  ASSERT_TRUE(cam.start().ok());
  const auto start = std::chrono::steady_clock::now();
  auto f = cam.acquire(30ms);
  const auto took = std::chrono::steady_clock::now() - start;
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code(), hal::ErrorCode::timeout);
  EXPECT_GE(took, 30ms);
  EXPECT_LT(took, 130ms);
  EXPECT_EQ(cam.health().counters.timeouts, 1u);
}

TEST(V4l2Camera, AnUnpluggedCameraIsDisconnectedAndStreamsAgainWhenItIsBack) {
  FakeV4l2 dev;
  drivers::V4l2Camera cam("head_camera", config(), dev);
  ASSERT_TRUE(cam.configure().ok());
  ASSERT_TRUE(cam.start().ok());
  dev.unplugged = true;
  auto gone = cam.acquire(50ms);
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.error().code(), hal::ErrorCode::disconnected);
  EXPECT_EQ(cam.health().state, hal::HealthState::failed);
  auto still = cam.acquire(50ms);  // tries to reopen: not there yet
  EXPECT_EQ(still.error().code(), hal::ErrorCode::disconnected);
  dev.unplugged = false;
  std::this_thread::sleep_for(30ms);  // past the reopen interval
  dev.pending.push_back({0, 1'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, {}, 0x10});
  auto back = cam.acquire(100ms);
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(cam.reopens(), 1u);
  EXPECT_GE(dev.opens, 2);
  cam.release(*back);
}

TEST(V4l2Camera, MjpegFramesAreDecoded) {
  FakeV4l2 dev;
  dev.formats = {V4L2_PIX_FMT_MJPEG};
  drivers::V4l2Camera cam("head_camera", config({320, 240, hal::PixelFormat::mjpeg, 15.0}), dev);
  ASSERT_TRUE(cam.configure().ok());
  ASSERT_TRUE(cam.start().ok());
  // A flat orange frame, compressed.
  std::vector<unsigned char> rgb(320 * 240 * 3);
  for (std::size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = 250;
    rgb[i + 1] = 120;
    rgb[i + 2] = 20;
  }
  tjhandle enc = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  ASSERT_EQ(tjCompress2(enc, rgb.data(), 320, 0, 240, TJPF_RGB, &jpeg, &size, TJSAMP_422, 95, 0), 0);
  dev.pending.push_back({0, 5'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, std::vector<std::uint8_t>(jpeg, jpeg + size), 0});
  tjFree(jpeg);
  tjDestroy(enc);
  auto f = cam.acquire(100ms);
  ASSERT_TRUE(f.ok()) << f.error().message();
  EXPECT_EQ(f->pixel_format, hal::PixelFormat::rgb24);
  EXPECT_EQ(f->buffer_index, drivers::V4l2Camera::kDecodedBuffer);
  EXPECT_EQ(dev.queued_count(), 4u);  // the mapped buffer went straight back
  const auto px = f->row(120).subspan(160 * 3, 3);
  EXPECT_NEAR(std::to_integer<int>(px[0]), 250, 4);
  EXPECT_NEAR(std::to_integer<int>(px[1]), 120, 4);
  EXPECT_NEAR(std::to_integer<int>(px[2]), 20, 4);
  cam.release(*f);
}

TEST(V4l2Camera, AcquireAndReleaseAllocateNothing) {
  FakeV4l2 dev;
  drivers::V4l2Camera cam("head_camera", config(), dev);
  ASSERT_TRUE(cam.configure().ok());
  ASSERT_TRUE(cam.start().ok());
  for (std::uint32_t s = 0; s < 20; ++s) dev.pending.push_back({s, s * 1000LL, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, {}, 0});
  const auto before = touchline::testing::heap_allocations();
  for (int i = 0; i < 20; ++i) {
    auto f = cam.acquire(100ms);
    ASSERT_TRUE(f.ok());
    cam.release(*f);
  }
  EXPECT_EQ(touchline::testing::heap_allocations() - before, 0u);
}

TEST(V4l2Camera, AStampInTheFutureOrNotMonotonicIsTheDequeueTime) {
  FakeV4l2 dev;
  drivers::V4l2Camera cam("head_camera", config(), dev);
  ASSERT_TRUE(cam.configure().ok());
  ASSERT_TRUE(cam.start().ok());
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  const std::int64_t now_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  dev.pending.push_back({0, now_ns + 500'000'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, {}, 0});  // 0.5 s ahead
  dev.pending.push_back({1, 12345, V4L2_BUF_FLAG_TIMESTAMP_COPY, {}, 0});                       // not the kernel's clock
  for (int i = 0; i < 2; ++i) {
    auto f = cam.acquire(100ms);
    ASSERT_TRUE(f.ok());
    EXPECT_GE(f->capture_time, hal::Timestamp::from_ns(now_ns));
    EXPECT_LT(f->capture_time, hal::Timestamp::from_ns(now_ns + 100'000'000));
    cam.release(*f);
  }
  EXPECT_EQ(cam.restamped_frames(), 2u);
}

TEST(V4l2Camera, AUsbNameFindsItsFirstCaptureNode) {
  // The webcam at 1-1 has three nodes: video2 does not open here (the fake answers only
  // for /dev/video3), video3 captures, video4 comes after it.
  touchline::testing::FakeUsbTree tree;
  tree.add_device("1-1", "ABCDEF", "Logitech", "C270");
  for (const char* node : {"video4", "video3", "video2"}) tree.add_node("1-1", 0, std::string("video4linux/") + node);
  auto backend = std::make_unique<touchline::testing::FakeUsbBackend>();
  backend->devices = {touchline::testing::listed(0x046d, 0x0825, 1, {1})};
  auto roots = tree.roots();
  roots.dev = "/dev";
  drivers::UsbHotplugMonitor monitor(std::move(backend), roots);
  FakeV4l2 dev;
  dev.path = "/dev/video3";
  auto c = config();
  c.device = "usb:046d:0825";
  c.usb_monitor = &monitor;
  drivers::V4l2Camera cam("head_camera", c, dev);
  auto r = cam.configure();
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(cam.device_path(), "/dev/video3");
  auto other = config();
  other.device = "usb:1234:5678";
  other.usb_monitor = &monitor;
  drivers::V4l2Camera none("head_camera", other, dev);
  auto missing = none.configure();
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code(), hal::ErrorCode::disconnected);
  EXPECT_THAT(std::string(missing.error().message()), HasSubstr("usb:1234:5678: no such USB device is plugged in"));
  auto bad = config();
  bad.device = "usb:46d:0825";
  bad.usb_monitor = &monitor;
  drivers::V4l2Camera malformed("head_camera", bad, dev);
  auto refused = malformed.configure();
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code(), hal::ErrorCode::invalid_argument);
  EXPECT_THAT(std::string(refused.error().message()), HasSubstr("the vendor id '46d' is not 4 hex digits"));
}
