#pragma once
// The AVBSLS calibration (paper 000, sec. 3.5, 4.4 and 3.7) of a board's simulated head
// camera, done the way the paper does it on a real field, with the board's own renderer
// and vision pipeline standing in for the field and the camera:
//
//   IBDMS (eqs 3-11, 21-23)  the robot faces a landmark pole at known distances, the pole
//                            centred: F_H from near_cm, F_V from mid_cm;
//   eqs 18, 19               at known distances, the head panned to put the pole at each
//                            X_C: the length at the centre over the length there (the
//                            scale table), averaged over the distances;
//   eq 20 / Table 1          the pole at known angles off the optical axis (the head
//                            panned), and the X_C it is seen at.
//
// Each frame has the camera's sensor noise (the board's `noise`), drawn from `seed`. What
// `touchline calibrate avbsls` writes, and what a board's [localization] avbsls_calibration
// reads (localization::load_avbsls_tables and load_avbsls_camera).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/vision/frame_pipeline.hpp"
#include "touchline/vision/ibdms.hpp"

namespace touchline::boards {

// The board's simulated head camera on a robot standing anywhere: a rendered frame with
// the camera's sensor noise (the board's `noise`, drawn from `seed`), through the board's
// vision pipeline. Throws RunError for a head camera that is not simulated.
class SimPoleViewer {
 public:
  SimPoleViewer(const Board& board, std::uint64_t seed);
  ~SimPoleViewer();
  const vision::FramePipelineConfig& config() const;
  // The field's pole `index` as seen from `robot`, the head panned by `pan` (left
  // positive), level; nullopt when the pipeline does not find it.
  std::optional<vision::PoleObservation> see(const hal::Pose2& robot, double pan, std::size_t index);

 private:
  std::unique_ptr<Robot> robot_;
  std::unique_ptr<vision::FramePipeline> pipeline_;
  std::mt19937_64 rng_;
  double noise_std_ = 0.0;
  std::vector<std::uint8_t> rgb_, yuyv_;
  std::uint64_t sequence_ = 0;
};

struct AvbslsCalibrationConfig {
  std::size_t pole = 0;  // the field's pole to calibrate on, seen from the field's centre side
  std::array<int, 3> near_cm = {70, 190, 10};   // first, last, step: F_H's distances
  std::array<int, 3> mid_cm = {190, 400, 10};   // F_V's
  std::vector<int> f_h_scale_cm = {80, 130, 180};
  std::vector<int> f_v_scale_cm = {220, 300, 380};
  int x_c_step_px = 20;         // the scale tables' X_C targets, from 40 px in from each edge
  double pan_table_cm = 200.0;  // eq 20's table: the pole this far away ...
  double pan_table_step_deg = 1.0;  // ... at every this many degrees off the axis
  std::uint64_t seed = 1;
};

struct AvbslsCalibration {
  std::vector<vision::IbdmsSample> horizontal, vertical;  // (distance, F_H) and (distance, F_V)
  vision::IbdmsAxis pairs_h, pairs_v;  // eqs 21-23
  double d_op_cm = 0.0;                // eq 7: the mean of the two axes' D_OP
  vision::IbdmsAxis fit_h, fit_v;      // the least-squares lines
  std::vector<std::array<double, 2>> pan_offset;  // (X_C px, degrees right of the axis)
  std::vector<std::array<double, 2>> f_h_scale, f_v_scale;  // (X_C px, centre length / length there)
  int frame_w = 0, frame_h = 0;
  double width_cm = 0.0, height_cm = 0.0;  // the pole's diameter and its segments' height
};

// Throws RunError for a board whose head camera is not simulated or whose field has no
// such pole, and when a distance of the schedule gives no measurement (the pole cut by the
// frame, or not found): the message says which distance.
AvbslsCalibration calibrate_avbsls(const Board& board, const AvbslsCalibrationConfig& config = {});

// The calibration file: [ibdms], [modes], [pan_offset] and the [f_h.scale], [f_v.scale]
// tables, with a header naming `source` and what each table is.
std::string avbsls_calibration_toml(const AvbslsCalibration& c, const std::string& source);

}  // namespace touchline::boards
