#include "touchline/drivers/dynamixel_pan_tilt.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "touchline/dynamixel/status_error.hpp"

namespace touchline::drivers {

namespace dxl = dynamixel;

namespace {
const dxl::ControlItem& need(const dxl::ModelInfo& model, std::string_view name) {
  const auto* item = model.item(name);
  if (item == nullptr) {
    throw std::invalid_argument("pan/tilt: the " + model.name() + " has no '" + std::string(name) +
                                "' item, which a head needs");
  }
  return *item;
}
const dxl::ControlItem& either(const dxl::ModelInfo& model, std::string_view a, std::string_view b) {
  return model.item(a) != nullptr ? *model.item(a) : need(model, b);
}

// The contiguous window of the control table that holds both items.
struct Window {
  std::uint16_t address;
  std::uint16_t length;
};
Window window_of(const dxl::ControlItem& a, const dxl::ControlItem& b) {
  const auto lo = std::min(a.address, b.address);
  const auto hi = std::max(a.address + a.size, b.address + b.size);
  return {lo, static_cast<std::uint16_t>(hi - lo)};
}
}  // namespace

DynamixelPanTilt::Items DynamixelPanTilt::find_items(const dxl::ModelInfo& m) {
  return {&need(m, "torque_enable"),
          &need(m, "goal_position"),
          &either(m, "moving_speed", "profile_velocity"),
          &need(m, "present_position"),
          &either(m, "present_speed", "present_velocity"),
          &either(m, "cw_angle_limit", "min_position_limit"),
          &either(m, "ccw_angle_limit", "max_position_limit"),
          &need(m, "return_delay_time"),
          &need(m, "status_return_level")};
}

DynamixelPanTilt::DynamixelPanTilt(std::string name, TransportOpener open, DynamixelPanTiltConfig config)
    : PanTiltHead(std::move(name)), open_(std::move(open)), config_(std::move(config)) {
  if (config_.model == nullptr) throw std::invalid_argument("pan/tilt: no servo model given");
  if (config_.model->protocol() != config_.protocol) {
    throw std::invalid_argument("pan/tilt: the " + config_.model->name() + " model file is for protocol " +
                                std::string(dxl::to_string(config_.model->protocol())));
  }
  items_ = find_items(*config_.model);
}

double DynamixelPanTilt::servo_angle(const DynamixelAxis& axis, double head_rad) const {
  return axis.zero_rad + axis.direction * head_rad;
}
double DynamixelPanTilt::head_angle(const DynamixelAxis& axis, double servo_rad) const {
  return axis.direction * (servo_rad - axis.zero_rad);
}

hal::Result<hal::ConfigureReport> DynamixelPanTilt::on_configure() {
  bus_.reset();
  port_.reset();
  auto port = open_();
  if (!port) return hal::Error(port.error().code(), name(), port.error().message());  // "pan_tilt: /dev/ttyUSB0: ..."
  port_ = std::move(*port);
  dxl::BusOptions options;
  options.protocol = config_.protocol;
  options.name = name();
  options.latency_allowance = config_.latency_allowance;
  options.trace = config_.trace;
  bus_ = std::make_unique<dxl::DynamixelBus>(*port_, options);

  std::string adjustments;
  for (const DynamixelAxis* axis : {&config_.pan, &config_.tilt}) {
    auto ping = bus_->ping(axis->id);
    if (!ping) return ping.error();
    if (ping->model_number != config_.model->model_number()) {
      const auto* found = dxl::find_model_by_number(ping->model_number, config_.protocol);
      return hal::Error::format(hal::ErrorCode::invalid_argument, name(),
                                "ID %u is a %s (model number %u), the board says %s", axis->id,
                                found ? found->name().c_str() : "servo touchline does not know", ping->model_number,
                                config_.model->name().c_str());
    }
    // The status return level first (with the factory one assumed, every servo answers a
    // read), then the return delay the timeouts need.
    auto level = bus_->read_item(axis->id, *items_.return_level);
    if (!level) return level.error();
    auto delay = bus_->read_item(axis->id, *items_.return_delay);
    if (!delay) return delay.error();
    dxl::ServoLink link;
    link.id = axis->id;
    link.status_return_level = static_cast<std::uint8_t>(*level);
    link.return_delay = hal::from_seconds(dxl::to_si(*items_.return_delay, *delay));
    if (auto set = bus_->set_link(link); !set) return set.error();
    if (link.status_return_level == 0) {
      return hal::Error::format(hal::ErrorCode::not_supported, name(),
                                "ID %u has status return level 0: it answers no read, so its position cannot be known",
                                axis->id);
    }

    auto lo = bus_->read_item(axis->id, *items_.min_limit);
    if (!lo) return lo.error();
    auto hi = bus_->read_item(axis->id, *items_.max_limit);
    if (!hi) return hi.error();
    if (*lo == 0 && *hi == 0) {
      return hal::Error::format(hal::ErrorCode::invalid_argument, name(),
                                "ID %u is in wheel mode (both angle limits 0): a head needs joint mode", axis->id);
    }
    // The servo's range in head angles (a reversed axis swaps the ends).
    const double a = head_angle(*axis, dxl::to_si(*items_.min_limit, *lo));
    const double b = head_angle(*axis, dxl::to_si(*items_.max_limit, *hi));
    const double servo_min = std::min(a, b), servo_max = std::max(a, b);
    const bool is_pan = axis == &config_.pan;
    double& want_min = is_pan ? config_.limits.pan_min_rad : config_.limits.tilt_min_rad;
    double& want_max = is_pan ? config_.limits.pan_max_rad : config_.limits.tilt_max_rad;
    char note[160];
    if (want_min < servo_min - 1e-9) {
      std::snprintf(note, sizeof note, "%s%s minimum %.1f deg raised to the servo's %.1f deg", adjustments.empty() ? "" : "; ",
                    is_pan ? "pan" : "tilt", want_min * 180.0 / std::numbers::pi, servo_min * 180.0 / std::numbers::pi);
      adjustments += note;
      want_min = servo_min;
    }
    if (want_max > servo_max + 1e-9) {
      std::snprintf(note, sizeof note, "%s%s maximum %.1f deg lowered to the servo's %.1f deg", adjustments.empty() ? "" : "; ",
                    is_pan ? "pan" : "tilt", want_max * 180.0 / std::numbers::pi, servo_max * 180.0 / std::numbers::pi);
      adjustments += note;
      want_max = servo_max;
    }
  }
  faulted_ = false;
  line_lost_ = false;
  reopens_ = 0;
  if (!adjustments.empty()) return hal::ConfigureReport::adjusted(adjustments);
  return hal::ConfigureReport::valid();
}

hal::Result<void> DynamixelPanTilt::set_torque(bool on) {
  const std::uint8_t value = on ? 1 : 0;
  const std::array<dxl::SyncWriteEntry, 2> entries = {dxl::SyncWriteEntry{config_.pan.id, {&value, 1}},
                                                      dxl::SyncWriteEntry{config_.tilt.id, {&value, 1}}};
  return bus_->sync_write(items_.torque_enable->address, 1, entries);
}

hal::Result<void> DynamixelPanTilt::on_start() {
  auto on = set_torque(true);
  if (!on) return on;
  // Hold where the head is: the goal in force is the present position, clamped into the
  // limits (a head switched off may have been turned by hand).
  auto state = read_now();
  if (!state) return state.error();
  const auto& l = config_.limits;
  return write_goal({std::clamp(state->pan_rad, l.pan_min_rad, l.pan_max_rad),
                     std::clamp(state->tilt_rad, l.tilt_min_rad, l.tilt_max_rad), 0.0});
}

hal::Result<void> DynamixelPanTilt::on_stop() {
  if (!bus_) return hal::ok();
  return set_torque(false);
}

void DynamixelPanTilt::note_recovery(const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(recovery_text_.data(), recovery_text_.size(), fmt, args);
  va_end(args);
  recovery_length_ = n < 0 ? 0 : std::min(static_cast<std::size_t>(n), recovery_text_.size() - 1);
}

hal::Result<void> DynamixelPanTilt::check_fault(const dxl::Reply& reply) {
  if (!reply.answered || !dxl::is_hardware_fault(config_.protocol, reply.error)) return hal::ok();
  std::array<char, 96> names{};
  const auto what = dxl::format_status_error(config_.protocol, reply.error, names);
  if (!faulted_) {
    faulted_ = true;
    faulted_id_ = reply.id;
    faulted_error_ = reply.error;
    recover_at_ = port_->now() + config_.recovery_backoff;
  }
  return hal::Error::format(hal::ErrorCode::device_fault, name(), "ID %u reports %.*s; recovery in %lld ms", reply.id,
                            static_cast<int>(what.size()), what.data(),
                            static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                                       std::max(recover_at_ - port_->now(), hal::Duration{0}))
                                                       .count()));
}

