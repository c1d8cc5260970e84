// The skeleton executive: release pattern, ordering from declarations, load-time errors,
// the trace hash, and time in virtual and real mode.

#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <string>
#include <vector>

#include <thread>

#include "touchline/drivers/monotonic_clock.hpp"
#include "touchline/executive/logical_clock.hpp"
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
  ex::VirtualClock clock(hal::Timestamp::from_ns(100'000'000));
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
  exec.run_ticks(6);
  ASSERT_EQ(seen.size(), 6u);
  // w's output of tick 0 becomes visible at its deadline, tick 2 (LET), and stays until tick 4.
  EXPECT_EQ(seen[0].version, 0u);
  EXPECT_EQ(seen[1].version, 0u);
  EXPECT_EQ(seen[2].value, 0);
  EXPECT_EQ(seen[2].version, 1u);
  EXPECT_EQ(seen[3].version, 1u);
  EXPECT_EQ(seen[4].value, 2);
  EXPECT_EQ(seen[4].version, 2u);
  EXPECT_EQ(seen[4].stamp.ns, 100'000'000 + 10'000'000 - 1'000'000);  // tick 2 at 10 ms, captured 1 ms before
}

TEST(Executive, ASlowGroupsOutputIsInvisibleToTheFastGroupUntilItsDeadline) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& percept = exec.channel<int>("ball_percept");
  ex::Writer<int> vision_out;
  ex::Reader<int> odometry_in;
  std::vector<std::uint64_t> versions;
  const auto vision = exec.add_task({"vision", 13, 0}, [&](const ex::TickContext& c) {
    vision_out.write(static_cast<int>(c.tick), c.release);
  });
  const auto odometry = exec.add_task({"odometry", 1, 0}, [&](const ex::TickContext&) {
    versions.push_back(odometry_in.read().version);
  });
  vision_out = exec.writes(vision, percept);
  odometry_in = exec.reads(odometry, percept);
  exec.load();
  exec.run_ticks(27);
  // Written at tick 0 (and 13, 26); seen from tick 13 (and 26) on, never earlier.
  for (std::size_t t = 0; t < 27; ++t) {
    const std::uint64_t expected = t < 13 ? 0 : (t < 26 ? 1 : 2);
    EXPECT_EQ(versions[t], expected) << "tick " << t;
  }
}

TEST(Executive, ALoopBetweenRateGroupsIsAllowed) {
  // The head tracks the ball that vision sees, and vision reads the head's angles: a loop,
  // but between two groups, so LET delays it by a period and it has an order.
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto& ball = exec.channel<double>("ball");
  auto& head = exec.channel<double>("head");
  ex::Writer<double> ball_out, head_out;
  ex::Reader<double> ball_in, head_in;
  const auto vision = exec.add_task({"vision", 4, 0}, [&](const ex::TickContext& c) {
    ball_out.write(head_in.read().value + 1.0, c.release);
  });
  const auto pan = exec.add_task({"pan", 1, 0}, [&](const ex::TickContext& c) {
    head_out.write(ball_in.read().value * 0.5, c.release);
  });
  ball_out = exec.writes(vision, ball);
  head_in = exec.reads(vision, head);
  head_out = exec.writes(pan, head);
  ball_in = exec.reads(pan, ball);
  EXPECT_NO_THROW(exec.load());
  exec.run_ticks(9);
  EXPECT_EQ(exec.group_count(), 2u);
  // tick 0: vision sees head 0 -> ball 1 (published at 4). pan sees ball 0 until 4, then 1.
  // tick 4: vision latches head 0 (pan's tick-3 output, 0*0.5) -> ball 1; tick 8: head 0.5 -> ball 1.5.
  EXPECT_DOUBLE_EQ(head.peek().value, 0.5);
  EXPECT_EQ(head.peek().version, 8u);  // pan's writes of ticks 0..7 published by tick 8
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
  std::vector<int> seen;
  const auto t = exec.add_task({"filter", 1, 0}, [&](const ex::TickContext& c) {
    seen.push_back(r.read().value);
    w.write(seen.back() + 1, c.release);
  });
  r = exec.reads(t, ch);
  w = exec.writes(t, ch);
  exec.load();
  exec.run_ticks(5);
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(ch.peek().value, 4);  // published: the write of tick 3, at its deadline (tick 4)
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
  exec.add_task({"slow", 2, 0, 6ms}, nop);
  exec.add_task({"slower", 2, 0, 5ms}, nop);
  try {
    exec.load();
    FAIL();
  } catch (const ex::ScheduleError& e) {
    EXPECT_STREQ(e.what(),
                 "the rate group (divisor 2, offset 0) of 'slow', 'slower' declares budgets of 11000 us, more than its "
                 "period of 10000 us");
  }
}

