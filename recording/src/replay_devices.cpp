#include "touchline/recording/replay_devices.hpp"

#include <cstdio>
#include <stdexcept>

#include "codec.hpp"

namespace touchline::recording {

namespace codec {

hal::WheelGeometry geometry_from(const nlohmann::json& f) {
  hal::WheelGeometry g;
  g.base = f.value("base", std::string("differential")) == "omni" ? hal::DriveBase::omni : hal::DriveBase::differential;
  g.wheel_count = f.value("wheel_count", std::size_t{2});
  g.wheel_radius_m = f.value("wheel_radius_m", 0.0);
  g.wheel_base_m = f.value("wheel_base_m", 0.0);
  g.base_radius_m = f.value("base_radius_m", 0.0);
  if (f.contains("wheel_angle_rad")) g.wheel_angle_rad = f["wheel_angle_rad"].get<std::array<double, hal::kMaxWheels>>();
  g.counts_per_revolution = f.value("counts_per_revolution", 0.0);
  g.max_wheel_speed_rad_s = f.value("max_wheel_speed_rad_s", 0.0);
  return g;
}

hal::CameraFormat format_from(const nlohmann::json& f) {
  return {f.value("width", 0U), f.value("height", 0U), static_cast<hal::PixelFormat>(f.value("pixel_format", 0)),
          f.value("frames_per_second", 0.0)};
}

hal::PanTiltLimits pan_tilt_limits_from(const nlohmann::json& f) {
  return {f.value("pan_min_rad", 0.0), f.value("pan_max_rad", 0.0), f.value("tilt_min_rad", 0.0),
          f.value("tilt_max_rad", 0.0), f.value("max_speed_rad_s", 0.0)};
}

hal::RangeLimits range_limits_from(const nlohmann::json& f) {
  return {f.value("min_m", 0.0), f.value("max_m", 0.0), f.value("field_of_view_rad", 0.0)};
}

}  // namespace codec

std::optional<std::string> ReplaySession::divergence() const {
  const std::lock_guard lock(mutex_);
  return divergence_;
}

void ReplaySession::diverge(const std::string& what) {
  const std::lock_guard lock(mutex_);
  if (divergence_) return;
  divergence_ = what;
  diverged_.store(true, std::memory_order_release);
}

namespace {

using hal::Result;

std::string seconds(std::int64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f s", static_cast<double>(ns) * 1e-9);
  return buf;
}

// A device's side of the replay: its records in order, each checked against the call.
class Source {
 public:
  Source(ReplaySession& session, const LogDevice& device, const hal::Clock& clock)
      : session_(session), device_(device), clock_(clock), cursor_(session.log().path(), device.id) {}

  // The record answering `call` with `args` now, or the error to return: the replay has
  // diverged (here or on another device).
  const LogRecord* take(Call call, std::span<const std::byte> args, std::optional<hal::Error>& refused) {
    if (session_.diverged()) {
      refused = hal::Error(hal::ErrorCode::io, device_.role, "the replay has diverged");
      return nullptr;
    }
    const std::int64_t now = (clock_.now() - session_.t0()).count();
    const auto called = [&] {
      std::string s = std::string(to_string(call)) + "(" + describe_args(call, args) + ") at " + seconds(now);
      return s;
    };
    if (!cursor_.next(record_)) {
      // A log cut short (a killed run) ends before the replay's stop: that is no divergence.
      if (call == Call::stop && !session_.log().complete()) {
        ended_ = true;
        return nullptr;
      }
      fail("the software called " + called() + ", after the last of the device's " +
           std::to_string(device_.records) + " records");
      refused = hal::Error(hal::ErrorCode::io, device_.role, "the replay has diverged");
      return nullptr;
    }
    const auto expected = static_cast<std::int64_t>(next_seq_++);
    const auto recorded = [&] {
      return std::string(record_.call ? to_string(*record_.call) : "call " + std::to_string(record_.call_number)) + "(" +
             (record_.call ? describe_args(*record_.call, record_.args) : "") + ") at " + seconds(record_.t_ns);
    };
    std::string why;
    if (record_.seq != expected) {
      why = "record " + std::to_string(expected) + " is missing (dropped while recording: the queue was full)";
    } else if (record_.call != call) {
      why = "the software called " + called() + ", the log has " + recorded();
    } else if (record_.t_ns != now) {
      why = "the software called " + called() + ", the log has it at " + seconds(record_.t_ns);
      const auto& log = session_.log();
      if (log.meta("time_mode") == "real" && (log.meta("slips") != "0" || log.meta("overruns") != "0")) {
        why += " (the recorded run, on the real clock, had " + log.meta("slips") + " slips and " +
               log.meta("overruns") + " overruns: the ticks and releases it skipped, a replay in virtual time runs)";
      }
    } else if (record_.args.size() != args.size() ||
               !std::equal(args.begin(), args.end(), record_.args.begin())) {
      why = "the software called " + called() + ", the log has " + recorded();
    } else if (!record_.error_code.empty() && !record_.error) {
      why = "record " + std::to_string(record_.seq) + " has an error code this touchline does not know: '" +
            record_.error_code + "'";
    }
    if (!why.empty()) {
      fail(why);
      refused = hal::Error(hal::ErrorCode::io, device_.role, "the replay has diverged");
      return nullptr;
    }
    return &record_;
  }

