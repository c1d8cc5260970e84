#include "touchline/vision/frame_pipeline.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "touchline/vision/view_geometry.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

std::string_view to_string(FrameOutcome outcome) {
  switch (outcome) {
    case FrameOutcome::processed: return "processed";
    case FrameOutcome::wrong_format: return "wrong_format";
    case FrameOutcome::no_head_angles: return "no_head_angles";
  }
  return "?";
}

namespace {

const FramePipelineConfig& checked(const FramePipelineConfig& c) {
  if (c.camera.width < 2 || c.camera.height < 2) throw std::invalid_argument("vision pipeline: the camera has no size");
  if (!(c.camera.fx > 0.0) || !(c.camera.fy > 0.0)) {
    throw std::invalid_argument("vision pipeline: the camera's focal length must be positive");
  }
  if (!(c.camera_height_m > 0.0)) throw std::invalid_argument("vision pipeline: the camera must be above the floor");
  if (c.goals.size() > Percepts::kMaxGoals) {
    throw std::invalid_argument("vision pipeline: at most " + std::to_string(Percepts::kMaxGoals) + " goals");
  }
  if (c.poles.size() > Percepts::kMaxPoles) {
    throw std::invalid_argument("vision pipeline: at most " + std::to_string(Percepts::kMaxPoles) + " poles");
  }
  if (c.filter_min_same < 1 || c.filter_min_same > 9) {
    throw std::invalid_argument("vision pipeline: filter_min_same must be 1..9 (of a 3x3 neighbourhood)");
  }
  return c;
}

SamplingConfig sampling_of(const FramePipelineConfig& c) {
  SamplingConfig s;
  s.step = c.sampling_step;
  if (c.ball != kUnknown) s.interesting[c.ball] = true;
  for (const auto& g : c.goals) s.interesting[g.colour] = true;
  for (const auto& p : c.poles)
    for (const auto seg : p.segments) s.interesting[seg] = true;
  return s;
}

}  // namespace

FramePipeline::FramePipeline(ColourTable table, FramePipelineConfig config)
    : table_(std::move(table)),
      config_(checked(config)),
      sampler_(config_.camera.width, config_.camera.height, sampling_of(config_)),
      sampled_(config_.camera.width, config_.camera.height),
      clean_(config_.camera.width, config_.camera.height),
      ball_(config_.camera.width, config_.camera.height,
            {config_.ball, config_.ball_min_pixels, config_.ball_radius_m, config_.camera_height_m}) {
  if (config_.ball != kUnknown) filtered_[config_.ball] = true;
  ClassMask goals{};
  for (const auto& g : config_.goals) filtered_[g.colour] = goals[g.colour] = true;
  if (config_.floor_rules && config_.grass != kUnknown && !config_.goals.empty()) {
    floor_rules_ = std::make_unique<FloorRules>(config_.camera.width, config_.grass, goals);
  }
  for (const auto& p : config_.poles) {
    poles_.push_back(std::make_unique<PoleDetector>(p.segments, config_.camera.width, config_.camera.height));
  }
  if (config_.beacons) {
    beacons_ = std::make_unique<BeaconDetector>(config_.camera.width, config_.camera.height, config_.beacon);
  }
}

FramePipeline::~FramePipeline() = default;

void FramePipeline::process(const hal::FrameView& frame, const HeadHistory* head, Percepts& out) {
  if (head == nullptr || !config_.on_head) {
    process(frame, HeadAngles{0.0, config_.on_head ? 0.0 : config_.fixed_tilt_rad}, out);
    return;
  }
  const HeadAnglesAt at = head->at(frame.capture_time);
  if (at.outcome != HeadLookup::ok) {
    out = Percepts{};
    out.sequence = frame.sequence;
    out.capture_time = frame.capture_time;
    out.outcome = FrameOutcome::no_head_angles;
    ++counters_.frames;
    ++counters_.no_head_angles;
    return;
  }
  process(frame, at.angles, out);
  // How fast the head panned over the exposure before the capture (a method that measures
  // sizes wants a still camera; the frame's blur is this rate times the exposure).
  const HeadAnglesAt before = head->at(frame.capture_time - kPanRateWindow);
  if (before.outcome == HeadLookup::ok) {
    out.head_pan_rate_rad_s = (at.angles.pan_rad - before.angles.pan_rad) / hal::to_seconds(kPanRateWindow);
  }
}

void FramePipeline::process(const hal::FrameView& frame, HeadAngles head, Percepts& out) {
  out = Percepts{};
  out.sequence = frame.sequence;
  out.capture_time = frame.capture_time;
  out.head = head;
  ++counters_.frames;
  if (frame.pixel_format != hal::PixelFormat::yuyv || static_cast<int>(frame.width) != config_.camera.width ||
      static_cast<int>(frame.height) != config_.camera.height ||
      frame.stride_bytes < static_cast<std::size_t>(frame.width) * 2 ||
      frame.data.size() < static_cast<std::size_t>(frame.stride_bytes) * (frame.height - 1) + frame.width * 2) {
    out.outcome = FrameOutcome::wrong_format;
    ++counters_.wrong_format;
    return;
  }
  run(frame, head, out);
}

