#include "touchline/boards/avbsls_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <sstream>

#include "touchline/boards/robot.hpp"
#include "touchline/boards/vision_config.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/frame_pipeline.hpp"

namespace touchline::boards {

namespace {
// Checked before the robot is made, which would open a real camera.
const Board& with_simulated_head_camera(const Board& board) {
  const auto* camera = board.device("head_camera");
  if (camera == nullptr || camera->backend != "sim") {
    throw RunError(board.file + ": the AVBSLS calibration renders the head camera's view; the board's head_camera "
                   "is not simulated (its backend must be \"sim\")");
  }
  return board;
}
}  // namespace

SimPoleViewer::SimPoleViewer(const Board& board, std::uint64_t seed)
    : robot_(std::make_unique<Robot>(with_simulated_head_camera(board), RunOptions{})),
      pipeline_(std::make_unique<vision::FramePipeline>(vision_table(board), vision_pipeline_config(board, "head_camera"))),
      rng_(seed),
      noise_std_(board.device("head_camera")->backend_params.number("noise")) {}

SimPoleViewer::~SimPoleViewer() = default;

const vision::FramePipelineConfig& SimPoleViewer::config() const { return pipeline_->config(); }

std::optional<vision::PoleObservation> SimPoleViewer::see(const hal::Pose2& robot, double pan, std::size_t index) {
  const auto size = robot_->render_view("head_camera", robot, pan, 0.0, rgb_);
  std::normal_distribution<double> noise(0.0, noise_std_);
  for (auto& b : rgb_) b = static_cast<std::uint8_t>(std::clamp(std::lround(b + noise(rng_)), 0L, 255L));
  const int w = static_cast<int>(size[0]), h = static_cast<int>(size[1]);
  yuyv_.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 2);
  vision::encode_yuyv(rgb_, w, h, yuyv_);
  hal::FrameView f;
  f.data = std::as_bytes(std::span(yuyv_));
  f.width = size[0];
  f.height = size[1];
  f.stride_bytes = size[0] * 2;
  f.pixel_format = hal::PixelFormat::yuyv;
  f.sequence = ++sequence_;
  vision::Percepts p;
  pipeline_->process(f, vision::HeadAngles{pan, 0.0}, p);
  for (std::size_t k = 0; k < p.pole_count; ++k)
    if (p.poles[k].field_index == index) return p.poles[k].observation;
  return std::nullopt;
}


AvbslsCalibration calibrate_avbsls(const Board& board, const AvbslsCalibrationConfig& config) {
  SimPoleViewer viewer(board, config.seed);
  const auto& field = board.field.model;
  if (config.pole >= field.poles.size()) {
    throw RunError(board.file + ": the AVBSLS calibration needs pole " + std::to_string(config.pole) + " of field '" +
                   field.name + "', which has " + std::to_string(field.poles.size()));
  }
  const auto& k = viewer.config().camera;
  const auto& pole = field.poles[config.pole];
  const double forward = viewer.config().camera_forward_m;
  // Seen from the field's side: from the pole towards the field's centre.
  const double from = std::atan2(-pole.position[1], -pole.position[0]);
  const auto facing = [&](double d_m) {
    const double heading = hal::wrap_angle(from + std::numbers::pi);
    const double cx = pole.position[0] + d_m * std::cos(from), cy = pole.position[1] + d_m * std::sin(from);
    return hal::Pose2{cx - forward * std::cos(heading), cy - forward * std::sin(heading), heading};
  };
  const auto fail = [&](const std::string& what) {
    throw RunError(board.file + ": AVBSLS calibration on pole '" + pole.id + "': " + what);
  };

  AvbslsCalibration c;
  c.frame_w = k.width;
  c.frame_h = k.height;
  c.width_cm = 200.0 * pole.radius_m;
  c.height_cm = 100.0 * pole.height_m();
  // IBDMS: the pole centred at each known distance.
  if (config.near_cm[2] <= 0 || config.mid_cm[2] <= 0) fail("the distance steps must be positive");
  std::set<int> near_d, mid_d;
  for (int d = config.near_cm[0]; d <= config.near_cm[1]; d += config.near_cm[2]) near_d.insert(d);
  for (int d = config.mid_cm[0]; d <= config.mid_cm[1]; d += config.mid_cm[2]) mid_d.insert(d);
  std::set<int> all = near_d;
  all.insert(mid_d.begin(), mid_d.end());
  for (const int d : all) {
    const bool near = near_d.count(d) > 0, mid = mid_d.count(d) > 0;
    const auto obs = viewer.see(facing(d / 100.0), 0.0, config.pole);
    if (!obs || !obs->f_h_measured) fail("no F_H at " + std::to_string(d) + " cm");
    if (near) c.horizontal.push_back({static_cast<double>(d), obs->f_h});
    if (mid) {
      if (!obs->f_v_measured) fail("no F_V at " + std::to_string(d) + " cm (the frame cuts the pole)");
      c.vertical.push_back({static_cast<double>(d), obs->f_v});
    }
  }
  try {
    c.pairs_h = vision::ibdms_axis(c.horizontal, k.width, c.width_cm);
    c.pairs_v = vision::ibdms_axis(c.vertical, k.height, c.height_cm);
    c.fit_h = vision::ibdms_axis_fit(c.horizontal, k.width, c.width_cm);
    c.fit_v = vision::ibdms_axis_fit(c.vertical, k.height, c.height_cm);
  } catch (const std::invalid_argument& e) {
    fail(std::string("IBDMS: ") + e.what());
  }
  c.d_op_cm = 0.5 * (c.pairs_h.d_op_cm + c.pairs_v.d_op_cm);

  // Eq 20 / Table 1: the pole at known angles right of the optical axis (the head panned
  // left by that much), and where it is seen.
  const double half_view = std::atan((k.width / 2.0) / k.fx);
  for (double a = -hal::rad_to_deg(half_view); a <= hal::rad_to_deg(half_view); a += config.pan_table_step_deg) {
    const auto obs = viewer.see(facing(config.pan_table_cm / 100.0), hal::deg_to_rad(a), config.pole);
    if (!obs || !obs->complete) continue;  // in the side margins: no centre (sec. 4.2)
    if (!c.pan_offset.empty() && !(obs->centre.x > c.pan_offset.back()[0])) continue;  // a table must increase
    c.pan_offset.push_back({obs->centre.x, a});
  }
  if (c.pan_offset.size() < 2) fail("the pole is not whole at two angles off the axis");

  // Eqs 18, 19: the length at the centre over the length at X_C.
  const auto scale_table = [&](const std::vector<int>& distances, bool vertical) {
    std::vector<std::array<double, 2>> out;
    for (int target = 40; target <= k.width - 40; target += config.x_c_step_px) {
      const double off_right = std::atan((target - k.cx) / k.fx);
      double sum_x = 0.0, sum_ratio = 0.0;
      int n = 0;
      for (const int d : distances) {
        const auto robot = facing(d / 100.0);
        const auto centre = viewer.see(robot, 0.0, config.pole);
        const auto there = viewer.see(robot, off_right, config.pole);
        if (!centre || !there || !there->complete) continue;
        if (vertical && !(centre->f_v_measured && there->f_v_measured)) continue;
        sum_x += there->centre.x;
        sum_ratio += vertical ? centre->f_v / there->f_v : centre->f_h / there->f_h;
        ++n;
      }
      if (n > 0 && (out.empty() || sum_x / n > out.back()[0])) out.push_back({sum_x / n, sum_ratio / n});
    }
    if (out.size() < 2) fail(std::string("the ") + (vertical ? "F_V" : "F_H") + " scale table has fewer than two points");
    return out;
  };
  c.f_h_scale = scale_table(config.f_h_scale_cm, false);
  c.f_v_scale = scale_table(config.f_v_scale_cm, true);
  return c;
}

