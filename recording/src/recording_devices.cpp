#include "touchline/recording/recording_devices.hpp"

#include <array>
#include <stdexcept>

#include "codec.hpp"

namespace touchline::recording {

namespace codec {

nlohmann::json facts_of(const hal::Device& device) {
  nlohmann::json f = nlohmann::json::object();
  if (const auto* d = dynamic_cast<const hal::WheelDrive*>(&device)) {
    const auto& g = d->geometry();
    f["base"] = g.base == hal::DriveBase::omni ? "omni" : "differential";
    f["wheel_count"] = g.wheel_count;
    f["wheel_radius_m"] = g.wheel_radius_m;
    f["wheel_base_m"] = g.wheel_base_m;
    f["base_radius_m"] = g.base_radius_m;
    f["wheel_angle_rad"] = g.wheel_angle_rad;
    f["counts_per_revolution"] = g.counts_per_revolution;
    f["max_wheel_speed_rad_s"] = g.max_wheel_speed_rad_s;
    f["runs_loops"] = d->runs_loops();
  } else if (const auto* c = dynamic_cast<const hal::Camera*>(&device)) {
    const auto fmt = c->format();
    f["width"] = fmt.width;
    f["height"] = fmt.height;
    f["pixel_format"] = static_cast<int>(fmt.pixel_format);
    f["frames_per_second"] = fmt.frames_per_second;
  } else if (const auto* h = dynamic_cast<const hal::PanTiltHead*>(&device)) {
    const auto l = h->limits();
    f["pan_min_rad"] = l.pan_min_rad;
    f["pan_max_rad"] = l.pan_max_rad;
    f["tilt_min_rad"] = l.tilt_min_rad;
    f["tilt_max_rad"] = l.tilt_max_rad;
    f["max_speed_rad_s"] = l.max_speed_rad_s;
  } else if (const auto* r = dynamic_cast<const hal::RangeSensor*>(&device)) {
    const auto l = r->limits();
    f["min_m"] = l.min_m;
    f["max_m"] = l.max_m;
    f["field_of_view_rad"] = l.field_of_view_rad;
  } else if (const auto* in = dynamic_cast<const hal::DigitalInputs*>(&device)) {
    std::vector<std::string> names;
    for (std::size_t i = 0; i < in->channel_count(); ++i) names.emplace_back(in->channel_name(i));
    f["channels"] = names;
  }
  return f;
}

}  // namespace codec

namespace {

constexpr std::size_t kSmallPayload = 256;  // every payload but a frame's bytes and read_edges'

// What every recording device shares: where its records go.
// Uncompressed pixels through the delta filter at the distance of one pixel's same
// component (a YUYV pair's four bytes), MJPEG's already compressed bytes deflated as they are.
Encoding frame_encoding(const hal::Result<hal::FrameView>& r) {
  if (!r.ok()) return {};
  switch (r->pixel_format) {
    case hal::PixelFormat::yuyv: return {true, 4};
    case hal::PixelFormat::rgb24: return {true, 3};
    case hal::PixelFormat::grey: return {true, 1};
    case hal::PixelFormat::mjpeg: return {true, 0};
  }
  return {true, 0};
}

class Tap {
 public:
  Tap(Recorder& recorder, int id, const hal::Clock& clock) : recorder_(recorder), id_(id), clock_(clock) {}

  hal::Timestamp t0() const { return recorder_.t0(); }

  template <class T, class Put>
  hal::Result<T> done(Call call, std::span<const std::byte> args, hal::Result<T> r, Put&& put) {
    std::array<std::byte, kSmallPayload> buf{};
    PayloadWriter w(buf);
    if (r.ok()) put(w, *r);
    recorder_.record(id_, call, clock_.now(), args, r.ok() ? nullptr : &r.error(), w.written());
    return r;
  }
  // A call with no result beyond success or its error.
  void plain(Call call, std::span<const std::byte> args, const hal::Result<void>& r) {
    recorder_.record(id_, call, clock_.now(), args, r.ok() ? nullptr : &r.error(), {});
  }
  void frame(std::span<const std::byte> args, const hal::Result<hal::FrameView>& r, std::uint64_t dropped) {
    std::array<std::byte, kSmallPayload> buf{};
    PayloadWriter w(buf);
    if (r.ok()) codec::put_frame_fields(w, *r, dropped, t0());
    recorder_.record(id_, Call::acquire, clock_.now(), args, r.ok() ? nullptr : &r.error(), w.written(),
                     r.ok() ? r->data : std::span<const std::byte>(), frame_encoding(r));
  }
  void facts(const hal::Device& device) { recorder_.set_facts(id_, codec::facts_of(device).dump()); }

