#include "touchline/vision/camera_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <toml++/toml.h>

#include "touchline/image/ppm.hpp"

namespace touchline::vision {

namespace {
std::runtime_error file_error(const std::filesystem::path& path, const std::string& what) {
  return std::runtime_error(path.string() + ": " + what);
}

bool is_pnm(const std::filesystem::path& p) {
  auto ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".pgm" || ext == ".ppm" || ext == ".pnm";
}
}  // namespace

GreyImage read_pnm(const std::filesystem::path& path) {
  const image::RgbImage rgb = image::read_ppm(path);  // throws, naming the file and the fault
  GreyImage img;
  img.width = static_cast<int>(rgb.width);
  img.height = static_cast<int>(rgb.height);
  const std::size_t n = static_cast<std::size_t>(rgb.width) * rgb.height;
  img.pixels.resize(n);
  for (std::size_t i = 0; i < n; ++i) {  // BT.601 luma (a grey file's three equal samples stay as they are)
    img.pixels[i] = static_cast<std::uint8_t>(
        (299 * rgb.rgb[3 * i] + 587 * rgb.rgb[3 * i + 1] + 114 * rgb.rgb[3 * i + 2] + 500) / 1000);
  }
  return img;
}

void write_pgm(const std::filesystem::path& path, const GreyImage& image) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw file_error(path, "cannot write");
  out << "P5\n" << image.width << ' ' << image.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(image.pixels.data()), static_cast<std::streamsize>(image.pixels.size()));
  if (!out) throw file_error(path, "write failed");
}

ChessboardPattern parse_pattern(const std::string& text, double square_m) {
  const std::string prefix = "chessboard:";
  ChessboardPattern p;
  p.square_m = square_m;
  int c = 0, r = 0;
  char x = 0;
  std::istringstream in(text.substr(std::min(text.size(), prefix.size())));
  if (text.rfind(prefix, 0) != 0 || !(in >> c >> x >> r) || x != 'x' || !in.eof() || c < 2 || r < 2 || c > 100 ||
      r > 100)
    throw std::invalid_argument("pattern '" + text +
                                "': expected chessboard:COLSxROWS, inner corners, each 2 to 100 (e.g. chessboard:9x6)");
  if (!(square_m > 0.0)) throw std::invalid_argument("square size must be positive, found " + std::to_string(square_m));
  p.columns = c;
  p.rows = r;
  return p;
}

