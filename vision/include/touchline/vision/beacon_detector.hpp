#pragma once
// The SAURO robot's landmarks (paper 002): infrared LEDs, which the CCD sees as small
// bright spots on a darker room. A spot is a 4-connected component of pixels whose luma
// is at least `threshold`, of an area between min_area_px and max_area_px (a lit window
// or a white wall is not an LED). Its centre is the intensity-weighted centroid over
// its box grown by halo_px, each pixel weighted by how far its luma stands above the
// background (the mean luma of the grown box's border): the dim, partly covered pixels
// at the rim below the threshold count too, which is what makes the centre sub-pixel.
// Pixel convention as hal::CameraIntrinsics: the centre of pixel (0, 0) is at (0, 0).
//
// Per frame the detector does not allocate: the label image and the component tables are
// sized at construction for the frame and max_spots.

#include <cstdint>
#include <span>
#include <vector>

#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

struct BeaconDetectorConfig {
  int threshold = 200;     // luma
  int min_area_px = 1;
  int max_area_px = 400;
  int halo_px = 2;
  std::size_t max_spots = 32;  // spots past this many (in raster order) are dropped and counted
};

struct BeaconSpot {
  double u = 0.0;  // sub-pixel centre
  double v = 0.0;
  int area_px = 0;          // pixels at or above the threshold
  int peak = 0;             // brightest luma
  double weight = 0.0;      // sum of luma above the background: a brightness measure
};

struct BeaconResult {
  std::size_t count = 0;       // spots written to the output
  std::size_t dropped = 0;     // components past max_spots or out of the area range
};

class BeaconDetector {
 public:
  // Throws std::invalid_argument for a frame size that is not positive or a configuration
  // out of range.
  BeaconDetector(int width, int height, BeaconDetectorConfig config = {});

  // A grey frame: `luma` with `stride` bytes per row. Writes at most out.size() spots.
  BeaconResult detect_grey(const std::uint8_t* luma, std::size_t stride, std::span<BeaconSpot> out);
  // A YUYV frame, read in place (luma is every other byte).
  BeaconResult detect(const YuyvView& frame, std::span<BeaconSpot> out);

 private:
  struct Component {
    int u0, u1, v0, v1;
    int area;
    int peak;
  };
  template <typename Luma>
  BeaconResult run(const Luma& luma, std::span<BeaconSpot> out);
  int find(int label);

  int width_;
  int height_;
  BeaconDetectorConfig config_;
  std::vector<std::int32_t> labels_;   // per pixel: 0 dark, else a provisional label
  std::vector<std::int32_t> parent_;   // union-find over provisional labels
  std::vector<Component> components_;  // per root label
};

}  // namespace touchline::vision
