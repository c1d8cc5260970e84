#include "touchline/mocks/scene_renderer.hpp"

#include <qrencode.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace touchline::mocks {

namespace {
using hal::Vec3;

Vec3 operator+(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 operator-(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 operator*(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

constexpr double kNoHit = std::numeric_limits<double>::infinity();

// Distance from p to the segment a-b, in the plane.
double segment_distance(double px, double py, const field::Point2& a, const field::Point2& b) {
  const double dx = b[0] - a[0];
  const double dy = b[1] - a[1];
  const double len2 = dx * dx + dy * dy;
  const double t = len2 > 0 ? std::clamp(((px - a[0]) * dx + (py - a[1]) * dy) / len2, 0.0, 1.0) : 0.0;
  const double ex = px - (a[0] + t * dx), ey = py - (a[1] + t * dy);
  return std::sqrt(ex * ex + ey * ey);  // not std::hypot: this runs per pixel
}

field::Rgb shade(field::Rgb c, double f) {
  auto s = [f](std::uint8_t x) { return static_cast<std::uint8_t>(std::clamp(x * f, 0.0, 255.0)); };
  return {s(c.r), s(c.g), s(c.b)};
}
}  // namespace

CameraPose camera_pose(const hal::Pose2& robot, const CameraMount& mount, double pan_rad, double tilt_rad) {
  const double heading = robot.theta_rad + pan_rad;
  const double ch = std::cos(heading), sh = std::sin(heading);
  const double ct = std::cos(tilt_rad), st = std::sin(tilt_rad);
  CameraPose p;
  p.position = {robot.x_m + mount.forward_m * std::cos(robot.theta_rad),
                robot.y_m + mount.forward_m * std::sin(robot.theta_rad), mount.height_m};
  p.forward = {ct * ch, ct * sh, st};
  p.left = {-sh, ch, 0.0};
  p.up = {-st * ch, -st * sh, ct};
  return p;
}

hal::Vec3 to_camera_frame(const CameraPose& pose, const hal::Vec3& point) {
  const Vec3 v = point - pose.position;
  return {-dot(v, pose.left), -dot(v, pose.up), dot(v, pose.forward)};
}

CameraPose omni_camera_pose(const hal::Pose2& robot, const CameraMount& mount) {
  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  CameraPose p;
  p.position = {robot.x_m + mount.forward_m * c, robot.y_m + mount.forward_m * s, mount.height_m};
  p.forward = {0.0, 0.0, -1.0};
  p.up = {c, s, 0.0};
  // Seen in one mirror the world is reversed: the image's right is the robot's left.
  p.left = {s, -c, 0.0};
  return p;
}

SceneRenderer::SceneRenderer(field::Field field, hal::CameraIntrinsics intrinsics)
    : field_(std::move(field)), intrinsics_(intrinsics), width_(intrinsics.width), height_(intrinsics.height) {
  // The radius (squared, normalised) up to which r (1 + k1 r^2 + k2 r^4 + k3 r^6) still grows: beyond
  // it a lens model folds back, and neither projection nor its inverse is meaningful.
  monotonic_r2_ = 1e12;
  for (double r = 0.0; r < 4.0; r += 0.001) {
    const double r2 = r * r;
    if (1.0 + 3.0 * intrinsics.k1 * r2 + 5.0 * intrinsics.k2 * r2 * r2 + 7.0 * intrinsics.k3 * r2 * r2 * r2 <= 0.0) {
      monotonic_r2_ = r2;
      break;
    }
  }
  perspective_rays(nullptr);
  build_scene();
}

void SceneRenderer::set_pixel_jitter(std::uint64_t seed) {
  if (omni_) return;
  std::mt19937_64 rng(seed);
  perspective_rays(&rng);
}

void SceneRenderer::perspective_rays(std::mt19937_64* jitter) {
  std::uniform_real_distribution<double> within(-0.5, 0.5);
  rays_.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      hal::Pixel px{static_cast<double>(u), static_cast<double>(v)};
      if (jitter) px = {px[0] + within(*jitter), px[1] + within(*jitter)};
      const auto r = hal::unproject(intrinsics_, px);
      // Keep the ray only where it reprojects onto its pixel: a lens model the inverse
      // could not follow shows nothing there (black) rather than a wrong view.
      const auto back = hal::project(intrinsics_, {r[0], r[1], 1.0});
      const bool good = back && std::abs((*back)[0] - px[0]) < 0.05 && std::abs((*back)[1] - px[1]) < 0.05 &&
                        r[0] * r[0] + r[1] * r[1] <= monotonic_r2_;
      rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u)] =
          good ? std::array<float, 3>{static_cast<float>(r[0]), static_cast<float>(r[1]), 1.0f}
               : std::array<float, 3>{0.0f, 0.0f, 0.0f};
    }
  }
}