TEST(Executive, TasksOfOneGroupShareTheirThread) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto nop = [](const ex::TickContext&) {};
  exec.add_task({"vision", 13, 0}, nop);
  ex::TaskConfig c{"balls", 13, 0};
  c.thread = ex::ThreadPlacement::own;
  exec.add_task(c, nop);
  try {
    exec.load();
    FAIL();
  } catch (const ex::ScheduleError& e) {
    EXPECT_STREQ(e.what(), "tasks 'vision' and 'balls' share the rate group (divisor 13, offset 0) but not its thread "
                           "(tick and own)");
  }
}

TEST(Executive, BudgetsGiveTheUtilization) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  auto nop = [](const ex::TickContext&) {};
  exec.add_task({"odometry", 1, 0, 1ms}, nop);   // 20%
  exec.add_task({"vision", 13, 0, 26ms}, nop);   // 40%
  exec.load();
  EXPECT_DOUBLE_EQ(exec.budget_utilization(), 0.6);
}

TEST(Executive, NothingChangesAfterLoad) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  exec.add_task({"a", 1, 0}, [](const ex::TickContext&) {});
  exec.load();
  EXPECT_THROW(exec.add_task({"b", 1, 0}, [](const ex::TickContext&) {}), ex::ScheduleError);
  EXPECT_THROW(exec.channel<int>("late"), ex::ScheduleError);
}

TEST(Executive, CountsAnExecutionOverItsBudget) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  touchline::drivers::MonotonicClock real;
  exec.add_task({"slow", 1, 0, 100us}, [&](const ex::TickContext& c) {
    if (c.tick == 1) real.sleep_until(real.now() + 2ms);  // way past its 100 us
  });
  exec.load();
  exec.run_ticks(3);
  EXPECT_EQ(exec.task_stats(0).over_budget, 1u);
  EXPECT_GE(exec.task_stats(0).exec_ns_max, 2'000'000);
  EXPECT_EQ(exec.overruns(), 0u);  // in virtual time a task takes its injected time: no deadline missed
  std::uint64_t in_histogram = 0;
  for (auto n : exec.task_stats(0).exec_histogram.buckets()) in_histogram += n;
  EXPECT_EQ(in_histogram, 3u);
  // The long execution sits in the bucket of its length: [2^(b-1), 2^b) us.
  const auto max_us = static_cast<std::uint64_t>(exec.task_stats(0).exec_ns_max / 1000);
  EXPECT_EQ(exec.task_stats(0).exec_histogram.buckets()[static_cast<std::size_t>(std::bit_width(max_us))], 1u);
}

namespace {
// vision (divisor 4) writes the tick it was released at; odometry (every tick) reads it.
struct OverrunRig {
  ex::VirtualClock clock;
  ex::Executive exec{five_ms(), clock};
  ex::Writer<std::uint64_t> out;
  ex::Reader<std::uint64_t> in;
  std::vector<std::uint64_t> vision_ticks;
  std::vector<std::uint64_t> seen_values;
  std::vector<std::uint64_t> seen_versions;
  int safe_stops = 0;

  explicit OverrunRig(ex::TaskConfig vision) {
    auto& ch = exec.channel<std::uint64_t>("percept");
    const auto v = exec.add_task(vision, [this](const ex::TickContext& c) {
      vision_ticks.push_back(c.tick);
      out.write(c.tick, c.release);
    });
    const auto o = exec.add_task({"odometry", 1, 0}, [this](const ex::TickContext&) {
      seen_values.push_back(in.read().value);
      seen_versions.push_back(in.read().version);
    });
    out = exec.writes(v, ch);
    in = exec.reads(o, ch);
    exec.set_safe_stop([this] { ++safe_stops; });
    exec.load();
  }
};
}  // namespace

TEST(Executive, SkipPolicySkipsTheNextReleaseAndPublishesLate) {
  ex::TaskConfig vision{"vision", 4, 0};
  vision.injected_exec = 25ms;  // its period is 20 ms: every execution misses its deadline by 5 ms
  OverrunRig rig(vision);
  ASSERT_TRUE(rig.exec.run_ticks(17));
  // Released at 0; not done at 4 (overrun, release skipped); done by 8: published, released again.
  EXPECT_EQ(rig.vision_ticks, (std::vector<std::uint64_t>{0, 8, 16}));
  EXPECT_EQ(rig.exec.task_stats(0).overruns, 2u);
  EXPECT_EQ(rig.exec.task_stats(0).skipped_releases, 2u);
  EXPECT_EQ(rig.exec.task_stats(0).releases, 3u);
  // Odometry sees the old version until the late output is published at tick 8.
  EXPECT_EQ(rig.seen_versions[4], 0u);
  EXPECT_EQ(rig.seen_versions[7], 0u);
  EXPECT_EQ(rig.seen_versions[8], 1u);
  EXPECT_EQ(rig.seen_values[8], 0u);
  EXPECT_EQ(rig.seen_versions[16], 2u);
  EXPECT_EQ(rig.seen_values[16], 8u);
  EXPECT_EQ(rig.safe_stops, 0);
}

