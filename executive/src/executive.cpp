#include "touchline/executive/executive.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <numeric>
#include <cstdio>
#include <queue>
#include <sstream>

#include "touchline/executive/logical_clock.hpp"

namespace touchline::executive {

std::string_view to_string(OverrunPolicy policy) { return policy == OverrunPolicy::skip ? "skip" : "stop"; }
std::string_view to_string(ThreadPlacement placement) { return placement == ThreadPlacement::tick ? "tick" : "own"; }

Executive::Executive(ExecutiveConfig config, hal::Clock& clock) : config_(std::move(config)), clock_(clock) {}

Executive::~Executive() { shutdown(); }

void Executive::require_not_loaded(const char* what) const {
  if (loaded_) throw ScheduleError(std::string(what) + "() after load(): the schedule is fixed once loaded");
}

TaskId Executive::add_task(TaskConfig config, std::function<void(const TickContext&)> step) {
  require_not_loaded("add_task");
  if (config.name.empty()) throw ScheduleError("a task needs a name");
  for (const auto& t : tasks_) {
    if (t.config.name == config.name) throw ScheduleError("two tasks are named '" + config.name + "'");
  }
  if (config.divisor == 0) throw ScheduleError("task '" + config.name + "': divisor must be at least 1");
  if (config.offset >= config.divisor) {
    throw ScheduleError("task '" + config.name + "': offset " + std::to_string(config.offset) +
                        " must be less than its divisor " + std::to_string(config.divisor));
  }
  if (config.budget < hal::Duration::zero() || config.injected_exec < hal::Duration::zero()) {
    throw ScheduleError("task '" + config.name + "': budget and injected execution time must not be negative");
  }
  if (!step) throw ScheduleError("task '" + config.name + "' has no step function");
  tasks_.push_back(Task{std::move(config), std::move(step), {}, {}, 0, {}});
  return tasks_.size() - 1;
}

ChannelBinding& Executive::declare(TaskId task, std::size_t channel, bool write) {
  require_not_loaded(write ? "writes" : "reads");
  if (task >= tasks_.size()) throw ScheduleError("declaration for an unknown task id");
  if (channel >= channels_.size()) throw ScheduleError("declaration of a channel of another executive");
  auto& t = tasks_[task];
  if (write) {
    const TaskId other = channel_writer_[channel];
    if (other != kNoTask && other != task) {
      throw ScheduleError("channel '" + channels_[channel]->name() + "' has two writers: '" +
                          tasks_[other].config.name + "' and '" + t.config.name + "'");
    }
    channel_writer_[channel] = task;
  }
  auto& b = bindings_.emplace_back();
  b.task = task;
  b.channel = channel;
  (write ? t.writes : t.reads).push_back(&b);
  return b;
}

namespace {
std::uint64_t checked_lcm(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t l = a / std::gcd(a, b) * b;
  // A hyperperiod this long means divisors that share almost nothing; refuse rather
  // than let the phase counter approach its limit.
  if (l > (1ULL << 32)) throw ScheduleError("the divisors' least common multiple exceeds 2^32 ticks");
  return l;
}

std::string group_name(std::uint32_t divisor, std::uint32_t offset) {
  return "rate group (divisor " + std::to_string(divisor) + ", offset " + std::to_string(offset) + ")";
}
}  // namespace

void Executive::load() {
  require_not_loaded("load");
  if (config_.base_period <= hal::Duration::zero()) throw ScheduleError("the base period must be positive");
  if (tasks_.empty()) throw ScheduleError("the schedule has no tasks");
  hyperperiod_ = 1;
  for (const auto& t : tasks_) hyperperiod_ = checked_lcm(hyperperiod_, t.config.divisor);
  form_groups();

  // Bind every read and write to its group's trace and release tick; a read from
  // another group gets a latch slot of its own in the channel.
  std::vector<std::size_t> latch_count(channels_.size(), 0);
  std::map<std::pair<std::size_t, std::size_t>, int> slot_of;  // (group, channel) -> slot
  for (auto& b : bindings_) {
    Group& g = groups_[tasks_[b.task].group];
    b.trace = &g.trace;
    b.release_tick = &g.release_tick;
  }
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    Group& g = groups_[gi];
    for (TaskId id : g.tasks) {
      for (ChannelBinding* b : tasks_[id].writes) {
        if (std::find(g.written_channels.begin(), g.written_channels.end(), b->channel) == g.written_channels.end()) {
          g.written_channels.push_back(b->channel);
        }
      }
      for (ChannelBinding* b : tasks_[id].reads) {
        const TaskId w = channel_writer_[b->channel];
        if (w != kNoTask && tasks_[w].group == gi) {
          b->latch = -1;  // same group: the writer ran earlier in this release
          continue;
        }
        auto [it, fresh] = slot_of.try_emplace({gi, b->channel}, static_cast<int>(latch_count[b->channel]));
        if (fresh) {
          ++latch_count[b->channel];
          g.latches.emplace_back(b->channel, static_cast<std::size_t>(it->second));
        }
        b->latch = it->second;
      }
    }
  }
  for (std::size_t c = 0; c < channels_.size(); ++c) channels_[c]->allocate_latches(latch_count[c]);
  for (auto& g : groups_) {
    order_group(g);
    g.task_end.assign(g.tasks.size(), hal::Timestamp{});
  }
  loaded_ = true;
}