  // The recorded error, with its message as it was.
  static hal::Error error_of(const LogRecord& r) {
    const auto& m = r.error_message;
    const auto colon = m.find(": ");
    if (colon == std::string::npos) return hal::Error(*r.error, "", m);
    return hal::Error(*r.error, std::string_view(m).substr(0, colon), std::string_view(m).substr(colon + 2));
  }

  void fail(const std::string& why) {
    session_.diverge(device_.role + ": record " + std::to_string(record_.seq) + ": " + why);
  }
  hal::Error malformed(const LogRecord& r) {
    fail("record " + std::to_string(r.seq) + " (" + std::string(to_string(*r.call)) + ") has a result of " +
         std::to_string(r.result.size()) + " bytes, not the fields docs/log-format.md gives it");
    return hal::Error(hal::ErrorCode::protocol, device_.role, "malformed record in the log");
  }

  hal::Timestamp t0() const { return session_.t0(); }
  bool ended() const { return ended_; }

 private:
  ReplaySession& session_;
  const LogDevice& device_;
  const hal::Clock& clock_;
  RecordCursor cursor_;
  LogRecord record_;
  std::uint64_t next_seq_ = 0;
  bool ended_ = false;
};

template <class Interface>
class Replay : public Interface {
 public:
  Replay(ReplaySession& session, const LogDevice& device, const hal::Clock& clock)
      : Interface(device.role), source_(session, device, clock), facts_(nlohmann::json::parse(device.facts)) {}

 protected:
  // A call without a result: its recorded success or error.
  Result<void> replay_void(Call call, std::span<const std::byte> args) {
    std::optional<hal::Error> refused;
    const auto* r = source_.take(call, args, refused);
    if (r == nullptr) return refused ? Result<void>(*refused) : Result<void>();
    if (r->error) return this->track(Result<void>(Source::error_of(*r)));
    return this->track(Result<void>());
  }
  // A call with a result, read by `get` from the record's bytes.
  template <class T, class Get>
  Result<T> replay(Call call, std::span<const std::byte> args, Get&& get) {
    std::optional<hal::Error> refused;
    const auto* r = source_.take(call, args, refused);
    if (r == nullptr) return *refused;
    if (r->error) return this->track(Result<T>(Source::error_of(*r)));
    PayloadReader in(r->result);
    T value{};
    if (!get(in, value) || !in.complete()) return source_.malformed(*r);
    return this->track(Result<T>(std::move(value)));
  }

  Result<hal::ConfigureReport> on_configure() override {
    std::optional<hal::Error> refused;
    const auto* r = source_.take(Call::configure, {}, refused);
    if (r == nullptr) return *refused;
    if (r->error) return Source::error_of(*r);
    PayloadReader in(r->result);
    auto report = codec::get_configure(in);
    if (!report || !in.complete()) return source_.malformed(*r);
    return *report;
  }
  Result<void> on_start() override {
    std::optional<hal::Error> refused;
    const auto* r = source_.take(Call::start, {}, refused);
    if (r == nullptr) return *refused;
    return r->error ? Result<void>(Source::error_of(*r)) : Result<void>();
  }
  Result<void> on_stop() override {
    std::optional<hal::Error> refused;
    const auto* r = source_.take(Call::stop, {}, refused);
    if (r == nullptr) return source_.ended() ? Result<void>() : Result<void>(*refused);
    return r->error ? Result<void>(Source::error_of(*r)) : Result<void>();
  }

  template <class... Fields>
  static std::span<const std::byte> args_of(std::array<std::byte, 64>& buf, Fields... fields) {
    PayloadWriter w(buf);
    (w.put(fields), ...);
    return w.written();
  }