SceneRenderer::SceneRenderer(field::Field field, hal::OmniIntrinsics intrinsics)
    : field_(std::move(field)), omni_(true), omni_intrinsics_(intrinsics), width_(intrinsics.width),
      height_(intrinsics.height) {
  rays_.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const auto r = hal::unproject(omni_intrinsics_, {static_cast<double>(u), static_cast<double>(v)});
      rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u)] =
          r ? std::array<float, 3>{static_cast<float>((*r)[0]), static_cast<float>((*r)[1]), static_cast<float>((*r)[2])}
            : std::array<float, 3>{0.0f, 0.0f, 0.0f};
    }
  }
  build_scene();
}

std::optional<hal::Pixel> SceneRenderer::to_pixel(const hal::Vec3& c) const {
  return omni_ ? hal::project(omni_intrinsics_, c) : hal::project(intrinsics_, c);
}

void SceneRenderer::build_scene() {
  auto wall_panel = [this](const field::Point2& a, const field::Point2& b, double height, field::Rgb color) {
    const Vec3 edge_a{b[0] - a[0], b[1] - a[1], 0.0};
    const Vec3 edge_b{0.0, 0.0, height};
    Vec3 n = cross(edge_a, edge_b);
    const double len = std::sqrt(dot(n, n));
    if (len > 0) n = (1.0 / len) * n;
    panels_.push_back({{a[0], a[1], 0.0}, edge_a, edge_b, n, color});
  };
  if (field_.walled && field_.wall_height_m > 0.0) {
    const double hx = field_.area_length_m() / 2.0;
    const double hy = field_.area_width_m() / 2.0;
    const field::Rgb white{225, 225, 225};
    // Each edge wall, with a gap where a goal's mouth lies on it.
    const std::array<std::array<field::Point2, 2>, 4> edges = {
        {{{{-hx, -hy}, {hx, -hy}}}, {{{hx, -hy}, {hx, hy}}}, {{{hx, hy}, {-hx, hy}}}, {{{-hx, hy}, {-hx, -hy}}}}};
    for (const auto& e : edges) {
      const double ex = e[1][0] - e[0][0], ey = e[1][1] - e[0][1];
      const double len = std::sqrt(ex * ex + ey * ey);
      std::vector<std::array<double, 2>> gaps;  // along the edge, metres from e[0]
      for (const auto& g : field_.goals) {
        const double rx = g.center[0] - e[0][0], ry = g.center[1] - e[0][1];
        const double along = (rx * ex + ry * ey) / len;
        const double off = std::abs(rx * ey - ry * ex) / len;
        if (off < 0.02 && along > 0.0 && along < len) gaps.push_back({along - g.width_m / 2.0, along + g.width_m / 2.0});
      }
      std::sort(gaps.begin(), gaps.end());
      double from = 0.0;
      auto piece = [&](double a, double b) {
        if (b - a < 1e-6) return;
        wall_panel({e[0][0] + ex * a / len, e[0][1] + ey * a / len}, {e[0][0] + ex * b / len, e[0][1] + ey * b / len},
                   field_.wall_height_m, white);
      };
      for (const auto& gap : gaps) {
        piece(from, std::max(from, gap[0]));
        from = std::max(from, gap[1]);
      }
      piece(from, len);
    }
  }
  for (const auto& w : field_.walls) wall_panel(w.from, w.to, w.height_m, w.color);
  // A goal: back, two sides and a roof, in its colour; open toward the field.
  for (const auto& g : field_.goals) {
    const double fx = std::cos(g.facing_rad), fy = std::sin(g.facing_rad);  // into the field
    const double lx = -fy, ly = fx;                                           // along the goal line
    const double hw = g.width_m / 2.0;
    const field::Point2 front_a{g.center[0] - lx * hw, g.center[1] - ly * hw};
    const field::Point2 front_b{g.center[0] + lx * hw, g.center[1] + ly * hw};
    const field::Point2 back_a{front_a[0] - fx * g.depth_m, front_a[1] - fy * g.depth_m};
    const field::Point2 back_b{front_b[0] - fx * g.depth_m, front_b[1] - fy * g.depth_m};
    wall_panel(back_a, back_b, g.height_m, g.color);
    wall_panel(front_a, back_a, g.height_m, shade(g.color, 0.85));
    wall_panel(front_b, back_b, g.height_m, shade(g.color, 0.85));
    const Vec3 roof_corner{back_a[0], back_a[1], g.height_m};
    const Vec3 ea{back_b[0] - back_a[0], back_b[1] - back_a[1], 0.0};
    const Vec3 eb{front_a[0] - back_a[0], front_a[1] - back_a[1], 0.0};
    panels_.push_back({roof_corner, ea, eb, {0.0, 0.0, 1.0}, shade(g.color, 0.7)});
  }
  // Coded landmarks: the QR code of the payload, `size_m` across its modules, in a white
  // quiet zone of four modules, on the plane facing `facing_rad`.
  for (const auto& c : field_.coded_landmarks) {
    QRcode* q = QRcode_encodeString(c.payload.c_str(), 0, QR_ECLEVEL_M, QR_MODE_8, 1);
    if (q == nullptr) throw std::invalid_argument("coded landmark '" + c.id + "': its payload cannot be QR-encoded");
    QrTexture t;
    t.modules = q->width + 8;
    t.dark.assign(static_cast<std::size_t>(t.modules) * t.modules, 0);
    for (int y = 0; y < q->width; ++y) {
      for (int x = 0; x < q->width; ++x) {
        t.dark[static_cast<std::size_t>(y + 4) * t.modules + (x + 4)] = q->data[y * q->width + x] & 1;
      }
    }
    const double side = c.size_m * t.modules / q->width;
    QRcode_free(q);
    // As a viewer in front of it sees it: right = (-sin, cos), up = z.
    const Vec3 n{std::cos(c.facing_rad), std::sin(c.facing_rad), 0.0};
    const Vec3 right{-n[1], n[0], 0.0};
    const Vec3 corner = Vec3{c.center[0], c.center[1], c.center[2]} + (-side / 2.0) * right + Vec3{0.0, 0.0, -side / 2.0};
    // A hair in front of its wall, so that the wall does not hide it.
    const Vec3 lifted = corner + 1e-3 * n;
    textures_.push_back(std::move(t));
    panels_.push_back({lifted, side * right, {0.0, 0.0, side}, n, {235, 235, 235}, static_cast<int>(textures_.size() - 1)});
  }
  for (auto& p : panels_) {
    p.edge_a_scaled = (1.0 / dot(p.edge_a, p.edge_a)) * p.edge_a;
    p.edge_b_scaled = (1.0 / dot(p.edge_b, p.edge_b)) * p.edge_b;
  }
}

