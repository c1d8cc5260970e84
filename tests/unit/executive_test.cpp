// The skeleton executive: release pattern, ordering from declarations, load-time errors,
// the trace hash, and time in virtual and real mode.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/executive/executive.hpp"
#include "touchline/executive/virtual_clock.hpp"

namespace ex = touchline::executive;
namespace hal = touchline::hal;
using namespace std::chrono_literals;

namespace {
ex::ExecutiveConfig five_ms() { return {5ms}; }
}  // namespace

TEST(Executive, RunsEachTaskAtItsDivisorAndOffset) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  std::vector<std::uint64_t> fast, slow;
  exec.add_task({"fast", 1, 0}, [&](const ex::TickContext& c) { fast.push_back(c.tick); });
  exec.add_task({"slow", 4, 2}, [&](const ex::TickContext& c) { slow.push_back(c.tick); });
  exec.load();
  exec.run_ticks(12);
  EXPECT_EQ(fast.size(), 12u);
  EXPECT_EQ(slow, (std::vector<std::uint64_t>{2, 6, 10}));
  EXPECT_EQ(exec.task_stats(1).releases, 3u);
  EXPECT_EQ(exec.hyperperiod_ticks(), 4u);
}

TEST(Executive, HyperperiodIsTheLcmOfTheDivisors) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto nop = [](const ex::TickContext&) {};
  exec.add_task({"a", 4, 0}, nop);
  exec.add_task({"b", 6, 0}, nop);
  exec.add_task({"c", 13, 0}, nop);
  exec.load();
  EXPECT_EQ(exec.hyperperiod_ticks(), 156u);
}

TEST(Executive, ThePhaseSurvivesTheWrapOfTheTickCounter) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  std::vector<std::uint64_t> b_ticks;
  exec.add_task({"a", 2, 0}, [](const ex::TickContext&) {});
  exec.add_task({"b", 3, 1}, [&](const ex::TickContext& c) { b_ticks.push_back(c.tick); });
  exec.load();
  exec.run_ticks(20);  // wraps at 6 three times
  for (auto t : b_ticks) EXPECT_EQ(t % 3, 1u) << t;
  EXPECT_EQ(b_ticks.size(), 7u);  // 1, 4, 7, 10, 13, 16, 19
}

TEST(Executive, VirtualTimeAdvancesByTheBasePeriod) {
  ex::VirtualClock clock(hal::Timestamp::from_ns(1'000));
  ex::Executive exec(five_ms(), clock);
  std::vector<std::int64_t> releases;
  exec.add_task({"t", 2, 1}, [&](const ex::TickContext& c) {
    releases.push_back(c.release.ns);
    EXPECT_EQ(clock.now(), c.release);
  });
  exec.load();
  exec.run_ticks(6);
  EXPECT_EQ(releases, (std::vector<std::int64_t>{1'000 + 5'000'000, 1'000 + 15'000'000, 1'000 + 25'000'000}));
}

TEST(Executive, AWriterRunsBeforeItsReadersWhateverTheOrderOfDeclaration) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& ch = exec.channel<double>("pose");
  std::vector<std::string> order;
  ex::Reader<double> reader;
  ex::Writer<double> writer;
  std::uint64_t seen_version = 0;
  const auto r = exec.add_task({"reader", 1, 0}, [&](const ex::TickContext&) {
    order.push_back("reader");
    seen_version = reader.read().version;
  });
  const auto w = exec.add_task({"writer", 1, 0}, [&](const ex::TickContext& c) {
    order.push_back("writer");
    writer.write(1.0, c.release);
  });
  reader = exec.reads(r, ch);
  writer = exec.writes(w, ch);
  exec.load();
  exec.run_ticks(1);
  EXPECT_EQ(order, (std::vector<std::string>{"writer", "reader"}));
  EXPECT_EQ(seen_version, 1u);  // saw this tick's value
}

TEST(Executive, ReadersSeeValueVersionAndCaptureStamp) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& ch = exec.channel<int>("count");
  ex::Writer<int> writer;
  ex::Reader<int> reader;
  std::vector<ex::Sample<int>> seen;
  const auto w = exec.add_task({"w", 2, 0}, [&](const ex::TickContext& c) {
    writer.write(static_cast<int>(c.tick), c.release - 1ms);
  });
  const auto r = exec.add_task({"r", 1, 0}, [&](const ex::TickContext&) { seen.push_back(reader.read()); });
  writer = exec.writes(w, ch);
  reader = exec.reads(r, ch);
  exec.load();
  exec.run_ticks(4);
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_EQ(seen[1].value, 0);
  EXPECT_EQ(seen[1].version, 1u);
  EXPECT_EQ(seen[2].value, 2);
  EXPECT_EQ(seen[2].version, 2u);
  EXPECT_EQ(seen[3].stamp.ns, 10'000'000 - 1'000'000);  // written at tick 2 (10 ms), captured 1 ms before
}

TEST(Executive, TwoWritersOfAChannelAreAnErrorNamingBoth) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& ch = exec.channel<int>("wheel_command");
  auto nop = [](const ex::TickContext&) {};
  const auto a = exec.add_task({"motion", 1, 0}, nop);
  const auto b = exec.add_task({"kicker", 1, 0}, nop);
  (void)exec.writes(a, ch);
  try {
    (void)exec.writes(b, ch);
    FAIL() << "expected a ScheduleError";
  } catch (const ex::ScheduleError& e) {
    EXPECT_STREQ(e.what(), "channel 'wheel_command' has two writers: 'motion' and 'kicker'");
  }
}

TEST(Executive, ACycleIsAnErrorNamingItsTasks) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& x = exec.channel<int>("x");
  auto& y = exec.channel<int>("y");
  auto nop = [](const ex::TickContext&) {};
  const auto src = exec.add_task({"source", 1, 0}, nop);
  const auto a = exec.add_task({"alpha", 1, 0}, nop);
  const auto b = exec.add_task({"beta", 1, 0}, nop);
  auto& z = exec.channel<int>("z");
  (void)exec.writes(src, z);
  (void)exec.reads(a, z);
  (void)exec.writes(a, x);
  (void)exec.reads(b, x);
  (void)exec.writes(b, y);
  (void)exec.reads(a, y);
  try {
    exec.load();
    FAIL() << "expected a ScheduleError";
  } catch (const ex::ScheduleError& e) {
    EXPECT_STREQ(e.what(), "tasks form a cycle: 'alpha' -(x)-> 'beta' -(y)-> 'alpha'");
  }
}

TEST(Executive, ATaskMayReadItsOwnOutput) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& ch = exec.channel<int>("state");
  ex::Reader<int> r;
  ex::Writer<int> w;
  const auto t = exec.add_task({"filter", 1, 0}, [&](const ex::TickContext& c) { w.write(r.read().value + 1, c.release); });
  r = exec.reads(t, ch);
  w = exec.writes(t, ch);
  exec.load();
  exec.run_ticks(5);
  EXPECT_EQ(ch.peek().value, 5);
}

