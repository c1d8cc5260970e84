#include "touchline/drivers/gpio_devices.hpp"

#include <algorithm>

namespace touchline::drivers {

namespace {
constexpr std::size_t kEventBatch = 16;  // the kernel's v1 FIFO holds 16 events per line
}

GpioDigitalInputs::GpioDigitalInputs(std::string name, std::vector<GpioInputChannel> channels, hal::Duration debounce,
                                     const hal::Clock& clock, GpioBackend& backend)
    : DigitalInputs(std::move(name)), channels_(std::move(channels)), debounce_(debounce), clock_(clock), backend_(backend) {}

hal::Result<hal::ConfigureReport> GpioDigitalInputs::on_configure() {
  lines_.clear();  // a second configure() releases the lines and requests them again
  if (channels_.empty()) return error(hal::ErrorCode::invalid_argument, "no channels");
  lines_.reserve(channels_.size());
  for (const auto& ch : channels_) {
    // The error says which channel: "ball_sensors: channel ball_left: gpiochip0 line GPIO17: ..."
    const auto failed = [&](const hal::Error& e) {
      lines_.clear();
      return hal::Error::format(e.code(), name(), "channel %s: %.*s", ch.name.c_str(),
                                static_cast<int>(e.message().size()), e.message().data());
    };
    auto input = GpioInput::open(ch.line, backend_);
    if (!input) return failed(input.error());
    auto level = input->level();
    if (!level) return failed(level.error());
    lines_.push_back(Line{std::move(*input), EdgeDebouncer(debounce_, *level), std::nullopt});
  }
  return hal::ConfigureReport::valid();
}

hal::Result<void> GpioDigitalInputs::on_start() {
  // Edges from before the start are no news: drop them, and start from the levels now.
  std::array<GpioEvent, kEventBatch> stale{};
  for (auto& line : lines_) {
    for (;;) {
      auto n = line.input.read_events(stale);
      if (!n) return error(n.error().code(), n.error().message());
      if (*n < stale.size()) break;
    }
    auto level = line.input.level();
    if (!level) return error(level.error().code(), level.error().message());
    line.debounce = EdgeDebouncer(debounce_, *level);
    line.error.reset();
    line.level_differs = false;
  }
  edge_count_ = 0;
  pumped_ = false;
  return hal::ok();
}

void GpioDigitalInputs::push_edge(const hal::DigitalEdge& edge) {
  if (edge_count_ == edges_.size()) {  // nobody has read for a while: the oldest goes
    std::move(edges_.begin() + 1, edges_.end(), edges_.begin());
    --edge_count_;
    ++edges_lost_;
  }
  // In time order across the lines: one line's edge can be known after a later one of
  // another line (its burst settled later).
  std::size_t at = edge_count_;
  while (at > 0 && edges_[at - 1].stamp > edge.stamp) {
    edges_[at] = edges_[at - 1];
    --at;
  }
  edges_[at] = edge;
  ++edge_count_;
}

void GpioDigitalInputs::pump() {
  const hal::Timestamp now = clock_.now();
  if (pumped_ && now == last_pump_) return;  // once per instant, however many channels are read
  pumped_ = true;
  last_pump_ = now;
  const hal::Error* first_error = nullptr;
  std::array<GpioEvent, kEventBatch> batch{};
  for (std::size_t ch = 0; ch < lines_.size(); ++ch) {
    auto& line = lines_[ch];
    line.error.reset();
    for (;;) {
      auto n = line.input.read_events(batch);
      if (!n) {
        line.error = n.error();
        break;
      }
      for (std::size_t i = 0; i < *n; ++i) line.debounce.raw_edge({batch[i].active, batch[i].stamp});
      if (*n < batch.size()) break;
    }
    if (!line.error) resync(line);
    if (line.error && !first_error) first_error = &*line.error;
    while (auto e = line.debounce.clean_edge(now)) push_edge({static_cast<std::uint32_t>(ch), e->level, e->stamp});
  }
  if (first_error) {
    (void)track(hal::Result<void>(error(first_error->code(), first_error->message())));
  } else {
    (void)track(hal::ok());
  }
}

void GpioDigitalInputs::resync(Line& line) {
  auto level = line.input.level();
  if (!level) {
    line.error = level.error();
    return;
  }
  if (*level == line.debounce.raw_level()) {
    line.level_differs = false;
    return;
  }
  // An edge that came between the drain and this read is in the queue: it is read next
  // time, and then the levels agree. A difference seen twice is events the kernel dropped.
  if (!line.level_differs) {
    line.level_differs = true;
    return;
  }
  line.debounce.raw_edge({*level, clock_.now()});  // now, after every event read so far
  line.level_differs = false;
  ++resyncs_;
}

hal::Result<hal::DigitalSample> GpioDigitalInputs::read(std::size_t channel) {
  if (auto started = require_active(); !started) return started.error();
  if (channel >= lines_.size()) {
    return hal::Error::format(hal::ErrorCode::invalid_argument, name(), "no channel %zu (%zu channels)", channel,
                              lines_.size());
  }
  pump();
  const auto& line = lines_[channel];
  if (line.error) return *line.error;
  return hal::DigitalSample{line.debounce.level(), last_pump_};
}

hal::Result<std::size_t> GpioDigitalInputs::read_edges(std::span<hal::DigitalEdge> out) {
  if (auto started = require_active(); !started) return started.error();
  pump();
  const std::size_t n = std::min(out.size(), edge_count_);
  std::copy_n(edges_.begin(), n, out.begin());
  std::move(edges_.begin() + static_cast<std::ptrdiff_t>(n), edges_.begin() + static_cast<std::ptrdiff_t>(edge_count_),
            edges_.begin());
  edge_count_ -= n;
  return n;
}

std::string_view GpioDigitalInputs::line_description(std::size_t channel) const {
  return channel < lines_.size() ? lines_[channel].input.describe() : std::string_view{};
}

std::uint64_t GpioDigitalInputs::glitches(std::size_t channel) const {
  return channel < lines_.size() ? lines_[channel].debounce.glitches() : 0;
}

std::uint64_t GpioDigitalInputs::edges_lost() const {
  std::uint64_t lost = edges_lost_;
  for (const auto& line : lines_) lost += line.debounce.lost();
  return lost;
}

GpioDigitalOutput::GpioDigitalOutput(std::string name, GpioLineSpec line, GpioBackend& backend)
    : DigitalOutput(std::move(name)), spec_(std::move(line)), backend_(backend) {}

hal::Result<hal::ConfigureReport> GpioDigitalOutput::on_configure() {
  output_.reset();
  auto out = GpioOutput::open(spec_, false, backend_);  // off until commanded
  if (!out) return error(out.error().code(), out.error().message());
  output_.emplace(std::move(*out));
  return hal::ConfigureReport::valid();
}

hal::Result<void> GpioDigitalOutput::write(bool active) {
  if (auto started = require_active(); !started) return started;
  auto r = output_->set(active);
  if (!r) return track(hal::Result<void>(error(r.error().code(), r.error().message())));
  return track(hal::ok());
}

hal::Result<void> GpioDigitalOutput::on_stop() {
  if (!output_) return hal::ok();
  auto r = output_->set(false);
  if (!r) return error(r.error().code(), r.error().message());
  return hal::ok();
}

}  // namespace touchline::drivers
