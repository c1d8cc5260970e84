#pragma once
// Camera calibration from views of a planar chessboard (the Ball Blaster report's K, k1,
// k2, section 4.2, found here the usual OpenCV way): the inner corners of each view by
// cv::findChessboardCorners, refined by cv::cornerSubPix, then cv::calibrateCamera for the
// camera matrix and OpenCV's distortion coefficients, with the RMS reprojection error.
// Images are binary PGM (P5) or PPM (P6), 8 bits per sample, so no image codec library is
// needed (the CI has no OpenCV imgcodecs).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "touchline/hal/camera_model.hpp"

namespace touchline::vision {

struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, one byte per pixel
};

// Reads a binary PGM or PPM (colour is turned to grey, BT.601 weights). Throws
// std::runtime_error naming the file and what was wrong (not P5/P6, a maxval other than
// 255, a header or size that does not parse, data cut short).
GreyImage read_pnm(const std::filesystem::path& path);
// Writes a binary PGM; throws std::runtime_error naming the file on failure.
void write_pgm(const std::filesystem::path& path, const GreyImage& image);

struct ChessboardPattern {
  int columns = 9;  // inner corners across
  int rows = 6;     // inner corners down
  double square_m = 0.025;
};
// "chessboard:9x6" -> 9 x 6 inner corners; throws std::invalid_argument with the expected form.
ChessboardPattern parse_pattern(const std::string& text, double square_m);

struct CalibrationOptions {
  bool estimate_k3 = false;        // k3 is often overfitted from few views; fixed at 0 unless asked
  bool estimate_tangential = true;  // p1, p2
};

struct CalibrationResult {
  hal::CameraIntrinsics camera;
  double rms_px = 0.0;             // RMS reprojection error over all corners used
  std::vector<std::string> used;   // images whose corners were found
  std::vector<std::string> skipped;  // and those whose were not
};

// Calibrates from the PGM/PPM files in `dir` (sorted by name; other files ignored).
// Throws std::runtime_error when there are fewer than three usable views, the images
// differ in size, or a file does not read.
CalibrationResult calibrate_chessboard(const std::filesystem::path& dir, const ChessboardPattern& pattern,
                                       const CalibrationOptions& options = {});

// The camera as TOML: a [camera] table of width, height, fx, fy, cx, cy, k1, k2, p1, p2,
// k3 (the keys the sim camera backend takes) and the calibration's RMS error.
std::string camera_toml(const CalibrationResult& result, const ChessboardPattern& pattern);

// Reads a camera TOML back (what camera_toml writes, or one written by hand): the
// [camera] table's width, height, fx and cx, cy required, fy defaulting to fx, the
// distortion terms to 0. Throws std::runtime_error naming the file, the line and the key
// for a file that does not parse, a key that is missing or not a number, or a value out
// of range (a size that is not positive, a focal length that is not positive, a principal
// point outside the image).
hal::CameraIntrinsics read_camera_toml(const std::filesystem::path& path);

}  // namespace touchline::vision