TEST(Executive, BadTaskConfigurationsAreRejected) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto nop = [](const ex::TickContext&) {};
  EXPECT_THROW(exec.add_task({"zero", 0, 0}, nop), ex::ScheduleError);
  try {
    exec.add_task({"vision", 13, 13}, nop);
    FAIL();
  } catch (const ex::ScheduleError& e) {
    EXPECT_STREQ(e.what(), "task 'vision': offset 13 must be less than its divisor 13");
  }
  exec.add_task({"odometry", 1, 0}, nop);
  EXPECT_THROW(exec.add_task({"odometry", 2, 0}, nop), ex::ScheduleError);
  exec.add_task({"slow", 2, 0, 11ms}, nop);
  try {
    exec.load();
    FAIL();
  } catch (const ex::ScheduleError& e) {
    EXPECT_STREQ(e.what(), "task 'slow': budget 11000 us exceeds its period 10000 us");
  }
}

TEST(Executive, NothingChangesAfterLoad) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  exec.add_task({"a", 1, 0}, [](const ex::TickContext&) {});
  exec.load();
  EXPECT_THROW(exec.add_task({"b", 1, 0}, [](const ex::TickContext&) {}), ex::ScheduleError);
  EXPECT_THROW(exec.channel<int>("late"), ex::ScheduleError);
}

TEST(Executive, CountsABudgetOverrun) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  touchline::drivers::MonotonicClock real;
  exec.add_task({"slow", 1, 0, 100us}, [&](const ex::TickContext& c) {
    if (c.tick == 1) real.sleep_until(real.now() + 2ms);  // way past its 100 us
  });
  exec.load();
  exec.run_ticks(3);
  EXPECT_EQ(exec.task_stats(0).overruns, 1u);
  EXPECT_GE(exec.task_stats(0).exec_ns_max, 2'000'000);
  EXPECT_EQ(exec.overruns(), 1u);
}

namespace {
// A small pipeline whose trace depends on `gain`.
std::string trace_of(double gain, std::uint64_t ticks = 50) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& a = exec.channel<double>("a");
  auto& b = exec.channel<double>("b");
  ex::Writer<double> wa, wb;
  ex::Reader<double> ra;
  const auto p = exec.add_task({"produce", 1, 0},
                               [&](const ex::TickContext& c) { wa.write(gain * static_cast<double>(c.tick), c.release); });
  const auto q = exec.add_task({"consume", 3, 1}, [&](const ex::TickContext& c) { wb.write(ra.read().value * 2, c.release); });
  wa = exec.writes(p, a);
  ra = exec.reads(q, a);
  wb = exec.writes(q, b);
  exec.load();
  exec.run_ticks(ticks);
  return exec.trace().hex();
}
}  // namespace

TEST(Executive, TheTraceHashIsRepeatableAndSensitive) {
  EXPECT_EQ(trace_of(1.5), trace_of(1.5));
  EXPECT_NE(trace_of(1.5), trace_of(1.5000001));
  EXPECT_NE(trace_of(1.5, 50), trace_of(1.5, 51));
  EXPECT_EQ(trace_of(1.5).size(), 16u);
}

TEST(Executive, RealTimeKeepsAnAbsoluteSchedule) {
  touchline::drivers::MonotonicClock clock;
  ex::Executive exec({2ms}, clock);
  std::vector<hal::Timestamp> wakes;
  exec.add_task({"t", 1, 0}, [&](const ex::TickContext&) { wakes.push_back(clock.now()); });
  exec.load();
  const auto begin = clock.now();
  exec.run_ticks(10);
  const auto elapsed = clock.now() - begin;
  // 10 ticks start at 0, 2, ..., 18 ms: at least 18 ms pass; a shared machine may add
  // some lateness but never a drift that grows per tick (relative sleeps would).
  EXPECT_GE(elapsed, 18ms);
  EXPECT_LT(elapsed, 18ms + 50ms);
  EXPECT_EQ(wakes.size() + exec.slips(), 10u);
}
