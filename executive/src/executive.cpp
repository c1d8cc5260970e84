#include "touchline/executive/executive.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <queue>
#include <sstream>

namespace touchline::executive {

Executive::Executive(ExecutiveConfig config, hal::Clock& clock) : config_(config), clock_(clock) {}
Executive::~Executive() = default;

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
  if (!step) throw ScheduleError("task '" + config.name + "' has no step function");
  tasks_.push_back(Task{std::move(config), std::move(step), {}, {}, {}});
  return tasks_.size() - 1;
}

void Executive::declare(TaskId task, std::size_t channel, bool write) {
  require_not_loaded(write ? "writes" : "reads");
  if (task >= tasks_.size()) throw ScheduleError("declaration for an unknown task id");
  auto& t = tasks_[task];
  if (write) {
    const TaskId other = channel_writer_[channel];
    if (other != kNoTask && other != task) {
      throw ScheduleError("channel '" + channels_[channel]->name() + "' has two writers: '" +
                          tasks_[other].config.name + "' and '" + t.config.name + "'");
    }
    channel_writer_[channel] = task;
    t.writes.push_back(channel);
  } else {
    t.reads.push_back(channel);
  }
}

namespace {
std::uint64_t checked_lcm(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t g = std::gcd(a, b);
  const std::uint64_t l = a / g * b;
  // A hyperperiod this long means divisors that share almost nothing; it would also
  // make the trace of one cycle meaningless. Refuse rather than wrap.
  if (l > (1ULL << 32)) throw ScheduleError("the divisors' least common multiple exceeds 2^32 ticks");
  return l;
}
}  // namespace

void Executive::load() {
  require_not_loaded("load");
  if (config_.base_period <= hal::Duration::zero()) throw ScheduleError("the base period must be positive");
  if (tasks_.empty()) throw ScheduleError("the schedule has no tasks");
  hyperperiod_ = 1;
  for (auto& t : tasks_) {
    const hal::Duration period = config_.base_period * t.config.divisor;
    if (t.config.budget == hal::Duration::zero()) t.config.budget = period;
    if (t.config.budget > period) {
      throw ScheduleError("task '" + t.config.name + "': budget " + std::to_string(t.config.budget.count() / 1000) +
                          " us exceeds its period " + std::to_string(period.count() / 1000) + " us");
    }
    hyperperiod_ = checked_lcm(hyperperiod_, t.config.divisor);
  }
  order_tasks();
  loaded_ = true;
}

// Kahn's algorithm over writer -> reader edges; among ready tasks the one declared first
// runs first, so the order is stable and readable. A task reading its own output is no
// edge (it sees its previous value).
void Executive::order_tasks() {
  const std::size_t n = tasks_.size();
  std::vector<std::vector<TaskId>> successors(n);
  std::vector<std::size_t> indegree(n, 0);
  for (TaskId r = 0; r < n; ++r) {
    for (std::size_t ch : tasks_[r].reads) {
      const TaskId w = channel_writer_[ch];
      if (w == kNoTask || w == r) continue;
      successors[w].push_back(r);
      ++indegree[r];
    }
  }
  std::priority_queue<TaskId, std::vector<TaskId>, std::greater<>> ready;
  for (TaskId i = 0; i < n; ++i)
    if (indegree[i] == 0) ready.push(i);
  order_.clear();
  while (!ready.empty()) {
    const TaskId t = ready.top();
    ready.pop();
    order_.push_back(t);
    for (TaskId s : successors[t])
      if (--indegree[s] == 0) ready.push(s);
  }
  if (order_.size() == n) return;

  // A cycle remains among the tasks with indegree > 0: walk back along writers from one
  // of them until a task repeats, and name the loop.
  TaskId start = 0;
  while (indegree[start] == 0) ++start;
  // path[k] reads channel via[k], written by path[k + 1] (or by path[first] for the last).
  std::vector<TaskId> path;
  std::vector<std::size_t> via;
  std::vector<int> seen(n, -1);
  TaskId cur = start;
  while (seen[cur] < 0) {
    seen[cur] = static_cast<int>(path.size());
    path.push_back(cur);
    for (std::size_t ch : tasks_[cur].reads) {
      const TaskId w = channel_writer_[ch];
      if (w != kNoTask && w != cur && indegree[w] > 0) {
        via.push_back(ch);
        cur = w;
        break;
      }
    }
  }
  // Print the loop writer -> reader, starting and ending at the task where it closed.
  const auto first = static_cast<std::size_t>(seen[cur]);
  std::ostringstream msg;
  msg << "tasks form a cycle: '" << tasks_[path[first]].config.name << "'";
  for (std::size_t i = path.size(); i-- > first;) {
    msg << " -(" << channels_[via[i]]->name() << ")-> '" << tasks_[path[i]].config.name << "'";
  }
  throw ScheduleError(msg.str());
}

void Executive::run_ticks(std::uint64_t n) {
  if (!loaded_) throw ScheduleError("run_ticks() before load()");
  if (!started_) {
    start_ = clock_.now();
    started_ = true;
  }
  const hal::Duration period = config_.base_period;
  const std::uint64_t end = ticks_run_ + n;
  while (ticks_run_ < end) {
    hal::Timestamp release = start_ + period * static_cast<std::int64_t>(ticks_run_);
    clock_.sleep_until(release);
    if (!clock_.is_virtual()) {
      // Woke a period or more late: skip the releases that passed rather than rush to
      // catch up, and count them. The phase of every rate group is kept.
      const hal::Duration late = clock_.now() - release;
      if (late >= period) {
        const auto skipped = static_cast<std::uint64_t>(late / period);
        slips_ += skipped;
        ticks_run_ += skipped;
        tick_in_cycle_ = (tick_in_cycle_ + skipped) % hyperperiod_;
        release = start_ + period * static_cast<std::int64_t>(ticks_run_);
        if (ticks_run_ >= end) break;
      }
    }
    current_tick_ = ticks_run_;
    const TickContext ctx{ticks_run_, release};
    for (TaskId id : order_) {
      Task& t = tasks_[id];
      if (tick_in_cycle_ % t.config.divisor != t.config.offset) continue;
      const auto begin = std::chrono::steady_clock::now();
      t.step(ctx);
      const std::int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                  std::chrono::steady_clock::now() - begin).count();
      ++t.stats.releases;
      t.stats.exec_ns_total += ns;
      t.stats.exec_ns_last = ns;
      t.stats.exec_ns_max = std::max(t.stats.exec_ns_max, ns);
      if (ns > t.config.budget.count()) ++t.stats.overruns;
    }
    if (after_tick_) after_tick_(ctx);
    ++ticks_run_;
    tick_in_cycle_ = (tick_in_cycle_ + 1) % hyperperiod_;
  }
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
    const hal::Duration budget = t.config.budget == hal::Duration::zero() ? period : t.config.budget;
    u += static_cast<double>(budget.count()) / static_cast<double>(period.count());
  }
  return u;
}

}  // namespace touchline::executive
