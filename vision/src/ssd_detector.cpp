#include "touchline/vision/ssd_detector.hpp"

#include <algorithm>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace touchline::vision {

struct SsdDetector::Net {
  cv::dnn::Net net;
  cv::Mat rgb;
};

SsdDetector::SsdDetector(const std::string& prototxt, const std::string& caffemodel, SsdConfig config)
    : config_(config), net_(std::make_unique<Net>()) {
  try {
    net_->net = cv::dnn::readNetFromCaffe(prototxt, caffemodel);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("SSD model " + prototxt + " + " + caffemodel + ": OpenCV cannot read it: " + e.what());
  }
  if (net_->net.empty()) throw std::runtime_error("SSD model " + prototxt + " + " + caffemodel + ": no layers");
  net_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
}

SsdDetector::~SsdDetector() = default;

std::size_t SsdDetector::detect(const hal::FrameView& frame, std::span<SsdDetection> out) {
  const std::size_t bpp = bytes_per_pixel(frame.pixel_format);
  const bool fits = bpp != 0 && frame.width > 0 && frame.height > 0 && frame.stride_bytes >= frame.width * bpp &&
                    frame.data.size() >= static_cast<std::size_t>(frame.height - 1) * frame.stride_bytes + frame.width * bpp;
  if (!fits) {
    ++unreadable_frames_;
    return 0;
  }
  const int w = static_cast<int>(frame.width), h = static_cast<int>(frame.height);
  void* data = const_cast<std::byte*>(frame.data.data());
  switch (frame.pixel_format) {
    case hal::PixelFormat::yuyv:
      cv::cvtColor(cv::Mat(h, w, CV_8UC2, data, frame.stride_bytes), net_->rgb, cv::COLOR_YUV2RGB_YUYV);
      break;
    case hal::PixelFormat::grey:
      cv::cvtColor(cv::Mat(h, w, CV_8UC1, data, frame.stride_bytes), net_->rgb, cv::COLOR_GRAY2RGB);
      break;
    case hal::PixelFormat::rgb24:
      cv::Mat(h, w, CV_8UC3, data, frame.stride_bytes).copyTo(net_->rgb);
      break;
    default:
      ++unreadable_frames_;
      return 0;
  }
  const cv::Mat blob = cv::dnn::blobFromImage(net_->rgb, config_.scale, {config_.input_size, config_.input_size},
                                              cv::Scalar::all(config_.mean), false, false);
  net_->net.setInput(blob);
  cv::Mat result;
  try {
    result = net_->net.forward();
  } catch (const cv::Exception&) {
    ++unreadable_frames_;
    return 0;
  }
  // DetectionOutput: [1, 1, N, 7].
  if (result.dims != 4 || result.size[3] != 7) {
    ++unreadable_frames_;
    return 0;
  }
  const cv::Mat rows(result.size[2], 7, CV_32F, result.ptr<float>());
  std::size_t n = 0;
  for (int i = 0; i < rows.rows && n < out.size(); ++i) {
    const float* r = rows.ptr<float>(i);
    if (r[2] < config_.confidence) continue;
    out[n++] = {static_cast<int>(r[1]), r[2], std::clamp<double>(r[3], 0.0, 1.0) * w, std::clamp<double>(r[4], 0.0, 1.0) * h,
                std::clamp<double>(r[5], 0.0, 1.0) * w, std::clamp<double>(r[6], 0.0, 1.0) * h};
  }
  std::sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n),
            [](const SsdDetection& a, const SsdDetection& b) { return a.confidence > b.confidence; });
  return n;
}

}  // namespace touchline::vision
