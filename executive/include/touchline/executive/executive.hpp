#pragma once
// The cyclic executive. One base period; each task runs when
//   tick % divisor == offset
// and the tick counter wraps at the least common multiple of the divisors, so it never
// overflows and the phase of every rate group is exact. Within a tick, tasks run in an
// order derived from their declared channels (a writer before its readers), fixed when
// the schedule loads.
//
// Time comes from a hal::Clock: the VirtualClock steps the schedule as fast as the CPU
// allows; the real clock sleeps to absolute release times. The loop is the same code.
//
// Set-up (channels, tasks, load) allocates; run_ticks() does not.

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "touchline/executive/channel.hpp"
#include "touchline/executive/trace_hash.hpp"
#include "touchline/hal/clock.hpp"

namespace touchline::executive {

// A schedule that cannot run: two writers of a channel, a cycle, a bad divisor.
class ScheduleError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct TaskConfig {
  std::string name;
  std::uint32_t divisor = 1;  // runs every `divisor` base ticks
  std::uint32_t offset = 0;   // ... at ticks where tick % divisor == offset
  hal::Duration budget{0};    // execution time allowed; 0 means the task's period
};

struct ExecutiveConfig {
  hal::Duration base_period = std::chrono::milliseconds(5);
};

struct TaskStats {
  std::uint64_t releases = 0;
  std::uint64_t overruns = 0;  // releases whose execution took longer than the budget
  std::int64_t exec_ns_total = 0;
  std::int64_t exec_ns_max = 0;
  std::int64_t exec_ns_last = 0;

  double exec_us_mean() const {
    return releases ? static_cast<double>(exec_ns_total) / static_cast<double>(releases) / 1e3 : 0.0;
  }
};

// What a task's step function is told about the release it runs in.
struct TickContext {
  std::uint64_t tick = 0;   // ticks since start, never wraps (2^64 ticks of 1 us is 584,000 years)
  hal::Timestamp release;   // the release time of this tick
};

using TaskId = std::size_t;

class Executive {
 public:
  Executive(ExecutiveConfig config, hal::Clock& clock);
  ~Executive();
  Executive(const Executive&) = delete;
  Executive& operator=(const Executive&) = delete;

  template <ChannelValue T>
  Channel<T>& channel(const std::string& name) {
    require_not_loaded("channel");
    auto owned = std::make_unique<Channel<T>>(name, channels_.size());
    auto& ref = *owned;
    channels_.push_back(std::move(owned));
    channel_writer_.push_back(kNoTask);
    return ref;
  }

  TaskId add_task(TaskConfig config, std::function<void(const TickContext&)> step);

  template <ChannelValue T>
  Reader<T> reads(TaskId task, Channel<T>& ch) {
    declare(task, ch.index(), false);
    return Reader<T>(this, &ch, task);
  }
  template <ChannelValue T>
  Writer<T> writes(TaskId task, Channel<T>& ch) {
    declare(task, ch.index(), true);
    return Writer<T>(this, &ch, task);
  }

  // Checks the schedule and fixes the order; throws ScheduleError naming what is wrong.
  void load();

  // Runs `n` base ticks from where the last call stopped. The first call starts the
  // schedule at the clock's current time.
  void run_ticks(std::uint64_t n);

  // Called after every tick, outside the schedule and the trace (ground-truth monitors).
  void set_after_tick(std::function<void(const TickContext&)> hook) { after_tick_ = std::move(hook); }

  const ExecutiveConfig& config() const { return config_; }
  std::size_t task_count() const { return tasks_.size(); }
  const TaskConfig& task_config(TaskId id) const { return tasks_[id].config; }
  const TaskStats& task_stats(TaskId id) const { return tasks_[id].stats; }
  // Task ids in the order they run within a tick.
  const std::vector<TaskId>& execution_order() const { return order_; }
  std::uint64_t hyperperiod_ticks() const { return hyperperiod_; }
  std::uint64_t ticks_run() const { return ticks_run_; }
  // Ticks whose release found the previous tick still running (real time only).
  std::uint64_t slips() const { return slips_; }
  std::uint64_t overruns() const;
  // Sum over tasks of budget / period: what the schedule claims at most.
  double budget_utilization() const;
  // Share of the elapsed ticks' time spent executing tasks, measured.
  double measured_utilization() const;
  const TraceHasher& trace() const { return trace_; }

 private:
  template <ChannelValue U> friend class Reader;
  template <ChannelValue U> friend class Writer;
  static constexpr TaskId kNoTask = static_cast<TaskId>(-1);

  struct Task {
    TaskConfig config;
    std::function<void(const TickContext&)> step;
    std::vector<std::size_t> reads;
    std::vector<std::size_t> writes;
    TaskStats stats;
  };

  void declare(TaskId task, std::size_t channel, bool write);
  void require_not_loaded(const char* what) const;
  void order_tasks();

  template <class T>
  void trace_read(std::size_t task, const Channel<T>& ch) {
    hash_append(trace_, current_tick_);
    hash_append(trace_, task);
    hash_append(trace_, ch.index());
    hash_append(trace_, ch.sample_.version);
  }
  template <class T>
  void trace_write(std::size_t task, const Channel<T>& ch) {
    trace_read(task, ch);
    hash_append(trace_, ch.sample_.stamp.ns);
    hash_append(trace_, ch.sample_.value);
  }

  ExecutiveConfig config_;
  hal::Clock& clock_;
  std::vector<std::unique_ptr<ChannelBase>> channels_;
  std::vector<TaskId> channel_writer_;
  std::vector<Task> tasks_;
  std::vector<TaskId> order_;
  std::function<void(const TickContext&)> after_tick_;
  TraceHasher trace_;
  bool loaded_ = false;
  bool started_ = false;
  std::uint64_t hyperperiod_ = 1;
  std::uint64_t tick_in_cycle_ = 0;  // wraps at hyperperiod_
  std::uint64_t ticks_run_ = 0;
  std::uint64_t current_tick_ = 0;
  std::uint64_t slips_ = 0;
  hal::Timestamp start_;
};

template <ChannelValue T>
const Sample<T>& Reader<T>::read() const {
  exec_->trace_read(task_, *channel_);
  return channel_->sample_;
}

template <ChannelValue T>
void Writer<T>::write(const T& value, hal::Timestamp capture_stamp) {
  auto& s = channel_->sample_;
  s.value = value;
  s.stamp = capture_stamp;
  ++s.version;
  exec_->trace_write(task_, *channel_);
}

}  // namespace touchline::executive
