#include "touchline/boards/registry.hpp"

#include <stdexcept>

#include "touchline/drivers/usb_discovery.hpp"

namespace touchline::boards {

void check_usb_name(const DeviceSpec& spec, const std::string& key, const ProblemReport& report) {
  if (!spec.backend_params.has(key)) return;
  const std::string& value = spec.backend_params.string(key);
  if (!drivers::is_usb_name(value)) return;
  if (auto name = drivers::parse_usb_name(value); !name) {
    report(key, "is not a valid USB name: " + std::string(name.error().message()));
  }
}

void Registry::add_role(RoleSpec role) {
  if (this->role(role.role) != nullptr) throw std::logic_error("role '" + role.role + "' registered twice");
  roles_.push_back(std::move(role));
}

void Registry::add_backend(BackendSpec backend) {
  if (this->backend(backend.kind, backend.name) != nullptr) {
    throw std::logic_error("backend '" + backend.name + "' registered twice for " +
                           std::string(hal::to_string(backend.kind)));
  }
  backends_.push_back(std::move(backend));
}

const RoleSpec* Registry::role(const std::string& name) const {
  for (const auto& r : roles_)
    if (r.role == name) return &r;
  return nullptr;
}

const BackendSpec* Registry::backend(hal::DeviceKind kind, const std::string& name) const {
  for (const auto& b : backends_)
    if (b.kind == kind && b.name == name) return &b;
  return nullptr;
}

std::vector<std::string> Registry::role_names() const {
  std::vector<std::string> out;
  for (const auto& r : roles_) out.push_back(r.role);
  return out;
}

std::vector<std::string> Registry::backend_names(hal::DeviceKind kind) const {
  std::vector<std::string> out;
  for (const auto& b : backends_)
    if (b.kind == kind) out.push_back(b.name);
  return out;
}

}  // namespace touchline::boards