// After the back-off: 1.0 servos clear overload and overheating when torque is enabled
// again; 2.0 servos keep the hardware error until they are rebooted.
void DynamixelPanTilt::maybe_recover() {
  if (!faulted_ || port_->now() < recover_at_) return;
  std::array<char, 96> names{};
  const auto what = dxl::format_status_error(config_.protocol, faulted_error_, names);
  const long long backoff =
      static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(config_.recovery_backoff).count());
  if (config_.protocol == dxl::Protocol::v2) {
    if (auto r = bus_->reboot(faulted_id_); !r) {
      recover_at_ = port_->now() + config_.recovery_backoff;  // try again later
      note_recovery("ID %u %.*s: reboot failed (%.*s), retrying", faulted_id_, static_cast<int>(what.size()), what.data(),
                    static_cast<int>(r.error().message().size()), r.error().message().data());
      return;
    }
  }
  if (auto on = set_torque(true); !on) {
    recover_at_ = port_->now() + config_.recovery_backoff;
    note_recovery("ID %u %.*s: torque on failed, retrying", faulted_id_, static_cast<int>(what.size()), what.data());
    return;
  }
  ++recoveries_;
  note_recovery("ID %u %.*s: %s after %lld ms", faulted_id_, static_cast<int>(what.size()), what.data(),
                config_.protocol == dxl::Protocol::v2 ? "rebooted, torque re-enabled" : "torque re-enabled", backoff);
  faulted_ = false;
}