TEST(Executive, OverrunsAreLoggedAtMostOncePerSecond) {
  ex::TaskConfig vision{"vision", 4, 0};
  vision.injected_exec = 25ms;  // an overrun every 40 ms: 25 per second
  OverrunRig rig(vision);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> logged;  // (tick, overruns so far)
  rig.exec.set_overrun_log([&](const std::string& task, std::uint64_t tick, std::uint64_t count) {
    EXPECT_EQ(task, "vision");
    logged.emplace_back(tick, count);
  });
  ASSERT_TRUE(rig.exec.run_ticks(500));  // 2.5 s
  EXPECT_EQ(rig.exec.task_stats(0).overruns, 62u);
  // The first at tick 4, then one per second (200 ticks) at the next overrun after that.
  EXPECT_EQ(logged, (std::vector<std::pair<std::uint64_t, std::uint64_t>>{{4, 1}, {204, 26}, {404, 51}}));
}

TEST(Executive, AnExecutionOnTimeIsNoOverrun) {
  ex::TaskConfig vision{"vision", 4, 0};
  vision.injected_exec = 20ms;  // exactly its period: finished at its deadline
  OverrunRig rig(vision);
  ASSERT_TRUE(rig.exec.run_ticks(12));
  EXPECT_EQ(rig.vision_ticks, (std::vector<std::uint64_t>{0, 4, 8}));
  EXPECT_EQ(rig.exec.overruns(), 0u);
}

TEST(Executive, StopPolicyCallsTheSafeStopAndEndsTheRun) {
  ex::TaskConfig vision{"vision", 4, 0};
  vision.injected_exec = 21ms;
  vision.overrun = ex::OverrunPolicy::stop;
  OverrunRig rig(vision);
  EXPECT_FALSE(rig.exec.run_ticks(100));
  EXPECT_EQ(rig.safe_stops, 1);
  ASSERT_TRUE(rig.exec.stop_reason().has_value());
  EXPECT_EQ(rig.exec.stop_reason()->task, "vision");
  EXPECT_EQ(rig.exec.stop_reason()->tick, 4u);
  EXPECT_EQ(rig.exec.ticks_run(), 4u);   // ticks 0..3 ran; tick 4 found the overrun
  EXPECT_EQ(rig.seen_values.size(), 4u);
  EXPECT_FALSE(rig.exec.run_ticks(1));  // a stopped executive stays stopped
}

TEST(Executive, AStopRequestIsSeenBeforeTheNextTickAndEndsTheRunSafely) {
  ex::TaskConfig vision{"vision", 4, 0};
  OverrunRig rig(vision);
  ex::StopRequest request;
  rig.exec.set_stop_request(&request);
  ex::LogicalClock devices_clock(rig.clock);
  hal::Timestamp tick_6{}, safe_stop_at{};
  rig.exec.set_safe_stop([&] {
    ++rig.safe_stops;
    safe_stop_at = devices_clock.now();
  });
  // A signal arrives while tick 6 runs (the request as a handler makes it).
  rig.exec.set_after_tick([&](const ex::TickContext& c) {
    if (c.tick != 6) return;
    tick_6 = c.release;
    request.request(15);
  });
  EXPECT_TRUE(rig.exec.run_ticks(5));
  EXPECT_FALSE(rig.exec.run_ticks(100));
  EXPECT_EQ(rig.safe_stops, 1);
  // The devices see the safe stop at the logical time of the tick that did not run.
  EXPECT_EQ(safe_stop_at, tick_6 + 5ms);
  EXPECT_EQ(rig.exec.ticks_run(), 7u);  // ticks 0..6 ran; tick 7 did not
  EXPECT_EQ(rig.seen_values.size(), 7u);
  ASSERT_TRUE(rig.exec.stop_reason().has_value());
  EXPECT_EQ(rig.exec.stop_reason()->cause, ex::StopReason::Cause::request);
  EXPECT_EQ(rig.exec.stop_reason()->tick, 7u);
  EXPECT_EQ(rig.exec.stop_reason()->request_cause, 15);
  EXPECT_TRUE(rig.exec.stop_reason()->task.empty());
  EXPECT_GE(rig.exec.stop_reason()->request_to_safe_stop_ns, 0);
  EXPECT_LT(rig.exec.stop_reason()->request_to_safe_stop_ns, 100'000'000);
  EXPECT_EQ(rig.exec.task_stats(0).overruns, 0u);
  EXPECT_FALSE(rig.exec.run_ticks(1));  // stopped stays stopped
  EXPECT_EQ(rig.safe_stops, 1);
}