field::Rgb SceneRenderer::ground_color(double x, double y) const {
  if (std::abs(x) > field_.area_length_m() / 2.0 || std::abs(y) > field_.area_width_m() / 2.0) return kFloorBeyond;
  const field::Rgb white{235, 235, 235};
  for (const auto& l : field_.lines) {
    if (segment_distance(x, y, l.from, l.to) <= l.width_m / 2.0) return white;
  }
  for (const auto& c : field_.circles) {
    const double ex = x - c.center[0], ey = y - c.center[1];
    if (std::abs(std::sqrt(ex * ex + ey * ey) - c.radius_m) <= c.width_m / 2.0) return white;
  }
  return field_.carpet;
}

void SceneRenderer::find_candidates(const CameraPose& pose, const SceneBall& ball, Frame& frame) const {
  frame.count = 0;
  const int w = width_;
  const int h = height_;
  // Straight edges bow under lens distortion, and curve in a mirror: pad each box for it.
  const int pad = omni_ ? 3
                        : 2 + static_cast<int>(std::ceil((std::abs(intrinsics_.k1) + std::abs(intrinsics_.k2)) * 0.5 * w));
  auto add = [&](unsigned char kind, std::size_t index, const Vec3* corners, std::size_t n) {
    if (frame.count == kMaxCandidates) return;
    double u0 = 1e18, u1 = -1e18, v0 = 1e18, v1 = -1e18;
    bool whole = false;
    bool any_ahead = false;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 c = to_camera_frame(pose, corners[i]);
      if (!omni_ && c[2] > 1e-3 && (c[0] * c[0] + c[1] * c[1]) > monotonic_r2_ * c[2] * c[2]) {
        whole = true;  // past the radius where the lens folds back: its pixel means nothing
        any_ahead = true;
        continue;
      }
      const auto p = to_pixel(c);
      if (!p) {  // a corner behind the camera, or beyond the mirror: the box cannot be projected
        whole = true;
        if (omni_) any_ahead = true;  // a mirror sees all around: keep it, uncut
        continue;
      }
      any_ahead = true;
      u0 = std::min(u0, (*p)[0]);
      u1 = std::max(u1, (*p)[0]);
      v0 = std::min(v0, (*p)[1]);
      v1 = std::max(v1, (*p)[1]);
    }
    if (!any_ahead) return;  // wholly behind the camera
    Candidate c{kind, static_cast<std::uint16_t>(index), 0, w - 1, 0, h - 1};
    if (!whole) {
      c.u0 = std::max(0, static_cast<int>(std::floor(u0)) - pad);
      c.u1 = std::min(w - 1, static_cast<int>(std::ceil(u1)) + pad);
      c.v0 = std::max(0, static_cast<int>(std::floor(v0)) - pad);
      c.v1 = std::min(h - 1, static_cast<int>(std::ceil(v1)) + pad);
      if (c.u0 > c.u1 || c.v0 > c.v1) return;  // off the image
    }
    if (kind == 0) {
      const auto& panel = panels_[index];
      const Vec3 oc = pose.position - panel.corner;
      c.plane_k = -dot(panel.normal, oc);
      c.origin_a = dot(oc, panel.edge_a_scaled);
      c.origin_b = dot(oc, panel.edge_b_scaled);
    }
    frame.candidates[frame.count++] = c;
  };
  auto box = [&](unsigned char kind, std::size_t index, double x0, double x1, double y0, double y1, double z0, double z1) {
    const Vec3 corners[8] = {{x0, y0, z0}, {x1, y0, z0}, {x0, y1, z0}, {x1, y1, z0},
                             {x0, y0, z1}, {x1, y0, z1}, {x0, y1, z1}, {x1, y1, z1}};
    add(kind, index, corners, 8);
  };
  for (std::size_t i = 0; i < panels_.size(); ++i) {
    const auto& p = panels_[i];
    if (!omni_) {
      const Vec3 corners[4] = {p.corner, p.corner + p.edge_a, p.corner + p.edge_b, p.corner + p.edge_a + p.edge_b};
      add(0, i, corners, 4);
      continue;
    }
    // In a mirror straight edges curve: bound the panel by points along its edges.
    constexpr int kSteps = 8;
    Vec3 points[4 * kSteps];
    for (int s = 0; s < kSteps; ++s) {
      const double f = static_cast<double>(s) / kSteps;
      points[4 * s] = p.corner + f * p.edge_a;
      points[4 * s + 1] = p.corner + p.edge_b + f * p.edge_a;
      points[4 * s + 2] = p.corner + f * p.edge_b;
      points[4 * s + 3] = p.corner + p.edge_a + f * p.edge_b;
    }
    points[0] = p.corner;
    add(0, i, points, 4 * kSteps);
  }
  for (std::size_t i = 0; i < field_.poles.size(); ++i) {
    const auto& pole = field_.poles[i];
    const double r = pole.radius_m;
    box(1, i, pole.position[0] - r, pole.position[0] + r, pole.position[1] - r, pole.position[1] + r, 0.0, pole.height_m());
  }
  if (ball.visible) {
    const double r = ball.radius_m;
    box(2, 0, ball.position_m[0] - r, ball.position_m[0] + r, ball.position_m[1] - r, ball.position_m[1] + r, 0.0, 2 * r);
  }
  for (std::size_t i = 0; i < field_.beacons.size(); ++i) {
    const auto& b = field_.beacons[i];
    if (b.radiance > 0.0) continue;  // a light: find_lights draws it
    const double r = b.radius_m;
    box(3, i, b.position[0] - r, b.position[0] + r, b.position[1] - r, b.position[1] + r, b.position[2] - r,
        b.position[2] + r);
  }
}

