#pragma once
// The USB HID compass backend: input reports from a hidraw device through hidapi, in
// touchline's vendor layout or the HID sensor compass layout, turned into field-frame
// headings. docs/compass.md has the layouts, the frames and the board keys.
//
// Not thread-safe: one owner calls read() from one thread (the executive's rate group).

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "touchline/drivers/hid_device.hpp"
#include "touchline/drivers/hid_report.hpp"
#include "touchline/hal/clock.hpp"
#include "touchline/hal/compass.hpp"
#include "touchline/hal/result.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::drivers {

enum class HidCompassLayout : unsigned char { touchline, hid_sensor };

struct HidCompassConfig {
  HidSelector device;
  HidCompassLayout layout = HidCompassLayout::touchline;
  // As NmeaCompassConfig: the field heading of north, the declination (east positive)
  // added to magnetic headings, the hard-iron offset subtracted from every heading
  // (clockwise positive), one standard deviation of the noise.
  double north_offset_rad = 0.0;
  double declination_rad = 0.0;
  double hard_iron_offset_rad = 0.0;
  double noise_std_rad = 0.01;
  hal::Duration stale_after = std::chrono::milliseconds{500};
  hal::Duration reopen_interval = std::chrono::milliseconds{500};
  hid::TouchlineOptions touchline;  // the magnetometer path of the touchline layout
};

class HidCompass final : public hal::Compass {
 public:
  HidCompass(std::string name, HidSystem& system, const hal::Clock& clock, HidCompassConfig config);

  // Takes every report queued (without waiting, at most kMaxReportsPerRead), decodes them,
  // and returns the newest heading. Errors: timeout (no heading within stale_after),
  // disconnected (the device went away; later calls reopen it). Rejected reports are
  // counted (rejected()), not errors of read(). No allocation on the steady path.
  hal::Result<hal::CompassSample> read() override;

  static constexpr int kMaxReportsPerRead = 64;

  const hid::RejectCounts& rejected() const { return rejected_; }
  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t reopens() const { return reopens_; }
  // Touchline layout: reports the sequence counter says were never read.
  std::uint64_t missed_reports() const { return missed_; }
  // The node the device was found at, after configure().
  const std::string& path() const { return path_; }
  // hid_sensor layout: where the heading is.
  const std::optional<hid::SensorLayout>& sensor_layout() const { return sensor_; }

  static double field_heading(const hid::Reading& reading, const HidCompassConfig& config);

 private:
  hal::Result<hal::ConfigureReport> on_configure() override;
  hal::Result<void> on_start() override;
  hal::Result<void> on_stop() override;

  // Finds the device, reads its descriptor (hid_sensor) and opens it. Set-up time.
  hal::Result<void> attach();
  hal::Result<void> try_reopen(hal::Timestamp now);
  hal::Result<void> drain();
  std::optional<hid::Reading> decode(std::span<const std::uint8_t> report, hid::RejectReason* why) const;

  HidSystem& system_;
  const hal::Clock& clock_;
  HidCompassConfig config_;
  std::string selector_text_;  // config_.device.describe(), made once for the error paths
  std::unique_ptr<HidHandle> handle_;
  std::string path_;
  std::optional<hid::SensorLayout> sensor_;
  std::optional<hal::CompassSample> newest_;
  hid::RejectCounts rejected_;
  std::uint64_t accepted_ = 0;
  std::uint64_t missed_ = 0;
  std::optional<std::uint8_t> last_sequence_;
  std::optional<hid::RejectReason> last_reject_;
  hal::Timestamp started_;
  bool lost_ = false;
  hal::Timestamp next_reopen_;
  std::uint64_t reopens_ = 0;
  std::array<std::uint8_t, 256> report_{};
};

}  // namespace touchline::drivers