  Source source_;
  nlohmann::json facts_;
};

class ReplayDrive final : public Replay<hal::WheelDrive> {
 public:
  ReplayDrive(ReplaySession& s, const LogDevice& d, const hal::Clock& c)
      : Replay(s, d, c), geometry_(codec::geometry_from(facts_)), runs_loops_(facts_.value("runs_loops", false)) {}
  const hal::WheelGeometry& geometry() const override { return geometry_; }
  bool runs_loops() const override { return runs_loops_; }
  Result<void> set_wheel_speeds(const hal::WheelSpeeds& speeds) override {
    std::array<std::byte, 64> buf{};
    PayloadWriter w(buf);
    codec::put(w, speeds);
    return replay_void(Call::set_wheel_speeds, w.written());
  }
  Result<hal::EncoderSample> read_encoders() override {
    const auto t0 = source_.t0();
    return replay<hal::EncoderSample>(Call::read_encoders, {},
                                      [t0](PayloadReader& r, hal::EncoderSample& s) { return codec::get(r, s, t0); });
  }
  Result<void> run_loops(hal::Timestamp now) override {
    std::array<std::byte, 64> buf{};
    PayloadWriter w(buf);
    codec::put_time(w, now, source_.t0());
    return replay_void(Call::run_loops, w.written());
  }

 private:
  hal::WheelGeometry geometry_;
  bool runs_loops_;
};

class ReplayCamera final : public Replay<hal::Camera> {
 public:
  ReplayCamera(ReplaySession& s, const LogDevice& d, const hal::Clock& c)
      : Replay(s, d, c), format_(codec::format_from(facts_)) {}
  hal::CameraFormat format() const override { return format_; }
  Result<hal::FrameView> acquire(hal::Duration timeout) override {
    std::array<std::byte, 64> buf{};
    std::optional<hal::Error> refused;
    const auto* r = source_.take(Call::acquire, args_of(buf, std::int64_t{timeout.count()}), refused);
    if (r == nullptr) return *refused;
    if (r->error) return track(Result<hal::FrameView>(Source::error_of(*r)));
    PayloadReader in(r->result);
    hal::FrameView f;
    std::uint64_t size = 0;
    if (!codec::get_frame_fields(in, f, dropped_, size, source_.t0())) return source_.malformed(*r);
    const auto pixels = in.bytes(size);
    if (!in.complete()) return source_.malformed(*r);
    // The record's buffer holds the pixels until the next call: the frame is released first.
    f.data = pixels;
    return track(Result<hal::FrameView>(f));
  }
  void release(const hal::FrameView&) override {}
  std::uint64_t dropped_frames() const override { return dropped_; }

 private:
  hal::CameraFormat format_;
  std::uint64_t dropped_ = 0;
};

class ReplayCompass final : public Replay<hal::Compass> {
 public:
  using Replay::Replay;
  Result<hal::CompassSample> read() override {
    const auto t0 = source_.t0();
    return replay<hal::CompassSample>(Call::compass_read, {},
                                      [t0](PayloadReader& r, hal::CompassSample& s) { return codec::get(r, s, t0); });
  }
};

class ReplayHead final : public Replay<hal::PanTiltHead> {
 public:
  ReplayHead(ReplaySession& s, const LogDevice& d, const hal::Clock& c)
      : Replay(s, d, c), limits_(codec::pan_tilt_limits_from(facts_)) {}
  hal::PanTiltLimits limits() const override { return limits_; }
  Result<void> command(const hal::PanTiltCommand& goal) override {
    std::array<std::byte, 64> buf{};
    PayloadWriter w(buf);
    codec::put(w, goal);
    return replay_void(Call::head_command, w.written());
  }
  Result<hal::PanTiltState> read_state(hal::Duration timeout) override {
    std::array<std::byte, 64> buf{};
    const auto t0 = source_.t0();
    return replay<hal::PanTiltState>(Call::read_state, args_of(buf, std::int64_t{timeout.count()}),
                                     [t0](PayloadReader& r, hal::PanTiltState& s) { return codec::get(r, s, t0); });
  }

 private:
  hal::PanTiltLimits limits_;
};

class ReplayRange final : public Replay<hal::RangeSensor> {
 public:
  ReplayRange(ReplaySession& s, const LogDevice& d, const hal::Clock& c)
      : Replay(s, d, c), limits_(codec::range_limits_from(facts_)) {}
  hal::RangeLimits limits() const override { return limits_; }
  Result<hal::RangeSample> read() override {
    const auto t0 = source_.t0();
    return replay<hal::RangeSample>(Call::range_read, {},
                                    [t0](PayloadReader& r, hal::RangeSample& s) { return codec::get(r, s, t0); });
  }

