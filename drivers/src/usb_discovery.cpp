#include "touchline/drivers/usb_discovery.hpp"

#include <libusb.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace touchline::drivers {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kPrefix = "usb:";
constexpr const char* kForm = "expected usb:VVVV:PPPP[:SERIAL], e.g. usb:0403:6014";

bool parse_hex4(std::string_view s, std::uint16_t& out) {
  if (s.size() != 4) return false;
  unsigned v = 0;
  for (char c : s) {
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
    v = v * 16 + static_cast<unsigned>(std::isdigit(static_cast<unsigned char>(c)) ? c - '0'
                                                                                   : std::tolower(c) - 'a' + 10);
  }
  out = static_cast<std::uint16_t>(v);
  return true;
}

std::string hex4(std::uint16_t v) {
  char text[8];
  std::snprintf(text, sizeof text, "%04x", v);
  return text;
}

// One line of a sysfs attribute, without its newline; empty when absent.
std::string read_attribute(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (!line.empty() && (line.back() == '\n' || line.back() == ' ')) line.pop_back();
  return line;
}

// "ttyACM10" -> 10, for ordering nodes by number rather than by text.
long node_number(const std::string& name) {
  std::size_t i = name.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(name[i - 1]))) --i;
  long n = 0;
  for (std::size_t k = i; k < name.size() && k < i + 9; ++k) n = n * 10 + (name[k] - '0');
  return i < name.size() ? n : -1;
}

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

// The nodes under one interface directory. Real directories only: sysfs's symlinks
// (driver, subsystem, port, ...) lead all over the tree.
void collect_nodes(const fs::path& interface, const std::string& dev_root, std::vector<UsbNode>& out) {
  std::error_code ec;
  fs::recursive_directory_iterator it(interface, fs::directory_options::skip_permission_denied, ec);
  for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it.depth() > 3) {
      it.disable_recursion_pending();
      continue;
    }
    if (!it->is_directory(ec) || it->is_symlink(ec)) {
      if (it->is_symlink(ec)) it.disable_recursion_pending();
      continue;
    }
    const std::string name = it->path().filename().string();
    const std::string parent = it->path().parent_path().filename().string();
    // cdc_acm: <interface>/tty/ttyACM0; usb-serial: <interface>/ttyUSB0/tty/ttyUSB0;
    // uvcvideo: <interface>/video4linux/video0; hid: <interface>/<hid device>/hidraw/hidraw0.
    if (parent == "tty" && (starts_with(name, "ttyACM") || starts_with(name, "ttyUSB"))) {
      out.push_back({UsbNodeKind::serial, dev_root + "/" + name});
    } else if (parent == "video4linux" && starts_with(name, "video")) {
      out.push_back({UsbNodeKind::video, dev_root + "/" + name});
    } else if (parent == "hidraw" && starts_with(name, "hidraw")) {
      out.push_back({UsbNodeKind::hidraw, dev_root + "/" + name});
    }
  }
}

std::string sysfs_name_of(const UsbListedDevice& d) {
  if (d.ports.empty()) return "usb" + std::to_string(d.bus);
  std::string name = std::to_string(d.bus) + "-";
  for (std::size_t i = 0; i < d.ports.size(); ++i) name += (i ? "." : "") + std::to_string(d.ports[i]);
  return name;
}

class LibusbBackend final : public UsbBackend {
 public:
  hal::Result<std::vector<UsbListedDevice>> list() override {
    libusb_context* ctx = nullptr;
    if (const int r = libusb_init(&ctx); r != 0) {
      return hal::Error::format(hal::ErrorCode::io, "usb", "libusb_init: %s (is usbfs at /dev/bus/usb?)",
                                libusb_strerror(r));
    }
    libusb_device** devices = nullptr;
    const ssize_t n = libusb_get_device_list(ctx, &devices);
    if (n < 0) {
      libusb_exit(ctx);
      return hal::Error::format(hal::ErrorCode::io, "usb", "libusb_get_device_list: %s",
                                libusb_strerror(static_cast<int>(n)));
    }
    std::vector<UsbListedDevice> out;
    for (ssize_t i = 0; i < n; ++i) {
      libusb_device_descriptor desc{};
      if (libusb_get_device_descriptor(devices[i], &desc) != 0) continue;
      UsbListedDevice d;
      d.vendor = desc.idVendor;
      d.product = desc.idProduct;
      d.bus = libusb_get_bus_number(devices[i]);
      std::uint8_t ports[8];
      const int depth = libusb_get_port_numbers(devices[i], ports, sizeof ports);
      if (depth > 0) d.ports.assign(ports, ports + depth);
      out.push_back(std::move(d));
    }
    libusb_free_device_list(devices, 1);
    libusb_exit(ctx);
    return out;
  }

