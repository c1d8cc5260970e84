// After start-up, running ticks allocates no heap memory. This binary replaces the global
// operator new with one that counts, runs the default board (every kind of task) and
// checks that 10,000 ticks in steady state allocate nothing.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"

namespace {
std::atomic<std::uint64_t> allocations{0};
}

void* operator new(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void* operator new(std::size_t size, std::align_val_t align) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  const auto a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace boards = touchline::boards;

TEST(SteadyState, TenThousandTicksAllocateNothing) {
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml");
  ASSERT_EQ(board.tasks.size(), boards::task_catalog().size()) << "the board should run every kind of task";
  boards::RunOptions options;
  options.seed = 3;
  boards::Robot robot(board, options);
  robot.start();
  ASSERT_TRUE(robot.run_ticks(100));  // past start-up: every task has run
#ifdef TOUCHLINE_UNDER_SANITIZER
  constexpr std::uint64_t kTicks = 1'000;  // rendering is slow under a sanitizer
#else
  constexpr std::uint64_t kTicks = 10'000;
#endif
  const std::uint64_t before = allocations.load();
  ASSERT_TRUE(robot.run_ticks(kTicks));
  const std::uint64_t during = allocations.load() - before;
  EXPECT_EQ(during, 0u);
  const auto summary = robot.finish(0.0);
  EXPECT_EQ(summary.ticks, 100 + kTicks);
}

TEST(SteadyState, OnTheRealClockWithAThreadedGroupTicksAllocateNothing) {
  // The same board on the real clock: localization runs in its own thread, released by a
  // semaphore; 200 ticks (one second) after a warm-up allocate nothing either.
  const auto board = boards::load_board(std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml");
  boards::RunOptions options;
  options.realtime = true;
  boards::Robot robot(board, options);
  robot.start();
  ASSERT_TRUE(robot.run_ticks(40));
  const std::uint64_t before = allocations.load();
  ASSERT_TRUE(robot.run_ticks(200));
  const std::uint64_t during = allocations.load() - before;
  EXPECT_EQ(during, 0u);
  (void)robot.finish(0.0);
}

TEST(SteadyState, TheCounterCountsAllocations) {
  // The check above means something only if this binary's operator new is the one used.
  const std::uint64_t before = allocations.load();
  int* volatile p = new int(7);  // volatile: the allocation cannot be elided
  delete p;
  EXPECT_EQ(allocations.load() - before, 1u);
}
