// GpioInput, GpioOutput and the name resolution both GPIO backends share (gpio.hpp).

#include "touchline/drivers/gpio.hpp"

#include <charconv>

#include "touchline/hal/spelling.hpp"

namespace touchline::drivers {

using hal::ErrorCode;

std::string_view to_string(GpioBias bias) {
  switch (bias) {
    case GpioBias::as_is: return "as-is";
    case GpioBias::disable: return "disable";
    case GpioBias::pull_up: return "pull-up";
    case GpioBias::pull_down: return "pull-down";
  }
  return "?";
}

GpioBias gpio_bias_named(std::string_view name) {
  for (GpioBias b : {GpioBias::disable, GpioBias::pull_up, GpioBias::pull_down}) {
    if (name == to_string(b)) return b;
  }
  return GpioBias::as_is;
}

namespace {

// "a, b, c" until `budget` characters, then ", ...". An error message holds 159
// characters: the list says as much as fits and the nearest match goes first.
std::string join_some(const std::vector<std::string>& items, std::size_t budget) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string next = (i ? ", " : "") + items[i];
    if (out.size() + next.size() > budget) return out + ", ...";
    out += next;
  }
  return out;
}

std::string with_hint(std::string_view wanted, const std::vector<std::string>& names) {
  const std::string near = hal::nearest_match(wanted, names);
  return near.empty() ? std::string{} : " (did you mean '" + near + "'?)";
}

}  // namespace

hal::Result<std::size_t> find_gpio_chip(std::string_view wanted, std::string_view line,
                                        std::span<const GpioChipInfo> chips) {
  if (wanted.empty()) return hal::Error(ErrorCode::invalid_argument, "gpio", "no chip given");
  std::string_view name = wanted;
  if (name.starts_with("/dev/")) name.remove_prefix(5);
  for (std::size_t i = 0; i < chips.size(); ++i) {
    if (chips[i].name == name || chips[i].label == wanted) return i;
  }
  const std::string asked = std::string(wanted) + " line " + std::string(line);
  if (chips.empty()) {
    return hal::Error(ErrorCode::disconnected, asked, "no such GPIO chip: this machine has none (no /dev/gpiochip*)");
  }
  std::vector<std::string> names, listed;
  for (const auto& c : chips) {
    names.push_back(c.name);
    names.push_back(c.label);
    listed.push_back(c.name + " (" + c.label + ")");
  }
  const std::string head = "no such GPIO chip" + with_hint(wanted, names) + "; chips are: ";
  const std::size_t used = asked.size() + 2 + head.size() + 6;
  const std::size_t room = hal::Error::kMessageCapacity > used + 8 ? hal::Error::kMessageCapacity - used : 8;
  return hal::Error(ErrorCode::disconnected, asked, head + join_some(listed, room));
}

hal::Result<unsigned> find_gpio_line(const GpioChipInfo& chip, std::string_view wanted) {
  const auto count = chip.line_names.size();
  if (wanted.empty()) return hal::Error(ErrorCode::invalid_argument, chip.name, "no line given");
  unsigned offset = 0;
  const auto [end, ec] = std::from_chars(wanted.data(), wanted.data() + wanted.size(), offset);
  if (ec == std::errc{} && end == wanted.data() + wanted.size()) {
    if (offset < count) return offset;
    return hal::Error::format(ErrorCode::disconnected, chip.name, "no line %u: %s has %zu lines (offsets 0 to %zu)",
                              offset, chip.label.c_str(), count, count ? count - 1 : 0);
  }
  for (unsigned i = 0; i < count; ++i) {
    if (chip.line_names[i] == wanted) return i;
  }
  std::vector<std::string> named;
  for (const auto& n : chip.line_names) {
    if (!n.empty()) named.push_back(n);
  }
  const std::string head = "no line '" + std::string(wanted) + "' (" + chip.label + ", " + std::to_string(count) +
                           " lines)" + with_hint(wanted, named);
  if (named.empty()) return hal::Error(ErrorCode::disconnected, chip.name, head + "; its lines have no names: give an offset");
  const std::string lead = head + "; lines are: ";
  const std::size_t room = hal::Error::kMessageCapacity > lead.size() + chip.name.size() + 8
                               ? hal::Error::kMessageCapacity - lead.size() - chip.name.size() - 8
                               : 8;
  return hal::Error(ErrorCode::disconnected, chip.name, lead + join_some(named, room));
}

std::string describe_gpio_line(const GpioChipInfo& chip, unsigned offset) {
  std::string d = chip.name + " line " + std::to_string(offset);
  if (offset < chip.line_names.size() && !chip.line_names[offset].empty()) d += " (" + chip.line_names[offset] + ")";
  return d;
}

hal::Result<GpioInput> GpioInput::open(const GpioLineSpec& spec, GpioBackend& backend) {
  auto r = backend.request(spec, GpioDirection::input, false);
  if (!r) return r.error();
  return GpioInput(std::move(*r));
}

hal::Result<GpioOutput> GpioOutput::open(const GpioLineSpec& spec, bool initial_active, GpioBackend& backend) {
  auto r = backend.request(spec, GpioDirection::output, initial_active);
  if (!r) return r.error();
  return GpioOutput(std::move(*r), initial_active);
}

hal::Result<void> GpioOutput::set(bool active) {
  auto r = line_->set(active);
  if (r) commanded_ = active;
  return r;
}

}  // namespace touchline::drivers
