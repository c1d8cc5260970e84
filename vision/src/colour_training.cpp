#include "touchline/vision/colour_training.hpp"

#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>

#include <toml++/toml.h>

#include "touchline/image/ppm.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/yuyv.hpp"

namespace touchline::vision {

namespace {

[[noreturn]] void bad(const std::filesystem::path& file, const toml::node& at, const std::string& what) {
  const auto line = at.source().begin.line;
  throw std::runtime_error(file.string() + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

}  // namespace

TrainingSet load_training_set(const std::filesystem::path& images_dir, const std::filesystem::path& labels_file) {
  toml::table root;
  try {
    root = toml::parse_file(labels_file.string());
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(labels_file.string() + ":" + std::to_string(e.source().begin.line) + ": " +
                             std::string(e.description()));
  }
  const toml::array* images = root["image"].as_array();
  if (!images || images->empty()) {
    throw std::runtime_error(labels_file.string() + ": no [[image]] tables; expected at least one picture with regions");
  }
  TrainingSet set;
  for (const toml::node& node : *images) {
    const toml::table* image = node.as_table();
    if (!image) bad(labels_file, node, "an [[image]] entry is not a table");
    const auto file = (*image)["file"].value<std::string>();
    if (!file) bad(labels_file, node, "an [[image]] without file = \"<picture>.ppm\"");
    const auto picture = image::read_ppm(images_dir / *file);
    if (picture.width % 2 != 0) {
      bad(labels_file, node, *file + " is " + std::to_string(picture.width) + " pixels wide; YUYV needs an even width");
    }
    const int w = static_cast<int>(picture.width), h = static_cast<int>(picture.height);
    std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 2);
    encode_yuyv(picture.rgb, w, h, yuyv);
    const YuyvView view(yuyv.data(), w, h, static_cast<std::size_t>(w) * 2);
    const toml::array* regions = (*image)["region"].as_array();
    if (!regions || regions->empty()) bad(labels_file, node, *file + " has no [[image.region]]");
    for (const toml::node& rn : *regions) {
      const toml::table* region = rn.as_table();
      if (!region) bad(labels_file, rn, "a region is not a table");
      const auto name = (*region)["class"].value<std::string>();
      if (!name) bad(labels_file, rn, "a region without class = \"<colour>\"");
      const auto cls = colour_class_named(*name);
      if (!cls) bad(labels_file, *region->get("class"), "class \"" + *name + "\" is not a field colour (green, white, orange, ...)");
      const toml::array* rect = (*region)["rect"].as_array();
      std::array<std::int64_t, 4> r{};
      bool ok = rect && rect->size() == 4;
      for (std::size_t i = 0; ok && i < 4; ++i) {
        const auto v = (*rect)[i].value<std::int64_t>();
        ok = v.has_value();
        if (ok) r[i] = *v;
      }
      const toml::node* rect_node = region->get("rect");
      if (!ok) bad(labels_file, rect_node ? *rect_node : rn, "rect must be [u, v, width, height], four integers");
      if (r[0] < 0 || r[1] < 0 || r[2] <= 0 || r[3] <= 0 || r[0] + r[2] > w || r[1] + r[3] > h) {
        bad(labels_file, *rect_node,
            "rect [" + std::to_string(r[0]) + ", " + std::to_string(r[1]) + ", " + std::to_string(r[2]) + ", " +
                std::to_string(r[3]) + "] is not inside " + *file + " (" + std::to_string(w) + " x " +
                std::to_string(h) + ")");
      }
      for (int v = static_cast<int>(r[1]); v < r[1] + r[3]; ++v)
        for (int u = static_cast<int>(r[0]); u < r[0] + r[2]; ++u) set.pixels.push_back({view.at(u, v), *cls});
      ++set.regions;
    }
    ++set.images;
  }
  return set;
}

TrainingSplit split_held_out(std::span<const LabelledPixel> pixels, double share, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution held(std::clamp(share, 0.0, 1.0));
  TrainingSplit s;
  for (const auto& p : pixels) (held(rng) ? s.held_out : s.train).push_back(p);
  return s;
}

std::uint64_t ConfusionMatrix::total(ColourClass truth) const {
  std::uint64_t t = 0;
  for (auto x : n[truth]) t += x;
  return t;
}

double ConfusionMatrix::recall(ColourClass c) const {
  const auto t = total(c);
  return t ? static_cast<double>(n[c][c]) / static_cast<double>(t) : 0.0;
}

double ConfusionMatrix::precision(ColourClass c) const {
  std::uint64_t t = 0;
  for (std::size_t k = 0; k < kMaxClasses; ++k) t += n[k][c];
  return t ? static_cast<double>(n[c][c]) / static_cast<double>(t) : 0.0;
}

ConfusionMatrix confusion(const ColourTable& table, std::span<const LabelledPixel> pixels) {
  ConfusionMatrix m;
  for (const auto& p : pixels) ++m.n[p.cls][table.classify(p.colour)];
  return m;
}

std::string format_confusion(const ConfusionMatrix& m) {
  std::ostringstream out;
  char line[160];
  std::snprintf(line, sizeof line, "%-8s %8s %7s %9s  %s\n", "class", "pixels", "recall", "precision", "mistaken for");
  out << line;
  for (std::size_t c = 1; c < kMaxClasses; ++c) {
    const auto cls = static_cast<ColourClass>(c);
    if (m.total(cls) == 0) continue;
    std::string wrong;
    for (std::size_t k = 0; k < kMaxClasses; ++k) {
      if (k == c || m.n[c][k] == 0) continue;
      wrong += (wrong.empty() ? "" : ", ") + colour_class_name(static_cast<ColourClass>(k)) + " " +
               std::to_string(m.n[c][k]);
    }
    std::snprintf(line, sizeof line, "%-8s %8llu %7.3f %9.3f  ", colour_class_name(cls).c_str(),
                  static_cast<unsigned long long>(m.total(cls)), m.recall(cls), m.precision(cls));
    out << line << (wrong.empty() ? "-" : wrong) << '\n';
  }
  return out.str();
}

}  // namespace touchline::vision