 private:
  Recorder& recorder_;
  int id_;
  const hal::Clock& clock_;
};

using hal::Result;

class Decorator {
 public:
  virtual ~Decorator() = default;
  virtual hal::Device& wrapped() = 0;
};

// The lifecycle, passed through and recorded, for each interface's decorator.
template <class Interface>
class Recording : public Interface, public Decorator {
 public:
  Recording(std::unique_ptr<Interface> inner, Recorder& recorder, int id, const hal::Clock& clock)
      : Interface(inner->name()), inner_(std::move(inner)), tap_(recorder, id, clock) {
    tap_.facts(*inner_);
  }
  const hal::DeviceHealth& health() const override { return inner_->health(); }
  hal::Device& wrapped() override { return *inner_; }

 protected:
  Result<hal::ConfigureReport> on_configure() override {
    return tap_.done(Call::configure, {}, inner_->configure(),
                     [](PayloadWriter& w, const hal::ConfigureReport& c) { codec::put(w, c); });
  }
  Result<void> on_start() override {
    auto r = inner_->start();
    record_void(Call::start, {}, r);
    if (r.ok()) tap_.facts(*inner_);  // a camera's format is known now
    return r;
  }
  Result<void> on_stop() override {
    auto r = inner_->stop();
    record_void(Call::stop, {}, r);
    return r;
  }

  void record_void(Call call, std::span<const std::byte> args, const Result<void>& r) {
    tap_.plain(call, args, r);
  }

