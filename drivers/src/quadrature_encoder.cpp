#include "touchline/drivers/quadrature_encoder.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <span>
#include <utility>

namespace touchline::drivers {

namespace {

// Per line, more than the kernel's queue of 16, so one read always empties it.
constexpr std::size_t kBatch = 64;
// The kernel stamps an edge in its interrupt handler and queues it a little later (from
// the handler's thread): an edge is decoded only once it is this much older than the
// moment the reader drained both lines, so that a late-queued edge of one line is never
// decoded after a later edge of the other. The count lags the wheel by about this much.
constexpr hal::Duration kGuard = std::chrono::milliseconds(1);
constexpr hal::Duration kIdleCheck = std::chrono::milliseconds(100);

hal::Timestamp monotonic_now() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return hal::Timestamp::from_ns(static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec);
}

}  // namespace

QuadratureEncoder::~QuadratureEncoder() { close(); }

std::string QuadratureEncoder::describe() const {
  return "quadrature encoder (A " + config_.a.chip + " line " + config_.a.line + ", B " + config_.b.chip + " line " +
         config_.b.line + ")";
}

hal::Result<void> QuadratureEncoder::open() {
  close();
  GpioBackend& gpio = config_.gpio ? *config_.gpio : libgpiod_backend();
  auto a = GpioInput::open(config_.a, gpio);
  if (!a) return a.error();
  auto b = GpioInput::open(config_.b, gpio);
  if (!b) return b.error();
  auto level_a = a->level();
  if (!level_a) return level_a.error();
  auto level_b = b->level();
  if (!level_b) return level_b.error();
  stop_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (stop_fd_ < 0) return hal::Error::format(hal::ErrorCode::io, "encoder", "eventfd: %s", std::strerror(errno));
  a_.emplace(std::move(*a));
  b_.emplace(std::move(*b));
  decoder_.reset(*level_a, *level_b);
  count_.store(0);
  missed_.store(0);
  edges_.store(0);
  failure_.store(0);
  reader_ = std::thread([this] { read_loop(); });
  if (config_.rt_priority > 0) {
    sched_param sp{};
    sp.sched_priority = config_.rt_priority;
    if (const int e = ::pthread_setschedparam(reader_.native_handle(), SCHED_FIFO, &sp); e != 0) {
      close();
      return hal::Error::format(hal::ErrorCode::io, "encoder",
                                "%s: cannot give the reader thread SCHED_FIFO priority %d: %s (the service needs "
                                "LimitRTPRIO, or run with CAP_SYS_NICE)",
                                config_.a.line.c_str(), config_.rt_priority, std::strerror(e));
    }
  }
  return {};
}

void QuadratureEncoder::close() {
  if (reader_.joinable()) {
    const std::uint64_t one = 1;
    (void)!::write(stop_fd_, &one, sizeof one);
    reader_.join();
  }
  if (stop_fd_ >= 0) {
    ::close(stop_fd_);
    stop_fd_ = -1;
  }
  a_.reset();
  b_.reset();
}

hal::Result<std::int64_t> QuadratureEncoder::count() {
  if (const int e = failure_.load(std::memory_order_acquire); e != 0) {
    return hal::Error::format(e == ENODEV ? hal::ErrorCode::disconnected : hal::ErrorCode::io, "encoder",
                              "%s: reading edges failed: %s", config_.a.line.c_str(), std::strerror(e));
  }
  if (!a_) return hal::Error(hal::ErrorCode::invalid_argument, "encoder", "not open");
  const std::int64_t c = count_.load(std::memory_order_relaxed);
  return config_.invert ? -c : c;
}

void QuadratureEncoder::read_loop() {
  QuadratureMerger merger;
  std::array<GpioEvent, kBatch> batch{};
  std::uint64_t dropped = 0;  // edges that did not fit the merger's queues
  std::array<pollfd, 3> fds{pollfd{a_->event_fd(), POLLIN, 0}, pollfd{b_->event_fd(), POLLIN, 0},
                            pollfd{stop_fd_, POLLIN, 0}};
  while (true) {
    // With edges waiting for the horizon to pass them, wake up again when it has; else
    // at least every kIdleCheck, to read the lines once: a 6.1 kernel does not wake a
    // poller when the GPIO chip goes away, but a read then fails with ENODEV.
    const int timeout_ms = merger.waiting() > 0 ? static_cast<int>(kGuard.count() / 1'000'000) + 1
                                                : static_cast<int>(kIdleCheck.count() / 1'000'000);
    if (::poll(fds.data(), fds.size(), timeout_ms) < 0) {
      if (errno == EINTR) continue;
      failure_.store(errno, std::memory_order_release);
      return;
    }
    if (fds[2].revents != 0) return;
    const hal::Timestamp horizon = monotonic_now() - kGuard;
    for (auto [line, channel] : {std::pair{&*a_, QuadratureChannel::a}, std::pair{&*b_, QuadratureChannel::b}}) {
      while (true) {
        auto n = line->read_events(batch);
        if (!n) {
          failure_.store(n.error().code() == hal::ErrorCode::disconnected ? ENODEV : EIO, std::memory_order_release);
          return;
        }
        dropped += merger.add(channel, std::span<const GpioEvent>(batch.data(), *n));
        if (*n < batch.size()) break;
      }
    }
    edges_.fetch_add(merger.decode_until(horizon, decoder_), std::memory_order_relaxed);
    missed_.store(dropped + decoder_.missed(), std::memory_order_relaxed);
    count_.store(decoder_.count(), std::memory_order_release);
  }
}

}  // namespace touchline::drivers
