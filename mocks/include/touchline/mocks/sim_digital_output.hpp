#pragma once
// A simulated output line (roller, kicker, LED): remembers its level and when it
// changed, for tests and the run summary.

#include <functional>

#include "touchline/hal/clock.hpp"
#include "touchline/hal/digital_io.hpp"

namespace touchline::mocks {

class SimDigitalOutput final : public hal::DigitalOutput {
 public:
  // `on_change` (optional) tells the simulated world, e.g. the roller grips the ball.
  SimDigitalOutput(std::string name, const hal::Clock& clock,
                   std::function<void(hal::Timestamp, bool)> on_change = {})
      : DigitalOutput(std::move(name)), clock_(clock), on_change_(std::move(on_change)) {}

  hal::Result<void> write(bool active) override;
  bool commanded() const override { return level_; }
  std::uint64_t changes() const { return changes_; }
  hal::Timestamp last_change() const { return last_change_; }

 private:
  hal::Result<hal::ConfigureReport> on_configure() override { return hal::ConfigureReport::valid(); }
  hal::Result<void> on_start() override { return hal::ok(); }
  hal::Result<void> on_stop() override;

  void set(bool level);

  const hal::Clock& clock_;
  std::function<void(hal::Timestamp, bool)> on_change_;
  bool level_ = false;
  std::uint64_t changes_ = 0;
  hal::Timestamp last_change_;
};

}  // namespace touchline::mocks
