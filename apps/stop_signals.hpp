#pragma once
// SIGTERM (systemd's stop) and SIGINT (Ctrl-C) end `touchline run` safely: the handler
// only stamps a StopRequest (executive/stop_request.hpp), the executive sees it before the
// next tick, stops the robot (wheels to zero, the head holds), and the run writes its
// summary and exits 0. A second signal while the first is being handled ends the program
// at once, the signal's default action: the way out of a stop that hangs.

#include "touchline/executive/stop_request.hpp"

namespace touchline::apps {

// Installs the handlers (once; later calls return the same request). Throws
// std::system_error when sigaction fails.
const executive::StopRequest& install_stop_signals();

}  // namespace touchline::apps