SceneRenderer::Hit SceneRenderer::trace(const Vec3& o, const Vec3& d, const SceneBall& ball, const Frame& frame,
                                        int u, int v) const {
  double best = kNoHit;
  field::Rgb color = kSky;
  // The floor, z = 0.
  if (d[2] < -1e-12) {
    best = -o[2] / d[2];
    const Vec3 p = o + best * d;
    color = ground_color(p[0], p[1]);
  }
  auto sphere = [&](const Vec3& c, double r, field::Rgb col) {
    const Vec3 oc = o - c;
    const double qa = dot(d, d);
    const double qb = 2.0 * dot(oc, d);
    const double qc = dot(oc, oc) - r * r;
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc < 0.0) return;
    const double t = (-qb - std::sqrt(disc)) / (2.0 * qa);
    if (!(t > 1e-6 && t < best)) return;
    best = t;
    const Vec3 n = (1.0 / r) * ((o + t * d) - c);
    color = shade(col, 0.7 + 0.3 * std::max(0.0, n[2]));
  };
  for (std::size_t ci = 0; ci < frame.count; ++ci) {
    const Candidate& cand = frame.candidates[ci];
    if (u < cand.u0 || u > cand.u1 || v < cand.v0 || v > cand.v1) continue;
    switch (cand.kind) {
      case 0: {  // a panel (wall, goal): ray-plane, then inside the rectangle
        const auto& panel = panels_[cand.index];
        const double denom = dot(panel.normal, d);
        if (std::abs(denom) < 1e-12) break;
        const double t = cand.plane_k / denom;
        if (!(t > 1e-6 && t < best)) break;
        const double a = cand.origin_a + t * dot(d, panel.edge_a_scaled);
        const double b = cand.origin_b + t * dot(d, panel.edge_b_scaled);
        if (a < 0.0 || a > 1.0 || b < 0.0 || b > 1.0) break;
        best = t;
        color = panel.color;
        if (panel.texture >= 0 && denom < 0.0) {  // the printed side, seen from in front
          const auto& tex = textures_[static_cast<std::size_t>(panel.texture)];
          const int col = std::min(tex.modules - 1, static_cast<int>(a * tex.modules));
          const int row = std::min(tex.modules - 1, static_cast<int>((1.0 - b) * tex.modules));
          if (tex.dark[static_cast<std::size_t>(row) * tex.modules + col]) color = {25, 25, 25};
        }
        break;
      }
      case 1: {  // a pole: a vertical cylinder of stacked segments
        const auto& pole = field_.poles[cand.index];
        const double ox = o[0] - pole.position[0], oy = o[1] - pole.position[1];
        const double qa = d[0] * d[0] + d[1] * d[1];
        if (qa < 1e-18) break;
        const double qb = 2.0 * (ox * d[0] + oy * d[1]);
        const double qc = ox * ox + oy * oy - pole.radius_m * pole.radius_m;
        const double disc = qb * qb - 4.0 * qa * qc;
        if (disc < 0.0) break;
        const double t = (-qb - std::sqrt(disc)) / (2.0 * qa);
        if (!(t > 1e-6 && t < best)) break;
        const double z = o[2] + t * d[2];
        if (z < 0.0 || z >= pole.height_m()) break;
        best = t;
        const auto segment = static_cast<std::size_t>(z / pole.segment_height_m);
        // Light from the camera's side: the part facing the camera brightest.
        const double nx = (ox + t * d[0]) / pole.radius_m, ny = (oy + t * d[1]) / pole.radius_m;
        const double facing = -(nx * d[0] + ny * d[1]) / std::sqrt(qa);
        color = shade(pole.segments[std::min(segment, pole.segments.size() - 1)], 0.75 + 0.25 * facing);
        break;
      }
      case 2:
        sphere({ball.position_m[0], ball.position_m[1], ball.radius_m}, ball.radius_m, ball.color);
        break;
      default: {
        const auto& b = field_.beacons[cand.index];
        sphere(b.position, b.radius_m, b.color);
        break;
      }
    }
  }
  return {best, color};
}