  std::unique_ptr<Interface> inner_;
  Tap tap_;
};

template <class... Fields>
auto args_of(std::array<std::byte, 64>& buf, Fields... fields) {
  PayloadWriter w(buf);
  (w.put(fields), ...);
  return w.written();
}

class RecordingDrive final : public Recording<hal::WheelDrive> {
 public:
  using Recording::Recording;
  const hal::WheelGeometry& geometry() const override { return inner_->geometry(); }
  bool runs_loops() const override { return inner_->runs_loops(); }
  Result<void> set_wheel_speeds(const hal::WheelSpeeds& speeds) override {
    std::array<std::byte, 64> buf{};
    PayloadWriter w(buf);
    codec::put(w, speeds);
    auto r = inner_->set_wheel_speeds(speeds);
    record_void(Call::set_wheel_speeds, w.written(), r);
    return r;
  }
  Result<hal::EncoderSample> read_encoders() override {
    const auto t0 = tap_.t0();
    return tap_.done(Call::read_encoders, {}, inner_->read_encoders(),
                     [t0](PayloadWriter& w, const hal::EncoderSample& s) { codec::put(w, s, t0); });
  }
  Result<void> run_loops(hal::Timestamp now) override {
    std::array<std::byte, 64> buf{};
    PayloadWriter w(buf);
    codec::put_time(w, now, tap_.t0());
    auto r = inner_->run_loops(now);
    record_void(Call::run_loops, w.written(), r);
    return r;
  }
};

class RecordingCamera final : public Recording<hal::Camera> {
 public:
  using Recording::Recording;
  hal::CameraFormat format() const override { return inner_->format(); }
  Result<hal::FrameView> acquire(hal::Duration timeout) override {
    std::array<std::byte, 64> buf{};
    auto r = inner_->acquire(timeout);
    tap_.frame(args_of(buf, std::int64_t{timeout.count()}), r, inner_->dropped_frames());
    return r;
  }
  void release(const hal::FrameView& frame) override { inner_->release(frame); }
  std::uint64_t dropped_frames() const override { return inner_->dropped_frames(); }
};

class RecordingCompass final : public Recording<hal::Compass> {
 public:
  using Recording::Recording;
  Result<hal::CompassSample> read() override {
    const auto t0 = tap_.t0();
    return tap_.done(Call::compass_read, {}, inner_->read(),
                     [t0](PayloadWriter& w, const hal::CompassSample& s) { codec::put(w, s, t0); });
  }
};

class RecordingHead final : public Recording<hal::PanTiltHead> {
 public:
  using Recording::Recording;
  hal::PanTiltLimits limits() const override { return inner_->limits(); }
  Result<void> command(const hal::PanTiltCommand& goal) override {
    std::array<std::byte, 64> buf{};
    PayloadWriter w(buf);
    codec::put(w, goal);
    auto r = inner_->command(goal);
    record_void(Call::head_command, w.written(), r);
    return r;
  }
  Result<hal::PanTiltState> read_state(hal::Duration timeout) override {
    std::array<std::byte, 64> buf{};
    const auto t0 = tap_.t0();
    return tap_.done(Call::read_state, args_of(buf, std::int64_t{timeout.count()}), inner_->read_state(timeout),
                     [t0](PayloadWriter& w, const hal::PanTiltState& s) { codec::put(w, s, t0); });
  }
};

class RecordingRange final : public Recording<hal::RangeSensor> {
 public:
  using Recording::Recording;
  hal::RangeLimits limits() const override { return inner_->limits(); }
  Result<hal::RangeSample> read() override {
    const auto t0 = tap_.t0();
    return tap_.done(Call::range_read, {}, inner_->read(),
                     [t0](PayloadWriter& w, const hal::RangeSample& s) { codec::put(w, s, t0); });
  }
};

class RecordingInputs final : public Recording<hal::DigitalInputs> {
 public:
  using Recording::Recording;
  std::size_t channel_count() const override { return inner_->channel_count(); }
  std::string_view channel_name(std::size_t channel) const override { return inner_->channel_name(channel); }
  Result<hal::DigitalSample> read(std::size_t channel) override {
    std::array<std::byte, 64> buf{};
    const auto t0 = tap_.t0();
    return tap_.done(Call::digital_read, args_of(buf, static_cast<std::uint32_t>(channel)), inner_->read(channel),
                     [t0](PayloadWriter& w, const hal::DigitalSample& s) { codec::put(w, s, t0); });
  }
  Result<std::size_t> read_edges(std::span<hal::DigitalEdge> out) override {
    std::array<std::byte, 64> buf{};
    const auto t0 = tap_.t0();
    const auto args = args_of(buf, static_cast<std::uint32_t>(out.size()));
    // Room for 16 edges (the sensors task's batch) in a small payload; a larger batch is
    // cut to what fits, which a replay then reports as a divergence.
    return tap_.done(Call::read_edges, args, inner_->read_edges(out), [&](PayloadWriter& w, std::size_t n) {
      codec::put(w, std::span<const hal::DigitalEdge>(out.data(), std::min(n, out.size())), t0);
    });
  }
};

class RecordingOutput final : public Recording<hal::DigitalOutput> {
 public:
  using Recording::Recording;
  Result<void> write(bool active) override {
    std::array<std::byte, 64> buf{};
    auto r = inner_->write(active);
    record_void(Call::output_write, args_of(buf, static_cast<std::uint8_t>(active ? 1 : 0)), r);
    return r;
  }
  bool commanded() const override { return inner_->commanded(); }
};

template <class Interface, class Decorator>
std::unique_ptr<hal::Device> wrap(std::unique_ptr<hal::Device>& inner, Recorder& recorder, int id,
                                  const hal::Clock& clock) {
  std::unique_ptr<Interface> typed(static_cast<Interface*>(inner.release()));
  return std::make_unique<Decorator>(std::move(typed), recorder, id, clock);
}

}  // namespace

hal::Device* recorded_device(hal::Device* device) {
  auto* d = dynamic_cast<Decorator*>(device);
  return d == nullptr ? nullptr : &d->wrapped();
}

std::unique_ptr<hal::Device> record_device(std::unique_ptr<hal::Device> inner, Recorder& recorder, int device_id,
                                           const hal::Clock& clock) {
  switch (inner->kind()) {
    case hal::DeviceKind::wheel_drive: return wrap<hal::WheelDrive, RecordingDrive>(inner, recorder, device_id, clock);
    case hal::DeviceKind::camera: return wrap<hal::Camera, RecordingCamera>(inner, recorder, device_id, clock);
    case hal::DeviceKind::compass: return wrap<hal::Compass, RecordingCompass>(inner, recorder, device_id, clock);
    case hal::DeviceKind::pan_tilt: return wrap<hal::PanTiltHead, RecordingHead>(inner, recorder, device_id, clock);
    case hal::DeviceKind::range_sensor:
      return wrap<hal::RangeSensor, RecordingRange>(inner, recorder, device_id, clock);
    case hal::DeviceKind::digital_inputs:
      return wrap<hal::DigitalInputs, RecordingInputs>(inner, recorder, device_id, clock);
    case hal::DeviceKind::digital_output:
      return wrap<hal::DigitalOutput, RecordingOutput>(inner, recorder, device_id, clock);
  }
  throw std::logic_error("record_device: a device kind without a recording decorator");
}

}  // namespace touchline::recording
