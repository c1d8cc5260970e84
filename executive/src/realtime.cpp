#include "touchline/executive/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>

namespace touchline::executive {

namespace {
std::string rights_hint(int err) {
  if (err == EPERM) return " (EPERM: run as root, or grant CAP_SYS_NICE or an rtprio limit in /etc/security/limits.conf)";
  return std::string(" (") + std::strerror(err) + ")";
}
}  // namespace

std::vector<std::string> apply_to_thread(std::thread::native_handle_type thread, const RealtimeSetup& setup,
                                         int priority_drop, const std::string& thread_name) {
  std::vector<std::string> warnings;
  if (setup.priority > 0) {
    sched_param param{};
    param.sched_priority = std::max(1, std::min(99, setup.priority - priority_drop));
    const int err = pthread_setschedparam(thread, SCHED_FIFO, &param);
    if (err != 0) {
      warnings.push_back("cannot give the " + thread_name + " thread SCHED_FIFO priority " +
                         std::to_string(param.sched_priority) + rights_hint(err) + "; it runs at normal priority");
    }
  }
  if (setup.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(setup.cpu), &set);
    const int err = pthread_setaffinity_np(thread, sizeof set, &set);
    if (err != 0) {
      warnings.push_back("cannot pin the " + thread_name + " thread to CPU " + std::to_string(setup.cpu) +
                         rights_hint(err));
    }
  }
  return warnings;
}

std::vector<std::string> apply_to_this_thread(const RealtimeSetup& setup, int priority_drop,
                                              const std::string& thread_name) {
  return apply_to_thread(pthread_self(), setup, priority_drop, thread_name);
}

void lower_this_thread_priority(int steps) {
  // On Linux, setpriority(PRIO_PROCESS, 0) applies to the calling thread alone.
  errno = 0;
  const int current = getpriority(PRIO_PROCESS, 0);
  if (errno == 0) (void)setpriority(PRIO_PROCESS, 0, std::min(19, current + steps));
}

std::vector<std::string> lock_memory_if_asked(const RealtimeSetup& setup) {
  if (!setup.lock_memory) return {};
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    return {"cannot lock memory with mlockall" + rights_hint(err) + "; pages may be swapped or faulted in late"};
  }
  return {};
}

IdleStateGuard::IdleStateGuard(const RealtimeSetup& setup) {
  if (!setup.no_deep_idle) return;
  fd_ = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) {
    warnings_.push_back("cannot open /dev/cpu_dma_latency" + rights_hint(errno) + "; deep idle states stay allowed");
    return;
  }
  const std::int32_t zero = 0;
  if (::write(fd_, &zero, sizeof zero) != static_cast<ssize_t>(sizeof zero)) {
    warnings_.push_back("cannot write /dev/cpu_dma_latency" + rights_hint(errno));
  }
}

IdleStateGuard::~IdleStateGuard() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace touchline::executive