void SceneRenderer::set_optics(const CameraOptics& optics) {
  if (!(optics.exposure > 0.0) || !std::isfinite(optics.exposure) || !(optics.psf_sigma_px >= 0.1) ||
      !std::isfinite(optics.psf_sigma_px)) {
    throw std::invalid_argument("camera optics: the exposure must be positive and the lens blur at least 0.1 px");
  }
  optics_ = optics;
}

void SceneRenderer::find_lights(const CameraPose& pose, const SceneBall& ball, Frame& frame) const {
  frame.light_count = 0;
  for (const auto& b : field_.beacons) {
    if (!(b.radiance > 0.0)) continue;
    if (frame.light_count == kMaxLights) break;
    const Vec3 centre{b.position[0], b.position[1], b.position[2]};
    const Vec3 c = to_camera_frame(pose, centre);
    if (!omni_ && (!(c[2] > 1e-3) || c[0] * c[0] + c[1] * c[1] > monotonic_r2_ * c[2] * c[2])) continue;
    const auto p = to_pixel(c);
    if (!p) continue;
    // The disc's radius in pixels: the image of a point one radius beside the centre,
    // across the line of sight.
    Vec3 across{c[2], 0.0, -c[0]};
    const double across_len = std::sqrt(dot(across, across));
    across = across_len > 1e-12 ? (1.0 / across_len) * across : Vec3{1.0, 0.0, 0.0};
    const auto q = to_pixel(c + b.radius_m * across);
    const double r_px = q ? std::sqrt(((*q)[0] - (*p)[0]) * ((*q)[0] - (*p)[0]) + ((*q)[1] - (*p)[1]) * ((*q)[1] - (*p)[1]))
                          : 0.0;
    // A uniform disc has a variance of r^2/4 along each axis; through the lens's Gaussian,
    // the sum of the two. A Gaussian of that variance stands for the blurred disc.
    const double sigma = std::sqrt(optics_.psf_sigma_px * optics_.psf_sigma_px + r_px * r_px / 4.0);
    const double reach = 4.0 * sigma + 1.0;
    Light l;
    l.u = (*p)[0];
    l.v = (*p)[1];
    l.inv_sqrt2_sigma = 1.0 / (std::sqrt(2.0) * sigma);
    l.u0 = std::max(0, static_cast<int>(std::floor(l.u - reach)));
    l.u1 = std::min(width_ - 1, static_cast<int>(std::ceil(l.u + reach)));
    l.v0 = std::max(0, static_cast<int>(std::floor(l.v - reach)));
    l.v1 = std::min(height_ - 1, static_cast<int>(std::ceil(l.v + reach)));
    if (l.u0 > l.u1 || l.v0 > l.v1) continue;  // off the image
    // Hidden when the ray to its centre meets something nearer (t = 1 at the light; lights
    // themselves are not traced, so the wall it is mounted on lies beyond).
    const int pu = std::clamp(static_cast<int>(std::lround(l.u)), 0, width_ - 1);
    const int pv = std::clamp(static_cast<int>(std::lround(l.v)), 0, height_ - 1);
    if (trace(pose.position, centre - pose.position, ball, frame, pu, pv).t < 1.0 - 1e-9) continue;
    const double e = b.radiance * optics_.exposure * std::numbers::pi * r_px * r_px;
    l.energy = {b.color.r * e, b.color.g * e, b.color.b * e};
    frame.lights[frame.light_count++] = l;
  }
}