void Executive::form_groups() {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<TaskId>> by_rate;
  for (TaskId i = 0; i < tasks_.size(); ++i) by_rate[{tasks_[i].config.divisor, tasks_[i].config.offset}].push_back(i);
  for (const auto& [rate, members] : by_rate) {
    Group& g = groups_.emplace_back();
    g.divisor = rate.first;
    g.offset = rate.second;
    g.thread = tasks_[members.front()].config.thread;
    g.tasks = members;
    const hal::Duration period = config_.base_period * g.divisor;
    hal::Duration budgets{0};
    std::string names;
    for (TaskId id : members) {
      const auto& c = tasks_[id].config;
      tasks_[id].group = groups_.size() - 1;
      if (c.thread != g.thread) {
        throw ScheduleError("tasks '" + tasks_[members.front()].config.name + "' and '" + c.name + "' share the " +
                            group_name(g.divisor, g.offset) + " but not its thread (" +
                            std::string(to_string(g.thread)) + " and " + std::string(to_string(c.thread)) + ")");
      }
      budgets += c.budget;
      names += (names.empty() ? "'" : ", '") + c.name + "'";
    }
    if (budgets > period) {
      throw ScheduleError("the " + group_name(g.divisor, g.offset) + " of " + names + " declares budgets of " +
                          std::to_string(budgets.count() / 1000) + " us, more than its period of " +
                          std::to_string(period.count() / 1000) + " us");
    }
  }
}

// Kahn's algorithm over writer -> reader edges inside the group; among ready tasks the one
// added first runs first. A task reading its own output is no edge (it sees its previous
// value); edges to other groups are none either (LET).
void Executive::order_group(Group& group) {
  const std::size_t n = group.tasks.size();
  std::map<TaskId, std::size_t> local;
  for (std::size_t i = 0; i < n; ++i) local[group.tasks[i]] = i;
  std::vector<std::vector<std::size_t>> successors(n);
  std::vector<std::size_t> indegree(n, 0);
  std::vector<std::vector<std::size_t>> via(n);  // channel of each incoming edge, for messages
  for (std::size_t r = 0; r < n; ++r) {
    for (const ChannelBinding* b : tasks_[group.tasks[r]].reads) {
      const TaskId w = channel_writer_[b->channel];
      auto it = local.find(w);
      if (w == kNoTask || it == local.end() || it->second == r) continue;
      successors[it->second].push_back(r);
      ++indegree[r];
    }
  }
  std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<>> ready;
  for (std::size_t i = 0; i < n; ++i)
    if (indegree[i] == 0) ready.push(i);
  std::vector<TaskId> order;
  while (!ready.empty()) {
    const std::size_t t = ready.top();
    ready.pop();
    order.push_back(group.tasks[t]);
    for (std::size_t s : successors[t])
      if (--indegree[s] == 0) ready.push(s);
  }
  if (order.size() == n) {
    group.tasks = std::move(order);
    return;
  }
  // A cycle remains among the tasks with indegree > 0: walk back along writers from one
  // of them until a task repeats, and name the loop. path[k] reads channel via_ch[k],
  // written by path[k + 1] (or by path[first] for the last).
  std::size_t cur = 0;
  while (indegree[cur] == 0) ++cur;
  std::vector<std::size_t> path;
  std::vector<std::size_t> via_ch;
  std::vector<int> seen(n, -1);
  while (seen[cur] < 0) {
    seen[cur] = static_cast<int>(path.size());
    path.push_back(cur);
    for (const ChannelBinding* b : tasks_[group.tasks[cur]].reads) {
      const TaskId w = channel_writer_[b->channel];
      auto it = local.find(w);
      if (w != kNoTask && it != local.end() && it->second != cur && indegree[it->second] > 0) {
        via_ch.push_back(b->channel);
        cur = it->second;
        break;
      }
    }
  }
  const auto first = static_cast<std::size_t>(seen[cur]);
  auto name = [&](std::size_t local_index) { return tasks_[group.tasks[local_index]].config.name; };
  std::ostringstream msg;
  msg << "tasks form a cycle: '" << name(path[first]) << "'";
  for (std::size_t i = path.size(); i-- > first;) {
    msg << " -(" << channels_[via_ch[i]]->name() << ")-> '" << name(path[i]) << "'";
  }
  throw ScheduleError(msg.str());
}