TEST(Executive, AStopRequestKeepsItsFirstTimeAndCause) {
  ex::StopRequest request;
  EXPECT_FALSE(request.requested());
  EXPECT_EQ(request.requested_at_ns(), 0);
  const auto before = ex::StopRequest::monotonic_ns();
  request.request(15);
  const auto at = request.requested_at_ns();
  EXPECT_GE(at, before);
  EXPECT_LE(at, ex::StopRequest::monotonic_ns());
  request.request(2);
  EXPECT_TRUE(request.requested());
  EXPECT_EQ(request.requested_at_ns(), at);
  EXPECT_EQ(request.cause(), 15);
}

TEST(Executive, TheOverrunIsCountedAgainstTheTaskThatWasRunning) {
  ex::VirtualClock clock;
  ex::Executive exec(five_ms(), clock);
  ex::TaskConfig a{"a", 2, 0};
  a.injected_exec = 4ms;
  ex::TaskConfig b{"b", 2, 0};
  b.injected_exec = 7ms;  // a ends at 4 ms, b at 11 ms: past the 10 ms deadline
  exec.add_task(a, [](const ex::TickContext&) {});
  exec.add_task(b, [](const ex::TickContext&) {});
  exec.load();
  exec.run_ticks(4);
  EXPECT_EQ(exec.task_stats(0).overruns, 0u);
  EXPECT_EQ(exec.task_stats(1).overruns, 1u);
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
  return exec.trace_hex();
}
}  // namespace

TEST(Executive, TheTraceHashIsRepeatableAndSensitive) {
  EXPECT_EQ(trace_of(1.5), trace_of(1.5));
  EXPECT_NE(trace_of(1.5), trace_of(1.5000001));
  EXPECT_NE(trace_of(1.5, 50), trace_of(1.5, 51));
  EXPECT_EQ(trace_of(1.5).size(), 16u);
}

namespace {
// A real (not virtual) clock under the test's control: sleep_until() records the deadline
// and wakes `late_by` after it on the chosen call, on time otherwise.
class ScriptedRealClock final : public hal::Clock {
 public:
  hal::Timestamp now() const override { return now_; }
  void sleep_until(hal::Timestamp deadline) override {
    deadlines.push_back(deadline);
    if (deadline > now_) now_ = deadline;
    if (deadlines.size() == late_call) now_ += late_by;
  }
  bool is_virtual() const override { return false; }
  std::vector<hal::Timestamp> deadlines;
  std::size_t late_call = 0;
  hal::Duration late_by{0};

 private:
  hal::Timestamp now_ = hal::Timestamp::from_ns(1'000'000'000);
};
}  // namespace

TEST(Executive, ALateWakeUpSkipsTicksAndKeepsTheGrid) {
  ScriptedRealClock clock;
  clock.late_call = 3;      // the wake-up for tick 2 comes 12 ms late
  clock.late_by = 12ms;
  ex::Executive exec(five_ms(), clock);
  std::vector<std::uint64_t> ticks;
  exec.add_task({"t", 1, 0}, [&](const ex::TickContext& c) { ticks.push_back(c.tick); });
  exec.load();
  exec.run_ticks(8);
  // 12 ms late at tick 2 (10 ms): ticks 2 and 3 are lost; tick 4 runs at once; the grid holds.
  EXPECT_EQ(ticks, (std::vector<std::uint64_t>{0, 1, 4, 5, 6, 7}));
  EXPECT_EQ(exec.slips(), 2u);
  ASSERT_EQ(clock.deadlines.size(), 6u);
  for (std::size_t i = 0; i < clock.deadlines.size(); ++i) {
    EXPECT_EQ((clock.deadlines[i].ns - 1'000'000'000) % 5'000'000, 0) << "deadline " << i << " is off the grid";
  }
  EXPECT_EQ(clock.deadlines[3].ns, 1'000'000'000 + 25'000'000);  // tick 5, absolute: no drift from lateness
  EXPECT_EQ(exec.wakeup_latency().count(), 6u);
  EXPECT_DOUBLE_EQ(exec.wakeup_latency().max_us(), 12'000.0);
}

TEST(Executive, SlipsNeverRunPastTheTicksAskedFor) {
  ScriptedRealClock clock;
  clock.late_call = 2;
  clock.late_by = 100ms;  // 20 periods late, with 3 ticks left to run
  ex::Executive exec(five_ms(), clock);
  int runs = 0;
  exec.add_task({"t", 1, 0}, [&](const ex::TickContext&) { ++runs; });
  exec.load();
  exec.run_ticks(4);
  EXPECT_EQ(exec.ticks_run(), 4u);
  EXPECT_EQ(runs, 1);
}


