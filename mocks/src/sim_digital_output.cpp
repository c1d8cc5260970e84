#include "touchline/mocks/sim_digital_output.hpp"

namespace touchline::mocks {

hal::Result<void> SimDigitalOutput::write(bool active) {
  if (auto started = require_active(); !started) return started;
  if (active != level_) {
    level_ = active;
    ++changes_;
    last_change_ = clock_.now();
  }
  return track(hal::ok());
}

hal::Result<void> SimDigitalOutput::on_stop() {
  // An output is off when its device stops: a roller must not keep spinning.
  if (level_) {
    level_ = false;
    ++changes_;
    last_change_ = clock_.now();
  }
  return hal::ok();
}

}  // namespace touchline::mocks