template <class T>
hal::Result<T> DynamixelPanTilt::note_loss(hal::Result<T> result) {
  if (!result.ok() && result.error().code() == hal::ErrorCode::disconnected && !line_lost_) {
    line_lost_ = true;
    next_reopen_ = port_->now() + config_.reopen_interval;
  }
  return result;
}

hal::Result<void> DynamixelPanTilt::reconnect() {
  const hal::Timestamp now = port_->now();
  if (now < next_reopen_) {
    return hal::Error::format(hal::ErrorCode::disconnected, name(), "%.*s lost; next reopen in %lld ms",
                              static_cast<int>(port_->describe().size()), port_->describe().data(),
                              static_cast<long long>(
                                  std::chrono::duration_cast<std::chrono::milliseconds>(next_reopen_ - now).count()));
  }
  next_reopen_ = now + config_.reopen_interval;
  if (auto reopened = port_->reopen(); !reopened) {
    return hal::Error(reopened.error().code(), name(), reopened.error().message());
  }
  // The servos may have lost power with the adapter (a U2D2 with its power hub): torque on again.
  if (auto on = set_torque(true); !on) return on;
  line_lost_ = false;
  ++reopens_;
  return hal::ok();
}

hal::Result<void> DynamixelPanTilt::command(const hal::PanTiltCommand& goal) {
  if (auto active = require_active(); !active) return active;
  if (line_lost_) {
    if (auto back = reconnect(); !back) return track(back);
  }
  maybe_recover();
  return track(note_loss(write_goal(goal)));
}

hal::Result<void> DynamixelPanTilt::write_goal(const hal::PanTiltCommand& goal) {
  const auto& l = config_.limits;
  if (!(goal.pan_rad >= l.pan_min_rad && goal.pan_rad <= l.pan_max_rad && goal.tilt_rad >= l.tilt_min_rad &&
        goal.tilt_rad <= l.tilt_max_rad)) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, name(),
                              "goal pan %.1f, tilt %.1f deg is outside the head's limits",
                              goal.pan_rad * 180.0 / std::numbers::pi, goal.tilt_rad * 180.0 / std::numbers::pi);
  }
  const Window w = window_of(*items_.goal_position, *items_.goal_speed);
  std::array<std::array<std::uint8_t, 16>, 2> bytes{};
  std::array<dxl::SyncWriteEntry, 2> entries{};
  const std::array<const DynamixelAxis*, 2> axes = {&config_.pan, &config_.tilt};
  const std::array<double, 2> targets = {goal.pan_rad, goal.tilt_rad};
  const double speed = goal.speed_rad_s > 0.0 ? std::min(goal.speed_rad_s, l.max_speed_rad_s) : l.max_speed_rad_s;
  for (std::size_t i = 0; i < 2; ++i) {
    auto position = dxl::to_raw(*items_.goal_position, servo_angle(*axes[i], targets[i]));
    if (!position) return position.error();
    // 0 means "as fast as the servo can" in both protocols, so a slow speed that rounds
    // to 0 counts is sent as 1.
    auto raw_speed = dxl::to_raw(*items_.goal_speed, std::min(speed, dxl::to_si(*items_.goal_speed, items_.goal_speed->max_raw)));
    if (!raw_speed) return raw_speed.error();
    auto slot = std::span<std::uint8_t>(bytes[i].data(), w.length);
    dxl::encode_raw(*items_.goal_position, *position, slot.subspan(items_.goal_position->address - w.address, items_.goal_position->size));
    dxl::encode_raw(*items_.goal_speed, std::max<std::int64_t>(*raw_speed, 1),
                    slot.subspan(items_.goal_speed->address - w.address, items_.goal_speed->size));
    entries[i] = {axes[i]->id, slot};
  }
  auto written = bus_->sync_write(w.address, w.length, entries);
  if (!written) return written;
  last_.commanded_pan_rad = goal.pan_rad;
  last_.commanded_tilt_rad = goal.tilt_rad;
  return hal::ok();
}

