// The files that put touchline on a robot (deploy/, docs/deploy.md): the systemd unit,
// checked by systemd-analyze verify and run as its ExecStart says, and the udev rules,
// read line by line as udev reads them.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "temp_board.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using touchline::testing::TempBoardDir;

namespace {

const fs::path kDeploy = fs::path(TOUCHLINE_SOURCE_DIR) / "deploy";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct Shell {
  int status = -1;
  std::string output;  // stdout and stderr
};
Shell shell(const std::string& command, const fs::path& scratch) {
  const auto out = scratch / "shell-output";
  const int raw = std::system((command + " >'" + out.string() + "' 2>&1 </dev/null").c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out)};
}

// A unit file's [Section] Key=value lines (comments and blank lines left out).
std::map<std::string, std::vector<std::string>> unit_keys(const std::string& text, const std::string& section) {
  std::map<std::string, std::vector<std::string>> out;
  std::istringstream in(text);
  std::string line, current;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line.front() == '[') {
      current = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find('=');
    if (current == section && eq != std::string::npos) out[line.substr(0, eq)].push_back(line.substr(eq + 1));
  }
  return out;
}

std::string replaced_all(std::string s, const std::string& from, const std::string& to) {
  for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

// The unit as an instance, with the program where this build has it: systemd-analyze
// checks that ExecStart's program exists.
fs::path instance_unit(const TempBoardDir& dir, const std::string& text) {
  return dir.write("touchline@sim.service", replaced_all(text, "/usr/bin/touchline", TOUCHLINE_BINARY));
}

}  // namespace

TEST(SystemdUnit, SystemdAnalyzeVerifiesItWithoutAWord) {
  TempBoardDir dir;
  const std::string unit = slurp(kDeploy / "systemd" / "touchline@.service");
  ASSERT_FALSE(unit.empty());
  const auto r = shell("systemd-analyze verify '" + instance_unit(dir, unit).string() + "'", dir.path());
  ASSERT_NE(r.status, 127) << "systemd-analyze is missing (scripts/install-deps installs systemd)";
  EXPECT_EQ(r.status, 0) << r.output;
  // It warns, and still exits 0, on a key it does not know or a value it cannot parse.
  EXPECT_EQ(r.output, "");
  const auto bad = shell("systemd-analyze verify '" +
                             instance_unit(dir, replaced_all(unit, "LimitRTPRIO=", "LimitRTPRIOX=")).string() + "'",
                         dir.path());
  EXPECT_THAT(bad.output, HasSubstr("Unknown key 'LimitRTPRIOX'"));  // the check above can fail
}

TEST(SystemdUnit, RunsTheBoardOfItsInstanceOnTheRealClockWithTheRightsItNeeds) {
  const auto service = unit_keys(slurp(kDeploy / "systemd" / "touchline@.service"), "Service");
  ASSERT_EQ(service.count("ExecStart"), 1u);
  const std::string exec = service.at("ExecStart").front();
  EXPECT_THAT(exec, HasSubstr("/usr/bin/touchline run --board /etc/touchline/%i.toml --realtime"));
  const std::smatch m = [&] {
    std::smatch found;
    std::regex_search(exec, found, std::regex("--rt-priority ([0-9]+)"));
    return found;
  }();
  ASSERT_FALSE(m.empty());
  ASSERT_EQ(service.count("LimitRTPRIO"), 1u);
  EXPECT_GE(std::stoi(service.at("LimitRTPRIO").front()), std::stoi(m[1].str()));  // the priority asked is allowed
  EXPECT_THAT(exec, HasSubstr("--lock-memory"));
  EXPECT_EQ(service.at("LimitMEMLOCK").front(), "infinity");
  EXPECT_EQ(service.at("Restart").front(), "on-failure");
  EXPECT_EQ(service.at("RestartPreventExitStatus").front(), "2");  // a board error waits for a fixed file
  EXPECT_EQ(service.at("KillSignal").front(), "SIGTERM");
  EXPECT_EQ(service.at("StandardOutput").front(), "journal");
  EXPECT_EQ(service.at("StandardError").front(), "journal");
  EXPECT_EQ(service.at("User").front(), "touchline");
  EXPECT_EQ(service.at("Group").front(), "touchline");
  // The user the package makes (systemd-sysusers) is the unit's, in the groups it names.
  const std::string sysusers = slurp(kDeploy / "sysusers" / "touchline.conf");
  EXPECT_THAT(sysusers, HasSubstr("u touchline "));
  for (const char* g : {"video", "dialout"}) {
    EXPECT_THAT(sysusers, HasSubstr(std::string("m touchline ") + g));
    EXPECT_THAT(service.at("SupplementaryGroups").front(), HasSubstr(g));
  }
}