  UsbStrings descriptor_strings(const UsbListedDevice& wanted) override {
    UsbStrings s;
    libusb_context* ctx = nullptr;
    if (libusb_init(&ctx) != 0) return s;
    libusb_device** devices = nullptr;
    const ssize_t n = libusb_get_device_list(ctx, &devices);
    for (ssize_t i = 0; i < n; ++i) {
      std::uint8_t ports[8];
      const int depth = libusb_get_port_numbers(devices[i], ports, sizeof ports);
      if (libusb_get_bus_number(devices[i]) != wanted.bus || depth != static_cast<int>(wanted.ports.size()) ||
          !std::equal(wanted.ports.begin(), wanted.ports.end(), ports)) {
        continue;
      }
      libusb_device_descriptor desc{};
      libusb_device_handle* h = nullptr;
      if (libusb_get_device_descriptor(devices[i], &desc) != 0 || libusb_open(devices[i], &h) != 0) break;
      auto text = [&](std::uint8_t index) {
        unsigned char buf[256];
        const int len = index != 0 ? libusb_get_string_descriptor_ascii(h, index, buf, sizeof buf) : 0;
        return len > 0 ? std::string(reinterpret_cast<char*>(buf), static_cast<std::size_t>(len)) : std::string();
      };
      s = {text(desc.iSerialNumber), text(desc.iManufacturer), text(desc.iProduct)};
      libusb_close(h);
      break;
    }
    if (n >= 0) libusb_free_device_list(devices, 1);
    libusb_exit(ctx);
    return s;
  }

  bool has_hotplug() const override { return libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0; }
};

}  // namespace

std::string UsbName::text() const {
  return "usb:" + hex4(vendor) + ":" + hex4(product) + (serial.empty() ? "" : ":" + serial);
}

bool is_usb_name(std::string_view name) { return starts_with(name, kPrefix); }

hal::Result<UsbName> parse_usb_name(std::string_view name) {
  const std::string text = "'" + std::string(name) + "'";  // quoted: a name may end in ':'
  if (!is_usb_name(name)) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, text, "not a USB name (%s)", kForm);
  }
  std::string_view rest = name.substr(kPrefix.size());
  const std::size_t colon1 = rest.find(':');
  const std::string_view vendor = rest.substr(0, colon1);
  UsbName out;
  if (!parse_hex4(vendor, out.vendor)) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, text, "the vendor id '%.*s' is not 4 hex digits (%s)",
                              static_cast<int>(vendor.size()), vendor.data(), kForm);
  }
  if (colon1 == std::string_view::npos) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, text, "no product id after the vendor id (%s)",
                              kForm);
  }
  rest = rest.substr(colon1 + 1);
  const std::size_t colon2 = rest.find(':');
  const std::string_view product = rest.substr(0, colon2);
  if (!parse_hex4(product, out.product)) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, text, "the product id '%.*s' is not 4 hex digits (%s)",
                              static_cast<int>(product.size()), product.data(), kForm);
  }
  if (colon2 != std::string_view::npos) {
    const std::string_view serial = rest.substr(colon2 + 1);
    if (serial.empty()) {
      return hal::Error::format(hal::ErrorCode::invalid_argument, text, "empty serial after the product id (%s)",
                                kForm);
    }
    for (char c : serial) {
      if (!std::isgraph(static_cast<unsigned char>(c))) {
        return hal::Error::format(hal::ErrorCode::invalid_argument, text,
                                  "the serial has a space or control character (printable ASCII expected)");
      }
    }
    out.serial = std::string(serial);
  }
  return out;
}

std::string_view to_string(UsbNodeKind kind) {
  switch (kind) {
    case UsbNodeKind::serial: return "serial";
    case UsbNodeKind::video: return "video";
    case UsbNodeKind::hidraw: return "hidraw";
  }
  return "?";
}

std::unique_ptr<UsbBackend> make_libusb_backend() { return std::make_unique<LibusbBackend>(); }