hal::Result<hal::PanTiltState> DynamixelPanTilt::read_state(hal::Duration timeout) {
  if (auto active = require_active(); !active) return active.error();
  const Window w = window_of(*items_.present_position, *items_.present_speed);
  // The caller's timeout bounds the whole read: refuse at once one that cannot fit.
  const auto& link_pan = bus_->link(config_.pan.id);
  const auto& link_tilt = bus_->link(config_.tilt.id);
  const std::size_t sent = config_.protocol == dxl::Protocol::v1 ? 8 : 14 + 2;
  const std::size_t reply = (config_.protocol == dxl::Protocol::v1 ? 6 : 11) + w.length;
  const auto needed = bus_->reply_timeout(sent, reply, link_pan.return_delay) +
                      bus_->reply_timeout(config_.protocol == dxl::Protocol::v1 ? sent : 0, reply, link_tilt.return_delay);
  if (needed > timeout) {
    return track(hal::Result<hal::PanTiltState>(hal::Error::format(
        hal::ErrorCode::invalid_argument, name(), "a %lld us timeout is shorter than the %lld us the two replies may take",
        static_cast<long long>(std::chrono::duration_cast<std::chrono::microseconds>(timeout).count()),
        static_cast<long long>(std::chrono::duration_cast<std::chrono::microseconds>(needed).count()))));
  }
  if (line_lost_) {
    if (auto back = reconnect(); !back) return track(hal::Result<hal::PanTiltState>(back.error()));
  }
  maybe_recover();
  return track(note_loss(read_now()));
}

hal::Result<hal::PanTiltState> DynamixelPanTilt::read_now() {
  const Window w = window_of(*items_.present_position, *items_.present_speed);
  std::array<std::uint8_t, 32> data{};
  std::array<dxl::Reply, 2> replies{};
  const std::array<std::uint8_t, 2> ids = {config_.pan.id, config_.tilt.id};
  auto read = bus_->sync_read(w.address, w.length, ids, std::span<std::uint8_t>(data.data(), 2u * w.length), replies);
  if (!read) return read.error();
  for (const auto& r : replies) {
    if (auto fault = check_fault(r); !fault) return fault.error();
  }
  hal::PanTiltState s = last_;
  const std::array<const DynamixelAxis*, 2> axes = {&config_.pan, &config_.tilt};
  std::array<double, 2> angle{}, speed{};
  for (std::size_t i = 0; i < 2; ++i) {
    const auto slot = std::span<const std::uint8_t>(data.data() + i * w.length, w.length);
    const auto pos = dxl::decode_raw(*items_.present_position,
                                     slot.subspan(items_.present_position->address - w.address, items_.present_position->size));
    const auto spd = dxl::decode_raw(*items_.present_speed,
                                     slot.subspan(items_.present_speed->address - w.address, items_.present_speed->size));
    angle[i] = head_angle(*axes[i], dxl::to_si(*items_.present_position, pos));
    speed[i] = std::abs(dxl::to_si(*items_.present_speed, spd));
  }
  s.pan_rad = angle[0];
  s.tilt_rad = angle[1];
  s.speed_rad_s = std::max(speed[0], speed[1]);
  // Moving: either axis turning, or further from its goal than one count.
  const double count = items_.present_position->scale;
  s.moving = s.speed_rad_s > 0.0 || std::abs(s.pan_rad - s.commanded_pan_rad) > 1.5 * count ||
             std::abs(s.tilt_rad - s.commanded_tilt_rad) > 1.5 * count;
  s.stamp = replies[0].sent_at;
  last_ = s;
  return s;
}

}  // namespace touchline::drivers
