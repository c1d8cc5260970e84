#include "touchline/mocks/sim_digital_output.hpp"

namespace touchline::mocks {

void SimDigitalOutput::set(bool level) {
  if (level == level_) return;
  level_ = level;
  ++changes_;
  last_change_ = clock_.now();
  if (on_change_) on_change_(last_change_, level);
}

hal::Result<void> SimDigitalOutput::write(bool active) {
  if (auto started = require_active(); !started) return started;
  set(active);
  return track(hal::ok());
}

hal::Result<void> SimDigitalOutput::on_stop() {
  set(false);  // an output is off when its device stops: a roller must not keep spinning
  return hal::ok();
}

}  // namespace touchline::mocks