double FramePipeline::bearing_of(double u, double v, HeadAngles head) const {
  return ray_bearing(head_ray(config_.camera, {u, v}, head.tilt_rad), head.pan_rad);
}

// A point on the floor seen from the camera, as range and bearing from the robot's centre.
FloorPointSighting FramePipeline::floor_point(const GoalCorner& corner, HeadAngles head) const {
  FloorPointSighting s;
  if (!corner.found) return s;
  s.seen = true;
  s.u = corner.u;
  s.v = corner.v;
  const HeadRay ray = head_ray(config_.camera, {corner.u, corner.v}, head.tilt_rad);
  s.bearing_rad = ray_bearing(ray, head.pan_rad);
  if (const auto p = plane_point(ray, head.pan_rad, config_.camera_height_m)) {
    const double x = config_.camera_forward_m + (*p)[0], y = (*p)[1];
    s.on_floor = true;
    s.bearing_rad = std::atan2(y, x);
    s.distance_m = std::hypot(x, y);
  }
  return s;
}

void FramePipeline::run(const hal::FrameView& frame, HeadAngles head, Percepts& out) {
  const YuyvView view(frame);
  const auto& k = config_.camera;
  out.outcome = FrameOutcome::processed;
  ++counters_.processed;

  // Sampling, then the filter and the rejection rules on the blocks sampled whole.
  out.classified_pixels = static_cast<std::uint32_t>(sampler_.run(table_, view, sampled_));
  const SampledBlocks where = sampler_.whole_blocks();
  filter_same_class(sampled_, clean_, filtered_, config_.filter_min_same, where);
  const double horizon = horizon_row(k, head.tilt_rad);
  if (config_.ball != kUnknown) reject_above_horizon(clean_, config_.ball, horizon, where);
  if (floor_rules_) floor_rules_->apply(clean_, where);

  if (config_.ball != kUnknown) {
    const BallPercept b = ball_.detect(clean_, k, head.pan_rad, head.tilt_rad, where);
    if (b.found) {
      auto& s = out.ball;
      s.seen = true;
      s.touches_edge = b.touches_edge;
      s.u = b.u;
      s.v = b.v;
      s.radius_px = b.radius_px;
      if (b.on_floor) {
        // From the camera's foot (the detector's frame) to the robot's centre.
        s.on_floor = true;
        s.x_m = config_.camera_forward_m + b.distance_m * std::cos(b.bearing_rad);
        s.y_m = b.distance_m * std::sin(b.bearing_rad);
        s.bearing_rad = std::atan2(s.y_m, s.x_m);
        s.distance_m = std::hypot(s.x_m, s.y_m);
      } else {
        s.bearing_rad = bearing_of(b.u, b.v, head);
      }
      ++counters_.ball_seen;
    }
  }

  for (const auto& g : config_.goals) {
    GoalCornerConfig gc;
    gc.goal = g.colour;
    gc.wall = config_.wall;
    gc.grass = config_.grass;
    gc.min_goal_pixels = config_.goal_min_pixels;
    const GoalCorners c = find_goal_corners(clean_, table_, view, gc, horizon, where);
    if (c.goal_pixels < config_.goal_min_pixels) continue;
    auto& s = out.goals[out.goal_count++];
    s.field_index = static_cast<std::uint8_t>(g.field_index);
    s.pixels = c.goal_pixels;
    s.bearing_rad = bearing_of(c.mid_u, c.mid_v, head);
    s.left = floor_point(c.left, head);
    s.right = floor_point(c.right, head);
    ++counters_.goals_seen;
    counters_.corners_occluded += (c.left.occluded ? 1u : 0u) + (c.right.occluded ? 1u : 0u);
  }

  for (std::size_t i = 0; i < poles_.size(); ++i) {
    const PoleObservation o = poles_[i]->detect(clean_, view);  // sides refined on the luma
    if (!o.found) continue;
    auto& s = out.poles[out.pole_count++];
    s.field_index = static_cast<std::uint8_t>(config_.poles[i].field_index);
    s.observation = o;
    const double u = o.complete ? o.centre.x : 0.5 * (o.box_u0 + o.box_u1);
    const double v = o.complete ? o.centre.y : 0.5 * (o.box_v0 + o.box_v1);
    s.bearing_rad = bearing_of(u, v, head);
    ++counters_.poles_seen;
    counters_.poles_complete += o.complete ? 1 : 0;
  }

  if (beacons_) {
    const BeaconResult r = beacons_->detect(view, spots_);
    for (std::size_t i = 0; i < r.count; ++i) {
      auto& s = out.beacons[out.beacon_count++];
      s.spot = spots_[i];
      const HeadRay ray = head_ray(k, {s.spot.u, s.spot.v}, head.tilt_rad);
      s.bearing_rad = ray_bearing(ray, head.pan_rad);
      s.elevation_rad = ray_elevation(ray);
    }
    counters_.beacons_seen += r.count;
  }
}

}  // namespace touchline::vision