std::vector<TaskId> Executive::execution_order() const {
  std::vector<TaskId> out;
  for (const auto& g : groups_) out.insert(out.end(), g.tasks.begin(), g.tasks.end());
  return out;
}

void Executive::start_threads() {
  int drop = 1;
  for (auto& g : groups_) {
    if (g.thread != ThreadPlacement::own) continue;
    g.go = std::make_unique<std::binary_semaphore>(0);
    const int my_drop = drop++;
    g.worker = std::make_unique<std::thread>([this, &g] { worker_loop(g); });
    auto warnings = apply_to_thread(g.worker->native_handle(), config_.realtime, my_drop,
                                    tasks_[g.tasks.front()].config.name + " group");
    realtime_warnings_.insert(realtime_warnings_.end(), warnings.begin(), warnings.end());
  }
}

void Executive::worker_loop(Group& g) {
  // Without SCHED_FIFO the worker still yields to the tick thread: a higher nice value.
  if (config_.realtime.priority <= 0) lower_this_thread_priority(5 + static_cast<int>(g.divisor > 1));
  for (;;) {
    g.go->acquire();
    if (g.quit.load(std::memory_order_acquire)) return;
    execute_group(g);
    g.done.store(true, std::memory_order_release);
    g.done.notify_all();
  }
}

