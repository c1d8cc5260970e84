#pragma once
// Sub-pixel corners of a QR code's module square. A decoder's corners are good to a pixel or
// two; the SanBot measurements (localization/sanbot.hpp) read the code's viewing angle from
// the difference of its two edges' heights, a fraction of a pixel for a code a metre or two
// away, so the corners must be found to a tenth of a pixel.
//
// Each of the square's four sides is found where the code is surely dark along it: the
// finder patterns' outer rings (7 modules from each of the three finder corners; the
// bottom-right corner has none). At points half a module apart along those stretches, the
// luma profile across the side gives the crossing from the dark ring to the white quiet
// zone, at the level halfway between the two; a line is fitted through each side's
// crossings (total least squares), and the corners are the lines' intersections. The
// module count comes from the first dark run along the top side, the finder's 7 modules.


#include <array>
#include <cstdint>
#include <optional>

#include "touchline/hal/camera_model.hpp"

namespace touchline::vision {

struct LumaImage {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int row_stride = 0;    // bytes from one row to the next
  int pixel_stride = 1;  // bytes from one pixel to the next (2: YUYV's Y bytes)
};

// The refined corners (top-left, top-right, bottom-right, bottom-left, pixel centres at
// integer coordinates), or nullopt when a side gives too few crossings or a corner would
// move further than `max_shift_px` from the decoder's (the bottom-right, which the decoder
// estimates, two modules if that is more).
std::optional<std::array<hal::Pixel, 4>> refine_qr_corners(const LumaImage& image,
                                                            const std::array<hal::Pixel, 4>& corners,
                                                            double max_shift_px = 3.0);

}  // namespace touchline::vision
