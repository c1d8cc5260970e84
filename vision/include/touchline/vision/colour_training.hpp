#pragma once
// Training data for a colour table: labelled pixels from pictures and a labels file, a
// seeded split into training and held-out pixels, and the confusion of a table on pixels
// whose class is known (what `touchline vision train` reports).
//
// The labels file (TOML) names each picture (a binary PPM or PGM, relative to the images
// folder) and rectangles of it that show one colour class:
//
//   [[image]]
//   file = "frame0.ppm"
//   [[image.region]]
//   class = "orange"          # a field colour name (field::color_names())
//   rect = [120, 80, 10, 6]   # u, v, width, height in pixels
//
// Each picture is encoded as the camera would deliver it (YUYV: a pair of pixels shares
// its chroma) before its pixels are read, so the table learns the colours it will see.

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "touchline/vision/colour_table.hpp"

namespace touchline::vision {

struct TrainingSet {
  std::vector<LabelledPixel> pixels;
  std::size_t images = 0;
  std::size_t regions = 0;
};

// Throws std::runtime_error naming the file (and line of the labels file): a TOML error,
// a missing key, an unknown class, a rectangle outside its picture, a picture that cannot
// be read, or a width that is odd (YUYV pairs pixels).
TrainingSet load_training_set(const std::filesystem::path& images_dir, const std::filesystem::path& labels_file);

struct TrainingSplit {
  std::vector<LabelledPixel> train;
  std::vector<LabelledPixel> held_out;
};
// Each pixel is held out with probability `share`, by a generator seeded with `seed`.
TrainingSplit split_held_out(std::span<const LabelledPixel> pixels, double share, std::uint64_t seed);

struct ConfusionMatrix {
  std::array<std::array<std::uint64_t, kMaxClasses>, kMaxClasses> n{};  // [true class][table's class]
  std::uint64_t total(ColourClass truth) const;
  double recall(ColourClass c) const;     // of the pixels of class c, the share the table calls c
  double precision(ColourClass c) const;  // of the pixels the table calls c, the share that are c
};
ConfusionMatrix confusion(const ColourTable& table, std::span<const LabelledPixel> pixels);
// One line per true class present: its pixel count, recall, precision, and where its
// misclassified pixels went.
std::string format_confusion(const ConfusionMatrix& m);

}  // namespace touchline::vision