namespace {
void write_table(std::ostringstream& out, const char* header, const char* value_key,
                 const std::vector<std::array<double, 2>>& points) {
  out << header << "\ninterpolation = \"linear\"\nx_c = [";
  char buf[48];
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.3f", i ? ", " : "", points[i][0]);
    out << buf;
  }
  out << "]\n" << value_key << " = [";
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.6f", i ? ", " : "", points[i][1]);
    out << buf;
  }
  out << "]\n";
}
}  // namespace

std::string avbsls_calibration_toml(const AvbslsCalibration& c, const std::string& source) {
  std::ostringstream out;
  char buf[160];
  out << "# The AVBSLS calibration (paper 000) of " << source << "'s head camera, written by\n"
      << "# `touchline calibrate avbsls`: the pole measured at known distances and angles through the\n"
      << "# board's rendered view and its vision pipeline (boards/avbsls_calibration.hpp). The format\n"
      << "# of [modes], [pan_offset], [f_h] and [f_v] is localization/data/avbsls-paper.toml's.\n\n";
  out << "# IBDMS (eqs 3-11, 21-23): " << c.horizontal.size() << " F_H samples from "
      << c.horizontal.front().distance_cm << " to " << c.horizontal.back().distance_cm << " cm, " << c.vertical.size()
      << " F_V samples from " << c.vertical.front().distance_cm << " to " << c.vertical.back().distance_cm << " cm.\n";
  out << "[ibdms]\nframe = [" << c.frame_w << ", " << c.frame_h << "]\n";
  std::snprintf(buf, sizeof buf, "width_cm = %.3f\nheight_cm = %.3f\n", c.width_cm, c.height_cm);
  out << buf;
  std::snprintf(buf, sizeof buf, "cot_half_theta_h = %.6f\ncot_half_theta_v = %.6f\nd_op_cm = %.4f\n",
                c.pairs_h.cot_half_angle, c.pairs_v.cot_half_angle, c.d_op_cm);
  out << buf;
  out << "# The least-squares lines through all samples (each axis with its own D_OP):\n";
  std::snprintf(buf, sizeof buf,
                "fit_cot_half_theta_h = %.6f\nfit_d_op_h_cm = %.4f\nfit_cot_half_theta_v = %.6f\nfit_d_op_v_cm = %.4f\n\n",
                c.fit_h.cot_half_angle, c.fit_h.d_op_cm, c.fit_v.cot_half_angle, c.fit_v.d_op_cm);
  out << buf;
  out << "[modes]\nnear_max_cm = 190.0\nmid_max_cm = 400.0\n\n";
  out << "# Eq 20 / Table 1: X_C of the pole at known angles right of the optical axis.\n";
  write_table(out, "[pan_offset]", "offset_deg", c.pan_offset);
  out << "\n# Eq 18: F_H at the centre over F_H at X_C (the scale form of the paper's rules).\n";
  write_table(out, "[f_h.scale]", "value", c.f_h_scale);
  out << "\n# Eq 19: the same for F_V.\n";
  write_table(out, "[f_v.scale]", "value", c.f_v_scale);
  return out.str();
}

}  // namespace touchline::boards