std::string UsbDevice::id_text() const { return hex4(vendor) + ":" + hex4(product); }

bool UsbDevice::matches(const UsbName& name) const {
  return vendor == name.vendor && product == name.product && (name.serial.empty() || serial == name.serial);
}

UsbDiscovery::UsbDiscovery(UsbBackend& backend, UsbDiscoveryRoots roots) : backend_(backend), roots_(std::move(roots)) {}

hal::Result<std::vector<UsbDevice>> UsbDiscovery::devices() const {
  auto listed = backend_.list();
  if (!listed) return listed.error();
  std::vector<UsbDevice> out;
  for (const auto& l : *listed) {
    if (l.ports.empty()) continue;  // a root hub: part of the host, not a device
    UsbDevice d;
    d.vendor = l.vendor;
    d.product = l.product;
    d.sysfs_name = sysfs_name_of(l);
    const fs::path dir = fs::path(roots_.sysfs) / "bus/usb/devices" / d.sysfs_name;
    d.sysfs_path = dir.string();
    d.serial = read_attribute(dir / "serial");
    d.manufacturer = read_attribute(dir / "manufacturer");
    d.product_name = read_attribute(dir / "product");
    std::error_code ec;
    if (d.serial.empty() && d.manufacturer.empty() && d.product_name.empty()) {
      // sysfs has none (no entry: sysfs not mounted; or a device without them): only then
      // open the device through libusb for its string descriptors.
      const UsbStrings s = backend_.descriptor_strings(l);
      d.serial = s.serial;
      d.manufacturer = s.manufacturer;
      d.product_name = s.product;
    }
    // The interfaces are the subdirectories "<name>:<config>.<interface>".
    std::vector<fs::path> interfaces;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (starts_with(e.path().filename().string(), d.sysfs_name + ":")) interfaces.push_back(e.path());
    }
    std::sort(interfaces.begin(), interfaces.end());
    for (const auto& i : interfaces) collect_nodes(i, roots_.dev, d.nodes);
    std::stable_sort(d.nodes.begin(), d.nodes.end(), [](const UsbNode& a, const UsbNode& b) {
      if (a.kind != b.kind) return a.kind < b.kind;
      const auto na = fs::path(a.path).filename().string(), nb = fs::path(b.path).filename().string();
      const auto pa = na.substr(0, na.find_first_of("0123456789")), pb = nb.substr(0, nb.find_first_of("0123456789"));
      if (pa != pb) return pa < pb;
      return node_number(na) < node_number(nb);
    });
    out.push_back(std::move(d));
  }
  std::sort(out.begin(), out.end(), [](const UsbDevice& a, const UsbDevice& b) { return a.sysfs_name < b.sysfs_name; });
  return out;
}

hal::Result<std::vector<std::string>> UsbDiscovery::resolve(const UsbName& name, UsbNodeKind kind) const {
  auto all = devices();
  if (!all) return all.error();
  return resolve_in(*all, name, kind);
}

hal::Result<std::vector<std::string>> UsbDiscovery::resolve_in(const std::vector<UsbDevice>& devices,
                                                               const UsbName& name, UsbNodeKind kind) {
  std::vector<const UsbDevice*> matching;
  for (const auto& d : devices) {
    if (d.matches(name)) matching.push_back(&d);
  }
  const std::string wanted = name.text();
  if (matching.empty()) {
    return hal::Error::format(hal::ErrorCode::disconnected, wanted, "no such USB device is plugged in");
  }
  if (matching.size() > 1) {
    std::string list;
    for (const auto* d : matching) {
      list += (list.empty() ? "" : ", ") + d->sysfs_name + " serial " + (d->serial.empty() ? "(none)" : d->serial);
    }
    return hal::Error::format(hal::ErrorCode::invalid_argument, wanted,
                              "%zu devices match (%s): add the serial, usb:VVVV:PPPP:SERIAL", matching.size(),
                              list.c_str());
  }
  std::vector<std::string> nodes;
  for (const auto& n : matching.front()->nodes) {
    if (n.kind == kind) nodes.push_back(n.path);
  }
  if (nodes.empty()) {
    return hal::Error::format(hal::ErrorCode::disconnected, wanted, "USB %s has no %s node (yet? its driver loaded?)",
                              matching.front()->sysfs_name.c_str(), std::string(to_string(kind)).c_str());
  }
  return nodes;
}

}  // namespace touchline::drivers
