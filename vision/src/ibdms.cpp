#include "touchline/vision/ibdms.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "touchline/vision/csv_numbers.hpp"

namespace touchline::vision {

double IbdmsAxis::distance_cm(double length_px, double d_op) const {
  const double d_max = frame_px / length_px * object_cm;  // eq 8 / 9
  return 0.5 * d_max * cot_half_angle - d_op;           // eq 10 / 11
}

namespace {
std::vector<IbdmsSample> checked(std::span<const IbdmsSample> samples, double frame_px, double object_cm);
}

IbdmsAxis ibdms_axis(std::span<const IbdmsSample> samples, double frame_px, double object_cm) {
  const auto s = checked(samples, frame_px, object_cm);
  IbdmsAxis axis;
  axis.frame_px = frame_px;
  axis.object_cm = object_cm;
  double sum_cot = 0.0, sum_op = 0.0;
  for (std::size_t i = 0; i + 1 < s.size(); ++i) {
    const double da = s[i].distance_cm, db = s[i + 1].distance_cm;
    const double w1 = frame_px / s[i].length_px * object_cm;  // eq 8 / 9
    const double w2 = frame_px / s[i + 1].length_px * object_cm;
    const double tan_half = (w2 - w1) / (2.0 * (db - da));  // eq 3 / 4
    const double cot_half = 1.0 / tan_half;
    sum_cot += cot_half;
    sum_op += w1 * cot_half / 2.0 - da;  // eq 5 / 6
    ++axis.pairs;
  }
  axis.cot_half_angle = sum_cot / axis.pairs;  // eq 21 / 22
  axis.angle_rad = 2.0 * std::atan(1.0 / axis.cot_half_angle);
  axis.d_op_cm = sum_op / axis.pairs;  // eq 23, per axis
  return axis;
}

IbdmsAxis ibdms_axis_fit(std::span<const IbdmsSample> samples, double frame_px, double object_cm) {
  const auto s = checked(samples, frame_px, object_cm);
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& x : s) {
    const double w = frame_px / x.length_px * object_cm;  // eq 8 / 9
    n += 1;
    sx += x.distance_cm;
    sy += w;
    sxx += x.distance_cm * x.distance_cm;
    sxy += x.distance_cm * w;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double intercept = (sy - slope * sx) / n;
  if (!(slope > 0.0)) throw std::invalid_argument("ibdms: the view does not widen with distance over the samples");
  IbdmsAxis axis;
  axis.frame_px = frame_px;
  axis.object_cm = object_cm;
  axis.pairs = static_cast<int>(s.size()) - 1;
  axis.cot_half_angle = 2.0 / slope;
  axis.angle_rad = 2.0 * std::atan(slope / 2.0);
  axis.d_op_cm = intercept / slope;
  return axis;
}

namespace {
std::vector<IbdmsSample> checked(std::span<const IbdmsSample> samples, double frame_px, double object_cm) {
  if (samples.size() < 2)
    throw std::invalid_argument("ibdms: " + std::to_string(samples.size()) +
                                " sample(s); two known distances at least are needed");
  if (!(frame_px > 0.0) || !(object_cm > 0.0))
    throw std::invalid_argument("ibdms: the frame's size in pixels and the object's size in cm must be positive");
  std::vector<IbdmsSample> s(samples.begin(), samples.end());
  std::sort(s.begin(), s.end(), [](const IbdmsSample& a, const IbdmsSample& b) { return a.distance_cm < b.distance_cm; });
  for (const auto& x : s)
    if (!(x.length_px > 0.0) || !(x.distance_cm > 0.0))
      throw std::invalid_argument("ibdms: sample at " + std::to_string(x.distance_cm) + " cm has length " +
                                  std::to_string(x.length_px) + " px; distances and lengths must be positive");
  for (std::size_t i = 0; i + 1 < s.size(); ++i) {
    const double da = s[i].distance_cm, db = s[i + 1].distance_cm;
    if (!(db > da))
      throw std::invalid_argument("ibdms: two samples at " + std::to_string(da) + " cm; the distances must differ");
    if (!(s[i + 1].length_px < s[i].length_px))
      throw std::invalid_argument("ibdms: the object is no smaller at " + std::to_string(db) + " cm than at " +
                                  std::to_string(da) + " cm");
  }
  return s;
}
}  // namespace

IbdmsSamples read_ibdms_samples(const std::filesystem::path& path) {
  IbdmsSamples out;
  for (const auto& row : read_csv_numbers(path, {"distance_cm", "f_h", "f_v"})) {
    if (!row.cells[0]) throw std::runtime_error(path.string() + ":" + std::to_string(row.line) + ": the distance is missing");
    if (row.cells[1]) out.horizontal.push_back({*row.cells[0], *row.cells[1]});
    if (row.cells[2]) out.vertical.push_back({*row.cells[0], *row.cells[2]});
  }
  return out;
}

}  // namespace touchline::vision
