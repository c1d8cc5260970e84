#include "stop_signals.hpp"

#include <signal.h>

#include <cerrno>
#include <system_error>

namespace touchline::apps {

namespace {

executive::StopRequest stop_request;

extern "C" void on_stop_signal(int signal) {
  if (stop_request.requested()) {
    // Only async-signal-safe calls here: signal() and raise() are.
    ::signal(signal, SIG_DFL);
    ::raise(signal);
    return;
  }
  stop_request.request(signal);
}

}  // namespace

const executive::StopRequest& install_stop_signals() {
  static const bool installed = [] {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    // Device I/O interrupted by the signal goes on where it was; the executive's sleep
    // to an absolute deadline is resumed by the clock itself.
    action.sa_flags = SA_RESTART;
    for (const int s : {SIGTERM, SIGINT}) {
      if (sigaction(s, &action, nullptr) != 0) throw std::system_error(errno, std::generic_category(), "sigaction");
    }
    return true;
  }();
  (void)installed;
  return stop_request;
}

}  // namespace touchline::apps
