#pragma once
// The deterministic cyclic executive.
//
// Schedule. One base period. A task runs when tick % divisor == offset; tasks with the
// same divisor and offset form a rate group. The counter tested wraps at the least common
// multiple of the divisors, so it never overflows and no phase drifts.
//
// Data. Tasks declare the channels they read and write (one writer per channel). Within a
// rate group, tasks run writer before reader; between groups, data moves by logical
// execution time (channel.hpp): a group reads its inputs at its release, and its outputs
// become visible to other groups at its deadline, its next release. A cycle within a
// group is an error; a loop between groups is not (LET delays it by a period).
//
// Threads. In virtual time every group runs on the calling thread. On the real clock a
// group placed `own` runs in a thread of its own, at a lower priority, and the tick thread
// keeps its period; because of LET the data flow is the same, so the trace hash equals
// the virtual run's when no deadline was missed.
//
// Overruns. An execution that has not finished by its deadline is an overrun, counted
// against the task that was running. Policy `skip`: the group's next release is skipped
// and its outputs are published one release late (readers see the old version until
// then). Policy `stop`: the safe-stop hook runs and run_ticks() returns false. So it does
// when a StopRequest (set_stop_request) is seen before a tick: a signal's way out. A late
// wake-up of the tick thread by a period or more skips the missed ticks (slips); there
// is no rush to catch up.
//
// Set-up (channels, tasks, load) allocates; run_ticks() does not.

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <semaphore>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "touchline/executive/channel.hpp"
#include "touchline/executive/realtime.hpp"
#include "touchline/executive/statistics.hpp"
#include "touchline/executive/stop_request.hpp"
#include "touchline/executive/trace_hash.hpp"
#include "touchline/hal/clock.hpp"

namespace touchline::executive {

// A schedule that cannot run: two writers of a channel, a cycle, a bad divisor.
class ScheduleError : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class OverrunPolicy : unsigned char { skip, stop };
enum class ThreadPlacement : unsigned char { tick, own };
std::string_view to_string(OverrunPolicy policy);
std::string_view to_string(ThreadPlacement placement);

struct TaskConfig {
  std::string name;
  std::uint32_t divisor = 1;  // runs every `divisor` base ticks
  std::uint32_t offset = 0;   // ... at ticks where tick % divisor == offset
  hal::Duration budget{0};    // declared execution time, checked against the period; 0 = none
  OverrunPolicy overrun = OverrunPolicy::skip;
  ThreadPlacement thread = ThreadPlacement::tick;  // all tasks of a group must agree
  // In virtual time, how long the task takes (to test overrun policies deterministically).
  hal::Duration injected_exec{0};
};

struct ExecutiveConfig {
  hal::Duration base_period = std::chrono::milliseconds(5);
  RealtimeSetup realtime{};
};

struct TaskStats {
  std::uint64_t releases = 0;
  std::uint64_t overruns = 0;          // executions that missed their deadline while this task ran
  std::uint64_t skipped_releases = 0;  // releases of its group skipped after an overrun
  std::uint64_t over_budget = 0;       // executions longer than the declared budget
  std::int64_t exec_ns_total = 0;      // measured on the CPU, in either time mode
  std::int64_t exec_ns_max = 0;
  std::int64_t exec_ns_last = 0;
  ExecHistogram exec_histogram;
  // On the real clock: from the group's release to the task's start (for a group in its
  // own thread, how long the lower priority kept it waiting).
  LatencyHistogram start_latency;

  double exec_us_mean() const {
    return releases ? static_cast<double>(exec_ns_total) / static_cast<double>(releases) / 1e3 : 0.0;
  }
};

struct TickContext {
  std::uint64_t tick = 0;   // the release tick, counted from the start, never wraps
  hal::Timestamp release;   // the release time
};

struct StopReason {
  enum class Cause : unsigned char { overrun, request };
  std::string task;    // overrun: the task whose overrun stopped the run
  std::uint64_t tick;  // overrun: the deadline it missed; request: the tick it was seen before
  Cause cause = Cause::overrun;
  int request_cause = 0;  // request: StopRequest::cause() (a signal number)
  // request: from the request to the safe stop's return, on CLOCK_MONOTONIC (also in
  // virtual time, where it is how long the program took to stop, not schedule time).
  std::int64_t request_to_safe_stop_ns = 0;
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
    return Reader<T>(&ch, &declare(task, ch.index(), false));
  }
  template <ChannelValue T>
  Writer<T> writes(TaskId task, Channel<T>& ch) {
    return Writer<T>(&ch, &declare(task, ch.index(), true));
  }

  // Runs on the tick thread when a task with policy `stop` overruns: wheels to zero,
  // servos hold.
  void set_safe_stop(std::function<void()> hook) { safe_stop_ = std::move(hook); }
  // Looked at before every tick (a load of an atomic): once requested, the running
  // executions finish, the safe-stop hook runs and run_ticks() returns false, with
  // stop_reason() saying so. Within one base period of the request, plus the time the
  // workers take to finish (at most 500 ms). Null: none (the default).
  void set_stop_request(const StopRequest* request) { stop_request_ = request; }
  // Told of overruns on the tick thread, throttled: a task's first overrun, then at most one
  // report per second of schedule time, with the count so far (what was not reported is in
  // the count). For a log line; it should not block.
  using OverrunLog = std::function<void(const std::string& task, std::uint64_t tick, std::uint64_t overruns)>;
  void set_overrun_log(OverrunLog log) { overrun_log_ = std::move(log); }
  // Runs on the tick thread after every tick, outside the schedule and the trace.
  void set_after_tick(std::function<void(const TickContext&)> hook) { after_tick_ = std::move(hook); }

