// The executive's own cost per task per tick: dispatch, channel writes and reads, LET
// publication and latching. Each case is a pair run in the same process:
//   <Case>/touchline  the tasks on the executive, in virtual time
//   <Case>/baseline   the same task bodies called in a plain loop on plain variables
// `make bench` runs them with repetitions and bench-compare reports the medians' difference
// per task per tick.

#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>

#include "touchline/executive/executive.hpp"
#include "touchline/executive/virtual_clock.hpp"

namespace ex = touchline::executive;
using namespace std::chrono_literals;

namespace {

constexpr int kTasks = 8;

// The work of one task: read a value, compute a little, write a value.
inline std::uint64_t task_body(std::uint64_t in, std::uint64_t tick) { return in * 6364136223846793005ULL + tick; }

// kTasks tasks in a chain, each reading the one before; `divisors` sets the rate groups.
void run_on_executive(benchmark::State& state, const std::array<std::uint32_t, kTasks>& divisors) {
  ex::VirtualClock clock;
  ex::Executive exec({1ms}, clock);
  std::array<ex::Channel<std::uint64_t>*, kTasks> channels{};
  for (int i = 0; i < kTasks; ++i) channels[i] = &exec.channel<std::uint64_t>("c" + std::to_string(i));
  std::array<ex::Reader<std::uint64_t>, kTasks> readers;
  std::array<ex::Writer<std::uint64_t>, kTasks> writers;
  for (int i = 0; i < kTasks; ++i) {
    const auto id = exec.add_task({"t" + std::to_string(i), divisors[i], 0}, [&, i](const ex::TickContext& c) {
      writers[i].write(task_body(readers[i].read().value, c.tick), c.release);
    });
    writers[i] = exec.writes(id, *channels[i]);
    readers[i] = exec.reads(id, *channels[i == 0 ? 0 : i - 1]);  // a chain; the first reads its own output
  }
  exec.load();
  std::uint64_t releases = 0;
  for (auto _ : state) {
    exec.run_ticks(1);
  }
  for (int i = 0; i < kTasks; ++i) releases += exec.task_stats(i).releases;
  benchmark::DoNotOptimize(channels[kTasks - 1]->peek().value);
  state.counters["ns_per_task_tick"] =
      benchmark::Counter(static_cast<double>(releases), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void run_plain_loop(benchmark::State& state, const std::array<std::uint32_t, kTasks>& divisors) {
  std::array<std::uint64_t, kTasks> values{};
  std::uint64_t tick = 0;
  std::uint64_t releases = 0;
  for (auto _ : state) {
    for (int i = 0; i < kTasks; ++i) {
      if (tick % divisors[i] != 0) continue;
      values[i] = task_body(values[i == 0 ? 0 : i - 1], tick);
      ++releases;
    }
    benchmark::DoNotOptimize(values);
    ++tick;
  }
  state.counters["ns_per_task_tick"] =
      benchmark::Counter(static_cast<double>(releases), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

constexpr std::array<std::uint32_t, kTasks> kOneGroup = {1, 1, 1, 1, 1, 1, 1, 1};
constexpr std::array<std::uint32_t, kTasks> kTwoGroups = {1, 1, 1, 1, 2, 2, 2, 2};

void BM_OneGroup_touchline(benchmark::State& s) { run_on_executive(s, kOneGroup); }
void BM_OneGroup_baseline(benchmark::State& s) { run_plain_loop(s, kOneGroup); }
void BM_TwoGroups_touchline(benchmark::State& s) { run_on_executive(s, kTwoGroups); }
void BM_TwoGroups_baseline(benchmark::State& s) { run_plain_loop(s, kTwoGroups); }

}  // namespace

BENCHMARK(BM_OneGroup_touchline)->Name("OneGroup/touchline")->UseRealTime();
BENCHMARK(BM_OneGroup_baseline)->Name("OneGroup/baseline")->UseRealTime();
BENCHMARK(BM_TwoGroups_touchline)->Name("TwoGroups/touchline")->UseRealTime();
BENCHMARK(BM_TwoGroups_baseline)->Name("TwoGroups/baseline")->UseRealTime();

BENCHMARK_MAIN();