double SceneRenderer::light_share(const Light& light, int u, int v) {
  // The Gaussian integrated over the pixel's square (its centre at the integer coordinates).
  const double k = light.inv_sqrt2_sigma;
  const auto axis = [k](double at, double centre) {
    return 0.5 * (std::erf((at + 0.5 - centre) * k) - std::erf((at - 0.5 - centre) * k));
  };
  return axis(u, light.u) * axis(v, light.v);
}

field::Rgb SceneRenderer::exposed(field::Rgb c, const Frame& frame, int u, int v) const {
  if (optics_.exposure != 1.0) c = shade(c, optics_.exposure);
  std::array<double, 3> add{};
  bool lit = false;
  for (std::size_t i = 0; i < frame.light_count; ++i) {
    const Light& l = frame.lights[i];
    if (u < l.u0 || u > l.u1 || v < l.v0 || v > l.v1) continue;
    const double share = light_share(l, u, v);
    for (std::size_t k = 0; k < 3; ++k) add[k] += share * l.energy[k];
    lit = true;
  }
  if (!lit) return c;
  const auto level = [](std::uint8_t base, double extra) {
    return static_cast<std::uint8_t>(std::min(255.0, std::round(base + extra)));
  };
  return {level(c.r, add[0]), level(c.g, add[1]), level(c.b, add[2])};
}