  // Checks the schedule, forms the rate groups and fixes the order; throws ScheduleError
  // naming what is wrong.
  void load();

  // The time of tick 0, when the caller must line it up with something (the simulated
  // world's start). Before the first run_ticks(); without it, the first call's now().
  void set_start_time(hal::Timestamp start);

  // Runs `n` base ticks from where the last call stopped; the first call starts the
  // schedule (and the threads, on the real clock). Returns false when an overrun with
  // policy `stop` ended the run.
  bool run_ticks(std::uint64_t n);
  // Waits for every group's execution to finish and stops the threads. Called by the
  // destructor too.
  void shutdown();

  const ExecutiveConfig& config() const { return config_; }
  std::size_t task_count() const { return tasks_.size(); }
  const TaskConfig& task_config(TaskId id) const { return tasks_[id].config; }
  // Statistics and the trace are written by the worker threads while they run: read them
  // between run_ticks() calls in virtual time, or after shutdown() on the real clock.
  const TaskStats& task_stats(TaskId id) const { return tasks_[id].stats; }
  // Task ids in the order they run: by group (fastest first), then writer before reader.
  std::vector<TaskId> execution_order() const;
  std::size_t group_count() const { return groups_.size(); }
  std::uint64_t hyperperiod_ticks() const { return hyperperiod_; }
  std::uint64_t ticks_run() const { return ticks_run_; }
  std::uint64_t slips() const { return slips_; }
  std::uint64_t overruns() const;
  const LatencyHistogram& wakeup_latency() const { return wakeup_latency_; }
  const std::optional<StopReason>& stop_reason() const { return stop_reason_; }
  // Sum over groups of declared budgets / period.
  double budget_utilization() const;
  // Share of the elapsed ticks' time spent executing tasks, measured.
  double measured_utilization() const;
  // The data-flow hash: every group's trace, in group order.
  std::uint64_t trace_hash() const;
  std::string trace_hex() const;
  // Warnings from the real-time set-up (missing rights).
  const std::vector<std::string>& realtime_warnings() const { return realtime_warnings_; }

 private:
  static constexpr TaskId kNoTask = static_cast<TaskId>(-1);

  struct Task {
    TaskConfig config;
    std::function<void(const TickContext&)> step;
    std::vector<ChannelBinding*> reads;
    std::vector<ChannelBinding*> writes;
    std::size_t group = 0;
    TaskStats stats;
    std::uint64_t last_logged_tick = 0;
    bool logged = false;
  };

  enum class GroupState : unsigned char { idle, executed, running };

  struct Group {
    std::uint32_t divisor = 1;
    std::uint32_t offset = 0;
    ThreadPlacement thread = ThreadPlacement::tick;
    std::vector<TaskId> tasks;                  // in execution order
    std::vector<std::size_t> written_channels;  // published at the deadline
    std::vector<std::pair<std::size_t, std::size_t>> latches;  // (channel, slot) latched at release
    TraceHasher trace;
    std::uint64_t release_tick = 0;    // of the execution in progress or last done
    hal::Timestamp release_time;
    hal::Timestamp deadline;
    hal::Timestamp completion;         // when the last execution finished (logical or measured)
    std::vector<hal::Timestamp> task_end;  // per task of the last execution
    GroupState state = GroupState::idle;
    bool late = false;                 // the execution missed its deadline (already counted)
    bool release_now = false;          // decided in the first pass over a tick
    // Threaded groups only.
    std::unique_ptr<std::thread> worker;
    std::unique_ptr<std::binary_semaphore> go;
    std::atomic<bool> done{true};
    std::atomic<int> running_task{-1};
    std::atomic<bool> quit{false};
  };

  ChannelBinding& declare(TaskId task, std::size_t channel, bool write);
  void require_not_loaded(const char* what) const;
  void form_groups();
  void order_group(Group& group);
  void start_threads();
  bool process_tick(hal::Timestamp release);
  void stop_on_request(hal::Timestamp release);
  bool resolve(Group& g, hal::Timestamp release);  // true: release it now
  void release_group(Group& g, hal::Timestamp release);
  void execute_group(Group& g);                    // runs the tasks (inline or in the worker)
  void worker_loop(Group& g);
  void record_overrun(Group& g);
  bool wait_for_workers(hal::Duration limit);  // false when one is still running at the limit

  ExecutiveConfig config_;
  hal::Clock& clock_;
  std::vector<std::unique_ptr<ChannelBase>> channels_;
  std::vector<TaskId> channel_writer_;
  std::deque<ChannelBinding> bindings_;  // stable addresses
  std::vector<Task> tasks_;
  std::deque<Group> groups_;             // fastest first; stable addresses for the workers
  std::function<void()> safe_stop_;
  const StopRequest* stop_request_ = nullptr;
  std::function<void(const TickContext&)> after_tick_;
  OverrunLog overrun_log_;
  bool loaded_ = false;
  bool started_ = false;
  bool start_set_ = false;
  bool threaded_ = false;
  std::uint64_t hyperperiod_ = 1;
  std::uint64_t tick_in_cycle_ = 0;  // wraps at hyperperiod_
  std::uint64_t ticks_run_ = 0;
  std::uint64_t current_tick_ = 0;
  std::uint64_t slips_ = 0;
  hal::Timestamp start_;
  LatencyHistogram wakeup_latency_;
  std::optional<StopReason> stop_reason_;
  std::vector<std::string> realtime_warnings_;
  std::unique_ptr<IdleStateGuard> idle_guard_;
};

}  // namespace touchline::executive