 private:
  hal::RangeLimits limits_;
};

class ReplayInputs final : public Replay<hal::DigitalInputs> {
 public:
  ReplayInputs(ReplaySession& s, const LogDevice& d, const hal::Clock& c)
      : Replay(s, d, c), names_(facts_.value("channels", std::vector<std::string>{})) {}
  std::size_t channel_count() const override { return names_.size(); }
  std::string_view channel_name(std::size_t channel) const override { return names_.at(channel); }
  Result<hal::DigitalSample> read(std::size_t channel) override {
    std::array<std::byte, 64> buf{};
    const auto t0 = source_.t0();
    return replay<hal::DigitalSample>(Call::digital_read, args_of(buf, static_cast<std::uint32_t>(channel)),
                                      [t0](PayloadReader& r, hal::DigitalSample& s) { return codec::get(r, s, t0); });
  }
  Result<std::size_t> read_edges(std::span<hal::DigitalEdge> out) override {
    std::array<std::byte, 64> buf{};
    const auto t0 = source_.t0();
    return replay<std::size_t>(Call::read_edges, args_of(buf, static_cast<std::uint32_t>(out.size())),
                               [&](PayloadReader& r, std::size_t& n) {
                                 std::uint32_t count = 0;
                                 if (!r.get(count) || count > out.size()) return false;
                                 for (std::uint32_t i = 0; i < count; ++i) {
                                   r.get(out[i].channel);
                                   r.get_bool(out[i].active);
                                   codec::get_time(r, out[i].stamp, t0);
                                 }
                                 n = count;
                                 return !r.is_short();
                               });
  }

 private:
  std::vector<std::string> names_;
};

class ReplayOutput final : public Replay<hal::DigitalOutput> {
 public:
  using Replay::Replay;
  Result<void> write(bool active) override {
    std::array<std::byte, 64> buf{};
    auto r = replay_void(Call::output_write, args_of(buf, static_cast<std::uint8_t>(active ? 1 : 0)));
    if (r.ok()) commanded_ = active;
    return r;
  }
  bool commanded() const override { return commanded_; }

 private:
  bool commanded_ = false;
};

std::optional<hal::DeviceKind> kind_named(const std::string& name) {
  for (const auto k : {hal::DeviceKind::camera, hal::DeviceKind::pan_tilt, hal::DeviceKind::digital_inputs,
                       hal::DeviceKind::digital_output, hal::DeviceKind::wheel_drive, hal::DeviceKind::compass,
                       hal::DeviceKind::range_sensor}) {
    if (hal::to_string(k) == name) return k;
  }
  return std::nullopt;
}

}  // namespace

std::unique_ptr<hal::Device> ReplaySession::make_device(const std::string& role, const hal::Clock& clock) {
  const LogDevice* d = log_.device(role);
  if (d == nullptr) throw LogError(log_.path() + ": the board has a device '" + role + "', the log has no records of it");
  const auto kind = kind_named(d->kind);
  if (!kind) throw LogError(log_.path() + ": device '" + role + "': expected a device kind, found '" + d->kind + "'");
  try {
    switch (*kind) {
      case hal::DeviceKind::wheel_drive: return std::make_unique<ReplayDrive>(*this, *d, clock);
      case hal::DeviceKind::camera: return std::make_unique<ReplayCamera>(*this, *d, clock);
      case hal::DeviceKind::compass: return std::make_unique<ReplayCompass>(*this, *d, clock);
      case hal::DeviceKind::pan_tilt: return std::make_unique<ReplayHead>(*this, *d, clock);
      case hal::DeviceKind::range_sensor: return std::make_unique<ReplayRange>(*this, *d, clock);
      case hal::DeviceKind::digital_inputs: return std::make_unique<ReplayInputs>(*this, *d, clock);
      case hal::DeviceKind::digital_output: return std::make_unique<ReplayOutput>(*this, *d, clock);
    }
  } catch (const nlohmann::json::exception& e) {
    throw LogError(log_.path() + ": device '" + role + "': its facts are not the JSON object expected: " + e.what());
  }
  throw std::logic_error("make_device: a device kind without a replay device");
}

}  // namespace touchline::recording
