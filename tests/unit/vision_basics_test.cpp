// The vision library's shared vocabulary: colour classes by field colour name, the class
// image, and reading YUYV pixels where they lie.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "touchline/field/field.hpp"
#include "touchline/vision/class_image.hpp"
#include "touchline/vision/colour_class.hpp"
#include "touchline/vision/yuyv.hpp"

namespace vision = touchline::vision;

TEST(VisionBasics, ColourClassesAreTheFieldsColourNames) {
  const auto orange = vision::colour_class_named("orange");
  ASSERT_TRUE(orange);
  EXPECT_NE(*orange, vision::kUnknown);
  EXPECT_EQ(vision::colour_class_name(*orange), "orange");
  EXPECT_EQ(vision::colour_class_name(vision::kUnknown), "unknown");
  EXPECT_FALSE(vision::colour_class_named("mauve"));
  EXPECT_EQ(vision::colour_class_count(), touchline::field::color_names().size() + 1);
  EXPECT_LE(vision::colour_class_count(), vision::kMaxClasses);
}

TEST(VisionBasics, AClassImageStartsUnknownAndKeepsWhatIsSet) {
  vision::ClassImage img(4, 3);
  EXPECT_EQ(img.at(3, 2), vision::kUnknown);
  img.set(3, 2, 5);
  EXPECT_EQ(img.at(3, 2), 5);
  EXPECT_EQ(img.row(2)[3], 5);
  EXPECT_TRUE(img.contains(0, 0));
  EXPECT_FALSE(img.contains(4, 0));
  img.clear();
  EXPECT_EQ(img.at(3, 2), vision::kUnknown);
}

TEST(VisionBasics, YuyvPixelsShareTheirPairsChroma) {
  // Two rows of two pixels, padded to a stride of 6 bytes.
  const std::array<std::uint8_t, 12> bytes = {10, 100, 20, 200, 0, 0, 30, 110, 40, 210, 0, 0};
  const vision::YuyvView view(bytes.data(), 2, 2, 6);
  EXPECT_EQ(view.at(0, 0).y, 10);
  EXPECT_EQ(view.at(1, 0).y, 20);
  EXPECT_EQ(view.at(1, 0).u, 100);
  EXPECT_EQ(view.at(0, 0).v, 200);
  EXPECT_EQ(view.at(1, 1).y, 40);
  EXPECT_EQ(view.at(0, 1).v, 210);
}
