#include "touchline/vision/qr_landmark.hpp"

#include "touchline/vision/qr_corner_refinement.hpp"

#define ZX_USE_UTF8 1  // zxing-cpp 1.4: text() as UTF-8 std::string
#include <ZXing/ReadBarcode.h>

#include <algorithm>
#include <cmath>

namespace touchline::vision {

hal::Pixel QrLandmark::center() const {
  hal::Pixel c{0.0, 0.0};
  for (const auto& p : corners) {
    c[0] += p[0] / 4.0;
    c[1] += p[1] / 4.0;
  }
  return c;
}

QrLandmarkReader::QrLandmarkReader(PayloadLimits limits) : limits_(limits) {}

std::size_t QrLandmarkReader::read(const hal::FrameView& frame, std::span<QrLandmark> out,
                                   std::optional<ImageRegion> region) {
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(frame.data.data());
  const std::size_t needed = frame.height == 0 ? 0 : static_cast<std::size_t>(frame.height - 1) * frame.stride_bytes +
                                                         frame.width * bytes_per_pixel(frame.pixel_format);
  const bool luma_format = frame.pixel_format == hal::PixelFormat::yuyv || frame.pixel_format == hal::PixelFormat::grey;
  if (!luma_format || frame.width == 0 || frame.height == 0 || frame.data.size() < needed) {
    ++stats_.frames;
    ++unreadable_frames_;
    return 0;
  }
  const int pixel_stride = frame.pixel_format == hal::PixelFormat::yuyv ? 2 : 1;
  const std::size_t n = read_luma(bytes, static_cast<int>(frame.width), static_cast<int>(frame.height),
                                  static_cast<int>(frame.stride_bytes), pixel_stride, out, region);
  for (std::size_t i = 0; i < n; ++i) out[i].capture_time = frame.capture_time;
  return n;
}

std::size_t QrLandmarkReader::read_luma(const std::uint8_t* luma, int width, int height, int row_stride,
                                        int pixel_stride, std::span<QrLandmark> out,
                                        std::optional<ImageRegion> region) {
  ++stats_.frames;
  ImageRegion r = region.value_or(ImageRegion{0, 0, width, height});
  const int left = std::clamp(r.left, 0, width), top = std::clamp(r.top, 0, height);
  const int right = std::clamp(r.left + r.width, 0, width), bottom = std::clamp(r.top + r.height, 0, height);
  if (right - left < 21 || bottom - top < 21) return 0;  // smaller than a version-1 code's modules

  const ZXing::ImageView whole(luma, width, height, ZXing::ImageFormat::Lum, row_stride, pixel_stride);
  const ZXing::ImageView view = whole.cropped(left, top, right - left, bottom - top);
  ZXing::DecodeHints hints;
  hints.setFormats(ZXing::BarcodeFormat::QRCode);
  hints.setTryHarder(true);
  hints.setTryRotate(false);  // the codes hang upright on walls
  const ZXing::Results results = ZXing::ReadBarcodes(view, hints);

  std::size_t n = 0;
  for (const ZXing::Result& result : results) {
    if (!result.isValid()) continue;
    ++stats_.decoded;
    const std::string text = result.text();
    const PayloadParse parsed = parse_payload(text, limits_);
    if (!parsed.payload) {
      ++stats_.rejected[static_cast<std::size_t>(parsed.error)];
      last_rejection_ = describe(parsed.error);
      continue;
    }
    ++stats_.accepted;
    if (n == out.size()) continue;  // counted, no room to report it
    QrLandmark& l = out[n++];
    l.payload = *parsed.payload;
    l.refined = false;
    // zxing-cpp's corners are whole pixels in a frame whose pixel (0, 0) spans [0, 1]:
    // touchline puts that pixel's centre at (0, 0). Measured on rendered codes: without the
    // half-pixel shift every corner is 0.5 px off along both axes.
    const auto& pos = result.position();  // top-left, top-right, bottom-right, bottom-left
    for (std::size_t i = 0; i < 4; ++i) {
      l.corners[i] = {pos[i].x + left - 0.5, pos[i].y + top - 0.5};
    }
    // To a tenth of a pixel, where the code's finder rings allow (qr_corner_refinement.hpp).
    if (const auto refined = refine_qr_corners({luma, width, height, row_stride, pixel_stride}, l.corners)) {
      l.corners = *refined;
      l.refined = true;
      ++stats_.refined;
    }
    l.capture_time = {};
  }
  return n;
}

std::optional<ImageRegion> region_for_bearing(const hal::CameraIntrinsics& k, double bearing_rad,
                                              double half_width_rad) {
  // Image columns grow to the right; a bearing to the left is positive.
  const auto column = [&](double b) { return k.cx - k.fx * std::tan(b); };
  const double limit = std::numbers::pi / 2.0 - 1e-3;
  const double lo = std::clamp(bearing_rad + half_width_rad, -limit, limit);
  const double hi = std::clamp(bearing_rad - half_width_rad, -limit, limit);
  const int left = static_cast<int>(std::floor(std::max(0.0, column(lo))));
  const int right = static_cast<int>(std::ceil(std::min<double>(k.width, column(hi))));
  if (right <= left) return std::nullopt;
  return ImageRegion{left, 0, right - left, k.height};
}

}  // namespace touchline::vision