bool Executive::wait_for_workers(hal::Duration limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  for (auto& g : groups_) {
    if (!g.worker) continue;
    while (!g.done.load(std::memory_order_acquire)) {
      if (std::chrono::steady_clock::now() >= until) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  return true;
}

void Executive::shutdown() {
  if (threaded_ && !wait_for_workers(std::chrono::seconds(2))) {
    // A task that never returns cannot be stopped from outside; say which, then wait.
    for (const auto& g : groups_) {
      if (g.worker && !g.done.load(std::memory_order_acquire)) {
        const int r = g.running_task.load(std::memory_order_relaxed);
        std::fprintf(stderr, "touchline: task '%s' is still running 2 s after the end; waiting for it\n",
                     tasks_[g.tasks[r >= 0 ? static_cast<std::size_t>(r) : 0]].config.name.c_str());
      }
    }
  }
  for (auto& g : groups_) {
    if (!g.worker) continue;
    g.done.wait(false, std::memory_order_acquire);  // let a running execution finish
    g.quit.store(true, std::memory_order_release);
    g.go->release();
    g.worker->join();
    g.worker.reset();
  }
  threaded_ = false;
  idle_guard_.reset();
}

void Executive::set_start_time(hal::Timestamp start) {
  if (started_) throw ScheduleError("set_start_time() after the schedule started");
  start_ = start;
  start_set_ = true;
}

bool Executive::run_ticks(std::uint64_t n) {
  if (!loaded_) throw ScheduleError("run_ticks() before load()");
  if (stop_reason_) return false;
  if (!started_) {
    started_ = true;
    const auto& rt = config_.realtime;
    if (clock_.is_virtual() && (rt.priority > 0 || rt.lock_memory || rt.cpu >= 0 || rt.no_deep_idle)) {
      realtime_warnings_.push_back("real-time set-up is ignored in virtual time (add --realtime to pace on the clock)");
    }
    if (!clock_.is_virtual()) {
      auto w = apply_to_this_thread(config_.realtime, 0, "tick");
      realtime_warnings_.insert(realtime_warnings_.end(), w.begin(), w.end());
      w = lock_memory_if_asked(config_.realtime);
      realtime_warnings_.insert(realtime_warnings_.end(), w.begin(), w.end());
      idle_guard_ = std::make_unique<IdleStateGuard>(config_.realtime);
      realtime_warnings_.insert(realtime_warnings_.end(), idle_guard_->warnings().begin(), idle_guard_->warnings().end());
      threaded_ = std::any_of(groups_.begin(), groups_.end(),
                              [](const Group& g) { return g.thread == ThreadPlacement::own; });
      if (threaded_) start_threads();
    }
    if (!start_set_) start_ = clock_.now();
    for (auto& g : groups_) g.trace.set_epoch(start_);
  }
  const hal::Duration period = config_.base_period;
  const std::uint64_t end = ticks_run_ + n;
  while (ticks_run_ < end) {
    hal::Timestamp release = start_ + period * static_cast<std::int64_t>(ticks_run_);
    clock_.sleep_until(release);
    if (!clock_.is_virtual()) {
      const hal::Duration late = clock_.now() - release;
      wakeup_latency_.add(late.count());
      // Woke a period or more late: skip the releases that passed rather than rush to
      // catch up, and count them. The phase of every rate group is kept.
      if (late >= period) {
        const auto skipped = std::min(static_cast<std::uint64_t>(late / period), end - ticks_run_);
        slips_ += skipped;
        for (std::uint64_t k = 0; k < skipped; ++k) {  // the releases those ticks would have had
          const std::uint64_t phase = (tick_in_cycle_ + k) % hyperperiod_;
          for (const auto& g : groups_) {
            if (phase % g.divisor != g.offset) continue;
            for (TaskId id : g.tasks) ++tasks_[id].stats.skipped_releases;
          }
        }
        ticks_run_ += skipped;
        tick_in_cycle_ = (tick_in_cycle_ + skipped) % hyperperiod_;
        release = start_ + period * static_cast<std::int64_t>(ticks_run_);
        if (ticks_run_ >= end) break;
      }
    }
    if (stop_request_ != nullptr && stop_request_->requested()) {
      stop_on_request(release);
      return false;
    }
    if (!process_tick(release)) return false;
    ++ticks_run_;
    tick_in_cycle_ = (tick_in_cycle_ + 1) % hyperperiod_;
  }
  return true;
}

bool Executive::process_tick(hal::Timestamp release) {
  current_tick_ = ticks_run_;
  LogicalClock::enter_release(release);
  // First every due group's deadline (publish or detect an overrun), then every release,
  // so that a group released now latches what every group published now.
  for (auto& g : groups_) {
    g.release_now = tick_in_cycle_ % g.divisor == g.offset && resolve(g, release);
  }
  if (stop_reason_) {
    // The safe stop must be the last word to the devices: let running workers finish
    // first (bounded; a worker that never finishes is reported by shutdown()).
    wait_for_workers(std::chrono::milliseconds(500));
    if (safe_stop_) safe_stop_();
    LogicalClock::leave_release();
    return false;
  }
  for (auto& g : groups_) {
    if (g.release_now) release_group(g, release);
  }
  if (after_tick_) after_tick_(TickContext{ticks_run_, release});
  LogicalClock::leave_release();
  return true;
}

// The same way out as an overrun's with policy `stop`, at the release of a tick that
// does not run: the devices see the safe stop at that tick's logical time.
void Executive::stop_on_request(hal::Timestamp release) {
  current_tick_ = ticks_run_;
  LogicalClock::enter_release(release);
  wait_for_workers(std::chrono::milliseconds(500));
  if (safe_stop_) safe_stop_();
  LogicalClock::leave_release();
  const std::int64_t done = StopRequest::monotonic_ns();
  stop_reason_ = StopReason{{}, current_tick_, StopReason::Cause::request, stop_request_->cause(),
                            done - stop_request_->requested_at_ns()};
}

// At a release of `g`: is its last execution finished by now? If so its outputs are
// published (its deadline is now) and it is released again. If not, that is an overrun
// (counted once per execution) and this release is skipped.
bool Executive::resolve(Group& g, hal::Timestamp release) {
  if (g.state == GroupState::idle) return true;
  bool finished = true;
  if (g.state == GroupState::running) {
    finished = g.done.load(std::memory_order_acquire);
    if (finished) g.state = GroupState::executed;  // the worker wrote completion before done
  }
  finished = finished && g.completion <= release;
  if (!finished || g.completion > g.deadline) {
    if (!g.late) record_overrun(g);
    g.late = true;
  }
  if (!finished) {
    for (TaskId id : g.tasks) ++tasks_[id].stats.skipped_releases;
    return false;
  }
  for (std::size_t ch : g.written_channels) channels_[ch]->publish();
  g.state = GroupState::idle;
  g.late = false;
  return true;
}

void Executive::record_overrun(Group& g) {
  // The task that was running at the deadline: the first to end after it, or the one the
  // worker is in now.
  std::size_t culprit = g.tasks.size() - 1;
  if (g.state == GroupState::running) {
    const int r = g.running_task.load(std::memory_order_relaxed);
    if (r >= 0) culprit = static_cast<std::size_t>(r);
  } else {
    for (std::size_t i = 0; i < g.tasks.size(); ++i) {
      if (g.task_end[i] > g.deadline) {
        culprit = i;
        break;
      }
    }
  }
  Task& t = tasks_[g.tasks[culprit]];
  ++t.stats.overruns;
  const auto ticks_per_second =
      static_cast<std::uint64_t>(std::max<std::int64_t>(1, std::chrono::seconds(1) / config_.base_period));
  if (overrun_log_ && (!t.logged || current_tick_ - t.last_logged_tick >= ticks_per_second)) {
    t.logged = true;
    t.last_logged_tick = current_tick_;
    overrun_log_(t.config.name, current_tick_, t.stats.overruns);
  }
  if (t.config.overrun == OverrunPolicy::stop && !stop_reason_) {
    stop_reason_ = StopReason{t.config.name, current_tick_, StopReason::Cause::overrun, 0, 0};
  }
}

void Executive::release_group(Group& g, hal::Timestamp release) {
  for (const auto& [ch, slot] : g.latches) channels_[ch]->latch(slot);
  g.release_tick = ticks_run_;
  g.release_time = release;
  g.deadline = release + config_.base_period * g.divisor;
  if (threaded_ && g.thread == ThreadPlacement::own) {
    g.state = GroupState::running;
    g.done.store(false, std::memory_order_relaxed);
    g.running_task.store(0, std::memory_order_relaxed);  // an overrun before it starts is its first task's
    g.go->release();
    return;
  }
  execute_group(g);
  g.state = GroupState::executed;
}

void Executive::execute_group(Group& g) {
  LogicalClock::enter_release(g.release_time);
  const TickContext ctx{g.release_tick, g.release_time};
  const bool logical = clock_.is_virtual();
  hal::Timestamp logical_end = g.release_time;
  for (std::size_t i = 0; i < g.tasks.size(); ++i) {
    Task& t = tasks_[g.tasks[i]];
    g.running_task.store(static_cast<int>(i), std::memory_order_relaxed);
    if (!logical) t.stats.start_latency.add((clock_.now() - g.release_time).count());
    const auto begin = std::chrono::steady_clock::now();
    t.step(ctx);
    const std::int64_t ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - begin).count();
    auto& s = t.stats;
    ++s.releases;
    s.exec_ns_total += ns;
    s.exec_ns_last = ns;
    s.exec_ns_max = std::max(s.exec_ns_max, ns);
    s.exec_histogram.add(ns);
    if (t.config.budget > hal::Duration::zero() && ns > t.config.budget.count()) ++s.over_budget;
    // In virtual time a task takes its injected execution time; on the real clock, what
    // it took.
    logical_end += t.config.injected_exec;
    g.task_end[i] = logical ? logical_end : clock_.now();
  }
  g.completion = logical ? logical_end : clock_.now();
  LogicalClock::leave_release();
}

std::uint64_t Executive::overruns() const {
  std::uint64_t total = 0;
  for (const auto& t : tasks_) total += t.stats.overruns;
  return total;
}

double Executive::measured_utilization() const {
  if (ticks_run_ == 0) return 0.0;
  std::int64_t busy = 0;
  for (const auto& t : tasks_) busy += t.stats.exec_ns_total;
  return static_cast<double>(busy) / (static_cast<double>(config_.base_period.count()) * static_cast<double>(ticks_run_));
}

double Executive::budget_utilization() const {
  double u = 0.0;
  for (const auto& t : tasks_) {
    const hal::Duration period = config_.base_period * t.config.divisor;
    u += static_cast<double>(t.config.budget.count()) / static_cast<double>(period.count());
  }
  return u;
}

std::uint64_t Executive::trace_hash() const {
  TraceHasher combined;
  for (const auto& g : groups_) {
    hash_append(combined, g.divisor);
    hash_append(combined, g.offset);
    hash_append(combined, g.trace.value());
  }
  return combined.value();
}

std::string Executive::trace_hex() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(trace_hash()));
  return buf;
}

}  // namespace touchline::executive