TEST(SystemdUnit, ItsCommandLineRunsARobot) {
  // ExecStart as systemd would run it for instance `sim`, with the board and the state
  // folder where this test has them, for half a second.
  TempBoardDir dir;
  const auto service = unit_keys(slurp(kDeploy / "systemd" / "touchline@.service"), "Service");
  std::string exec = service.at("ExecStart").front();
  exec = replaced_all(exec, "/usr/bin/touchline", TOUCHLINE_BINARY);
  exec = replaced_all(exec, "/etc/touchline/%i.toml", std::string(TOUCHLINE_SOURCE_DIR) + "/boards/sim.toml");
  exec = replaced_all(exec, "${STATE_DIRECTORY}", dir.path().string());
  exec = replaced_all(exec, "%i", "sim");
  const auto r = shell(exec + " --duration 0.5 --quiet", dir.path());
  EXPECT_EQ(r.status, 0) << exec << "\n" << r.output;
  const std::string summary = slurp(dir.path() / "sim-summary.json");
  EXPECT_THAT(summary, HasSubstr("\"time_mode\": \"real\""));
  EXPECT_THAT(summary, HasSubstr("\"ticks\": 100"));
}

namespace {

// One udev rule: its key-operator-value triples, as udev's parser splits them.
struct UdevTerm {
  std::string key, op, value;
};
struct UdevRule {
  int line = 0;
  std::vector<UdevTerm> terms;
  const UdevTerm* find(const std::string& key) const {
    for (const auto& t : terms) {
      if (t.key == key) return &t;
    }
    return nullptr;
  }
};

// Keys a rule may match on, and keys it may assign (udev(7)); {attr} forms by their stem.
const std::set<std::string> kMatchKeys = {"ACTION", "DEVPATH", "KERNEL", "KERNELS", "NAME", "SUBSYSTEM", "SUBSYSTEMS",
                                          "DRIVER", "DRIVERS", "ATTR", "ATTRS", "ENV", "TAG", "TAGS", "PROGRAM", "RESULT"};
const std::set<std::string> kAssignKeys = {"GROUP", "OWNER", "MODE", "SYMLINK", "ATTR", "ENV", "RUN", "TAG", "NAME"};

std::vector<UdevRule> parse_rules(const std::string& text, std::vector<std::string>& errors) {
  std::vector<UdevRule> rules;
  std::istringstream in(text);
  std::string line;
  const std::regex term(R"re(\s*([A-Z_]+)(\{[^}]+\})?\s*(==|!=|\+=|-=|:=|=)\s*"([^"]*)"\s*(,|$))re");
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    UdevRule rule{n, {}};
    auto at = line.cbegin();
    std::smatch m;
    while (at != line.cend() && std::regex_search(at, line.cend(), m, term, std::regex_constants::match_continuous)) {
      const std::string key = m[1].str(), op = m[3].str();
      const bool match = op == "==" || op == "!=";
      if (!(match ? kMatchKeys : kAssignKeys).count(key)) {
        errors.push_back("line " + std::to_string(n) + ": " + key + " " + op + " is no udev " +
                         (match ? "match" : "assignment"));
      }
      if ((key == "ATTR" || key == "ATTRS" || key == "ENV") && !m[2].matched) {
        errors.push_back("line " + std::to_string(n) + ": " + key + " needs {name}");
      }
      rule.terms.push_back({key + m[2].str(), op, m[4].str()});
      at = m[0].second;
    }
    if (at != line.cend()) errors.push_back("line " + std::to_string(n) + ": cannot read '" + std::string(at, line.cend()) + "'");
    rules.push_back(std::move(rule));
  }
  return rules;
}

}  // namespace

TEST(UdevRules, EveryLineIsARuleUdevReads) {
  std::vector<std::string> errors;
  const auto rules = parse_rules(slurp(kDeploy / "udev" / "60-touchline.rules"), errors);
  EXPECT_EQ(errors, std::vector<std::string>{});
  EXPECT_GE(rules.size(), 6u);
  for (const auto& r : rules) {
    bool matches = false;
    for (const auto& t : r.terms) matches = matches || t.op == "==" || t.op == "!=";
    EXPECT_TRUE(matches) << "line " << r.line << " matches every device";
    if (const auto* g = r.find("GROUP")) {
      EXPECT_EQ(g->value, "touchline") << "line " << r.line;
    }
    if (const auto* m = r.find("MODE")) {
      EXPECT_EQ(m->value, "0660") << "line " << r.line;  // never world-writable
    }
    if (const auto* s = r.find("SYMLINK")) {
      EXPECT_EQ(s->value.rfind("touchline/", 0), 0u) << "line " << r.line;
    }
  }
  // The parser itself refuses what udev would.
  parse_rules("SUBSYSTEM==\"tty\", GRUOP=\"touchline\"\nKERNEL=\"ttyUSB0\", GROUP=\"touchline\"\n", errors);
  EXPECT_EQ(errors.size(), 2u);
}

TEST(UdevRules, TheDevicesOfARobotGoToTheServicesGroupWithStableNames) {
  std::vector<std::string> errors;
  const auto rules = parse_rules(slurp(kDeploy / "udev" / "60-touchline.rules"), errors);
  auto rule_for = [&](const std::string& key, const std::string& value) -> const UdevRule* {
    for (const auto& r : rules) {
      if (const auto* t = r.find(key); t && t->value == value && t->op == "==") return &r;
    }
    return nullptr;
  };
  // The U2D2 (usb:0403:6014, the boards' Dynamixel adapter): group touchline, /dev/touchline/pantilt.
  const auto* u2d2 = rule_for("ATTRS{idProduct}", "6014");
  ASSERT_NE(u2d2, nullptr);
  EXPECT_EQ(u2d2->find("ATTRS{idVendor}")->value, "0403");
  EXPECT_EQ(u2d2->find("SUBSYSTEM")->value, "tty");
  ASSERT_NE(u2d2->find("GROUP"), nullptr);
  EXPECT_EQ(u2d2->find("SYMLINK")->value, "touchline/pantilt");
  // FTDI adapters: latency_timer 1 ms (drivers/ftdi_latency.cpp suggests the same rule).
  const auto* ftdi = rule_for("DRIVER", "ftdi_sio");
  ASSERT_NE(ftdi, nullptr);
  EXPECT_EQ(ftdi->find("SUBSYSTEM")->value, "usb-serial");
  ASSERT_NE(ftdi->find("ATTR{latency_timer}"), nullptr);
  EXPECT_EQ(ftdi->find("ATTR{latency_timer}")->value, "1");
  EXPECT_EQ(ftdi->find("ATTR{latency_timer}")->op, "=");
  // GPIO chips and hidraw nodes: group touchline.
  for (const char* subsystem : {"gpio", "hidraw"}) {
    const auto* r = rule_for("SUBSYSTEM", subsystem);
    ASSERT_NE(r, nullptr) << subsystem;
    ASSERT_NE(r->find("GROUP"), nullptr) << subsystem;
  }
  // The camera: a stable name for the first capture node of a USB camera.
  const auto* camera = rule_for("SUBSYSTEM", "video4linux");
  ASSERT_NE(camera, nullptr);
  EXPECT_EQ(camera->find("SYMLINK")->value, "touchline/camera");
}
