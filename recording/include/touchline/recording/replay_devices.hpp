#pragma once
// Replay devices: the HAL interfaces again, answering each call with the next record of
// their device in a log: the recorded result, or the recorded error. A call must be the
// one recorded, at the recorded time, with the recorded arguments (a wheel speed the
// software commands is checked as much as an input it reads); the first call that is
// not is the replay's divergence, reported with both sides, and from then on every
// replay device fails its calls (ErrorCode::io): what follows is no longer a replay.

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "touchline/hal/clock.hpp"
#include "touchline/hal/device.hpp"
#include "touchline/recording/log_file.hpp"

namespace touchline::recording {

class ReplaySession {
 public:
  explicit ReplaySession(const LogFile& log) : log_(log) {}

  // The replay device of `role`, answering on `clock` (the robot's logical clock). Throws
  // LogError when the log has no such device.
  std::unique_ptr<hal::Device> make_device(const std::string& role, const hal::Clock& clock);
  // Tick 0 of the replay: the log's times are relative to it.
  void begin(hal::Timestamp t0) { t0_ = t0; }
  hal::Timestamp t0() const { return t0_; }
  const LogFile& log() const { return log_; }

  // The first divergence, "role: ..." with the time, the record and what differed.
  std::optional<std::string> divergence() const;
  bool diverged() const { return diverged_.load(std::memory_order_acquire); }
  void diverge(const std::string& what);  // keeps the first; thread-safe

 private:
  const LogFile& log_;
  hal::Timestamp t0_;
  std::atomic<bool> diverged_{false};
  mutable std::mutex mutex_;
  std::optional<std::string> divergence_;
};

}  // namespace touchline::recording