CalibrationResult calibrate_chessboard(const std::filesystem::path& dir, const ChessboardPattern& pattern,
                                       const CalibrationOptions& options) {
  if (!std::filesystem::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a directory");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file() && is_pnm(e.path())) files.push_back(e.path());
  std::sort(files.begin(), files.end());

  std::vector<cv::Point3f> board;
  for (int r = 0; r < pattern.rows; ++r)
    for (int c = 0; c < pattern.columns; ++c)
      board.emplace_back(static_cast<float>(c * pattern.square_m), static_cast<float>(r * pattern.square_m), 0.0f);

  CalibrationResult result;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  cv::Size size;
  for (const auto& f : files) {
    const GreyImage img = read_pnm(f);
    const cv::Size s(img.width, img.height);
    if (size.area() == 0) size = s;
    if (s != size)
      throw file_error(f, "image is " + std::to_string(s.width) + "x" + std::to_string(s.height) + ", the others " +
                              std::to_string(size.width) + "x" + std::to_string(size.height));
    const cv::Mat grey(s, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
    std::vector<cv::Point2f> corners;
    const bool found = cv::findChessboardCorners(grey, cv::Size(pattern.columns, pattern.rows), corners,
                                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (!found) {
      result.skipped.push_back(f.filename().string());
      continue;
    }
    cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-4));
    image_points.push_back(std::move(corners));
    object_points.push_back(board);
    result.used.push_back(f.filename().string());
  }
  if (image_points.size() < 3)
    throw std::runtime_error(dir.string() + ": the chessboard (" + std::to_string(pattern.columns) + "x" +
                             std::to_string(pattern.rows) + " inner corners) was found in " +
                             std::to_string(image_points.size()) + " of " + std::to_string(files.size()) +
                             " PGM/PPM images; at least 3 views are needed");

  cv::Mat k, d;
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (!options.estimate_k3) flags |= cv::CALIB_FIX_K3;
  if (!options.estimate_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  result.rms_px = cv::calibrateCamera(object_points, image_points, size, k, d, rvecs, tvecs, flags);
  auto& cam = result.camera;
  cam.width = size.width;
  cam.height = size.height;
  cam.fx = k.at<double>(0, 0);
  cam.fy = k.at<double>(1, 1);
  cam.cx = k.at<double>(0, 2);
  cam.cy = k.at<double>(1, 2);
  const auto* dc = d.ptr<double>();
  cam.k1 = dc[0];
  cam.k2 = dc[1];
  cam.p1 = dc[2];
  cam.p2 = dc[3];
  cam.k3 = d.total() > 4 ? dc[4] : 0.0;
  return result;
}

std::string camera_toml(const CalibrationResult& r, const ChessboardPattern& p) {
  char buf[1024];
  const auto& c = r.camera;
  std::snprintf(buf, sizeof buf,
                "# Written by `touchline calibrate camera` from %zu views of a %dx%d chessboard (%.4f m squares).\n"
                "# RMS reprojection error %.4f px. OpenCV's model: camera matrix and k1, k2, p1, p2, k3.\n"
                "[camera]\n"
                "width = %d\nheight = %d\n"
                "fx = %.6f\nfy = %.6f\ncx = %.6f\ncy = %.6f\n"
                "k1 = %.8f\nk2 = %.8f\np1 = %.8f\np2 = %.8f\nk3 = %.8f\n"
                "rms_reprojection_px = %.6f\n",
                r.used.size(), p.columns, p.rows, p.square_m, r.rms_px, c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.k1,
                c.k2, c.p1, c.p2, c.k3, r.rms_px);
  return buf;
}

hal::CameraIntrinsics read_camera_toml(const std::filesystem::path& path) {
  toml::table root;
  try {
    root = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(path.string() + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " +
                             std::string(e.description()));
  }
  const toml::table* cam = root["camera"].as_table();
  if (cam == nullptr) {
    throw file_error(path, "no [camera] table (expected what `touchline calibrate camera` writes)");
  }
  const auto at = [&](const toml::node* n) {
    const auto line = n ? n->source().begin.line : cam->source().begin.line;
    return path.string() + ":" + std::to_string(line) + ": ";
  };
  const auto number = [&](const char* key, std::optional<double> fallback) -> double {
    const toml::node* n = cam->get(key);
    if (n == nullptr) {
      if (fallback) return *fallback;
      throw std::runtime_error(at(nullptr) + "[camera] has no " + key + " (expected a number)");
    }
    if (const auto v = n->value<double>()) {
      if (std::isfinite(*v)) return *v;
    }
    throw std::runtime_error(at(n) + key + ": expected a finite number, found " +
                             std::string(n->is_string() ? "a string" : n->is_boolean() ? "a boolean" : "another type"));
  };
  hal::CameraIntrinsics k;
  const double w = number("width", std::nullopt), h = number("height", std::nullopt);
  if (!(w >= 2.0 && w <= 16384.0 && w == std::floor(w)) || !(h >= 2.0 && h <= 16384.0 && h == std::floor(h))) {
    throw std::runtime_error(at(cam->get("width")) + "width and height: expected whole numbers of pixels, 2 to 16384, found " +
                             std::to_string(w) + " x " + std::to_string(h));
  }
  k.width = static_cast<int>(w);
  k.height = static_cast<int>(h);
  k.fx = number("fx", std::nullopt);
  k.fy = number("fy", k.fx);
  if (!(k.fx > 0.0) || !(k.fy > 0.0)) {
    throw std::runtime_error(at(cam->get("fx")) + "fx and fy: expected positive focal lengths in pixels, found " +
                             std::to_string(k.fx) + ", " + std::to_string(k.fy));
  }
  k.cx = number("cx", std::nullopt);
  k.cy = number("cy", std::nullopt);
  if (!(k.cx >= 0.0 && k.cx <= w && k.cy >= 0.0 && k.cy <= h)) {
    throw std::runtime_error(at(cam->get("cx")) + "cx, cy: expected a principal point inside the " +
                             std::to_string(k.width) + " x " + std::to_string(k.height) + " image, found " +
                             std::to_string(k.cx) + ", " + std::to_string(k.cy));
  }
  k.k1 = number("k1", 0.0);
  k.k2 = number("k2", 0.0);
  k.p1 = number("p1", 0.0);
  k.p2 = number("p2", 0.0);
  k.k3 = number("k3", 0.0);
  return k;
}

}  // namespace touchline::vision
