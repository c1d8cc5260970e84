#pragma once
// Whether this process may use a device node a board names, and when it may not, what the
// node is (mode, owner, group) and what gives access: the group to join, or the rule of
// touchline's udev rules (deploy/udev/60-touchline.rules) that covers its kind of device.
// For `touchline devices --board`; a node that exists but is refused is the commonest
// reason a robot that runs as root does not run as the service.

#include <optional>
#include <string>

namespace touchline::apps {

// nullopt when the effective user may read and write `node` (faccessat with AT_EACCESS:
// root may always); otherwise the reason and the fix, in one line.
std::optional<std::string> node_access_problem(const std::string& node);

}  // namespace touchline::apps
