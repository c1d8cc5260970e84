#pragma once
// The ERSOW paper's DNN path: an SSD-style detector run through OpenCV's dnn module. The
// frame (YUYV, GREY or RGB24) becomes a 300 x 300 blob (scaled by `scale` after subtracting
// `mean`, RGB order), the network's last layer is a DetectionOutput ([1, 1, N, 7]: image,
// class, confidence, and the box's corners as fractions of the image), and detections at or
// above the confidence threshold (0.5, the paper's) come back in the frame's pixels.
// The model is read from Caffe files (prototxt and caffemodel). No trained ERSOW model is
// here: the tests write a small network of their own that exercises this path.
// OpenCV allocates while it runs the network: this belongs on the camera's thread.

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "touchline/hal/camera.hpp"

namespace touchline::vision {

struct SsdConfig {
  int input_size = 300;
  double scale = 1.0 / 127.5;
  double mean = 127.5;
  float confidence = 0.5f;
};

struct SsdDetection {
  int class_id = 0;
  float confidence = 0.0f;
  double left = 0.0, top = 0.0, right = 0.0, bottom = 0.0;  // pixels of the frame
};

class SsdDetector {
 public:
  // Throws std::runtime_error naming the files when OpenCV cannot read the model.
  SsdDetector(const std::string& prototxt, const std::string& caffemodel, SsdConfig config);
  ~SsdDetector();
  SsdDetector(const SsdDetector&) = delete;
  SsdDetector& operator=(const SsdDetector&) = delete;

  // The detections in `frame`, into `out`, best first; returns how many. A frame in another
  // format, or a network whose output is not a DetectionOutput, gives none and is counted.
  std::size_t detect(const hal::FrameView& frame, std::span<SsdDetection> out);
  std::uint64_t unreadable_frames() const { return unreadable_frames_; }

 private:
  struct Net;
  SsdConfig config_;
  std::unique_ptr<Net> net_;
  std::uint64_t unreadable_frames_ = 0;
};

}  // namespace touchline::vision
