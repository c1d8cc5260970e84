#pragma once
// Optional real-time set-up of the executive's threads: SCHED_FIFO priorities (the tick
// thread highest, slower groups below it), locked memory, CPU affinity. Where the process
// lacks the rights, each step yields a warning and the run goes on without it.

#include <string>
#include <thread>
#include <vector>

namespace touchline::executive {

struct RealtimeSetup {
  int priority = 0;        // SCHED_FIFO priority of the tick thread (1..99); 0 = leave as is
  bool lock_memory = false;  // mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;            // pin every executive thread to this CPU; -1 = leave as is
  // Hold /dev/cpu_dma_latency at 0 while running, as cyclictest does: keeps the CPUs out of
  // deep idle states, whose exit latency (large in a virtual machine) adds to every wake-up.
  bool no_deep_idle = false;
};

// Holds /dev/cpu_dma_latency at 0 for its lifetime (the kernel drops the request when
// the file is closed). Does nothing unless asked; warns where it cannot.
class IdleStateGuard {
 public:
  explicit IdleStateGuard(const RealtimeSetup& setup);
  ~IdleStateGuard();
  IdleStateGuard(const IdleStateGuard&) = delete;
  IdleStateGuard& operator=(const IdleStateGuard&) = delete;
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  int fd_ = -1;
  std::vector<std::string> warnings_;
};

// Applies the priority and CPU of `setup` to a thread, with `priority_drop` subtracted
// from the priority (never below 1). Returns warnings, empty on success.
std::vector<std::string> apply_to_thread(std::thread::native_handle_type thread, const RealtimeSetup& setup,
                                         int priority_drop, const std::string& thread_name);
std::vector<std::string> apply_to_this_thread(const RealtimeSetup& setup, int priority_drop,
                                              const std::string& thread_name);
// Raises the calling thread's nice value by `steps` (lower priority needs no rights).
void lower_this_thread_priority(int steps);
// mlockall, if asked. Returns warnings.
std::vector<std::string> lock_memory_if_asked(const RealtimeSetup& setup);

}  // namespace touchline::executive