field::Rgb SceneRenderer::pixel(const CameraPose& pose, const SceneBall& ball, int u, int v) const {
  Frame frame;
  find_candidates(pose, ball, frame);
  find_lights(pose, ball, frame);
  const auto& r = rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u)];
  if (r[2] == 0.0f && r[0] == 0.0f && r[1] == 0.0f) return {0, 0, 0};
  const Vec3 d = static_cast<double>(r[2]) * pose.forward + (-static_cast<double>(r[0])) * pose.left +
                 (-static_cast<double>(r[1])) * pose.up;
  return exposed(trace(pose.position, d, ball, frame, u, v).color, frame, u, v);
}

void SceneRenderer::render(const CameraPose& pose, const SceneBall& ball, std::span<std::uint8_t> rgb) const {
  Frame frame;  // on the stack: no allocation per frame
  find_candidates(pose, ball, frame);
  find_lights(pose, ball, frame);
  const int w = width_;
  const int h = height_;
  if (rgb.size() < static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3) return;
  std::size_t i = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u, ++i) {
      const auto& r = rays_[i];
      if (r[2] == 0.0f && r[0] == 0.0f && r[1] == 0.0f) {  // outside the mirror's ring
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = 0;
        continue;
      }
      const Vec3 d = static_cast<double>(r[2]) * pose.forward + (-static_cast<double>(r[0])) * pose.left +
                     (-static_cast<double>(r[1])) * pose.up;
      const field::Rgb c = exposed(trace(pose.position, d, ball, frame, u, v).color, frame, u, v);
      rgb[3 * i] = c.r;
      rgb[3 * i + 1] = c.g;
      rgb[3 * i + 2] = c.b;
    }
  }
}

}  // namespace touchline::mocks
