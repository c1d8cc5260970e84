#include "device_access.hpp"

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

namespace touchline::apps {

namespace {

std::string mode_text(mode_t mode) {
  std::string s = S_ISCHR(mode) ? "c" : S_ISBLK(mode) ? "b" : S_ISDIR(mode) ? "d" : "-";
  const char* rwx = "rwxrwxrwx";
  for (int bit = 8; bit >= 0; --bit) s += (mode & (1u << bit)) ? rwx[8 - bit] : '-';
  return s;
}

std::string user_name(uid_t uid) {
  const passwd* p = getpwuid(uid);
  return p != nullptr ? p->pw_name : "uid " + std::to_string(uid);
}

std::string group_name(gid_t gid) {
  const group* g = getgrgid(gid);
  return g != nullptr ? g->gr_name : "gid " + std::to_string(gid);
}

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

// The rule of 60-touchline.rules for the kind of device a node is, by its name.
std::string rule_for(std::string_view node) {
  std::string_view name = node.substr(node.rfind('/') + 1);
  if (starts_with(name, "ttyUSB") || starts_with(name, "ttyACM") || node == "/dev/touchline/pantilt") {
    return "its rule for the Dynamixel adapters (U2D2 0403:6014, USB2AX 16d0:06a7)";
  }
  if (starts_with(name, "gpiochip")) return "its rule for GPIO chips";
  if (starts_with(name, "hidraw")) return "its rule for hidraw nodes";
  return {};
}

}  // namespace

std::optional<std::string> node_access_problem(const std::string& node) {
  if (faccessat(AT_FDCWD, node.c_str(), R_OK | W_OK, AT_EACCESS) == 0) return std::nullopt;
  const int error = errno;
  struct stat st {};
  if (stat(node.c_str(), &st) != 0) return node + ": " + std::strerror(errno);
  std::string out = node + " is there, but user " + user_name(geteuid()) + " cannot read and write it (" +
                    std::strerror(error) + "): " + mode_text(st.st_mode) + " " + user_name(st.st_uid) + ":" +
                    group_name(st.st_gid) + "; ";
  const bool group_may = (st.st_mode & (S_IRGRP | S_IWGRP)) == (S_IRGRP | S_IWGRP);
  if (group_may && st.st_gid != 0) {
    out += "add the user to group " + group_name(st.st_gid) + " (usermod -aG " + group_name(st.st_gid) +
           " USER, then log in again or restart the service), or ";
  }
  const std::string rule = rule_for(node);
  out += "install touchline's udev rules (/usr/lib/udev/rules.d/60-touchline.rules from the package, or "
         "deploy/udev/60-touchline.rules into /etc/udev/rules.d; then udevadm control --reload && udevadm trigger)";
  out += rule.empty() ? ", and add a rule giving this node to group touchline" : ": " + rule + " gives it to group touchline";
  out += ", the service's";
  return out;
}

}  // namespace touchline::apps
