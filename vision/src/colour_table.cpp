#include "touchline/vision/colour_table.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include "touchline/vision/colour_space.hpp"

namespace touchline::vision {

namespace {

constexpr const char* kMagic = "touchline-colour-table";
constexpr int kVersion = 1;

// One fitted Gaussian in YUV: weight, mean, and the inverse and log-determinant of its
// covariance.
struct Component {
  double log_weight = 0.0;
  std::array<double, 3> mean{};
  std::array<double, 9> inverse{};
  double log_norm = 0.0;  // log of 1 / sqrt((2 pi)^3 det)
};

bool invert3(const std::array<double, 9>& m, std::array<double, 9>& inv, double& det) {
  det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
  if (!(det > 0.0)) return false;
  inv = {(m[4] * m[8] - m[5] * m[7]) / det, (m[2] * m[7] - m[1] * m[8]) / det, (m[1] * m[5] - m[2] * m[4]) / det,
         (m[5] * m[6] - m[3] * m[8]) / det, (m[0] * m[8] - m[2] * m[6]) / det, (m[2] * m[3] - m[0] * m[5]) / det,
         (m[3] * m[7] - m[4] * m[6]) / det, (m[1] * m[6] - m[0] * m[7]) / det, (m[0] * m[4] - m[1] * m[3]) / det};
  return true;
}

double log_density(const std::vector<Component>& mixture, const std::array<double, 3>& x) {
  double best = -1e300;
  std::array<double, 8> terms{};
  std::size_t n = 0;
  for (const auto& c : mixture) {
    const double d0 = x[0] - c.mean[0], d1 = x[1] - c.mean[1], d2 = x[2] - c.mean[2];
    const auto& a = c.inverse;
    const double q = d0 * (a[0] * d0 + a[1] * d1 + a[2] * d2) + d1 * (a[3] * d0 + a[4] * d1 + a[5] * d2) +
                     d2 * (a[6] * d0 + a[7] * d1 + a[8] * d2);
    const double t = c.log_weight + c.log_norm - 0.5 * q;
    if (n < terms.size()) terms[n++] = t;
    best = std::max(best, t);
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += std::exp(terms[i] - best);
  return best + std::log(sum);
}

// Fits `k` Gaussians to the rows of `samples` (n x 3, CV_64F). The table quantises colours
// into cells 8 levels wide, so each covariance is widened by a cell's own variance
// (8^2 / 12 per axis): a class whose pixels are nearly one colour still fills the cells
// around it instead of only the cell its mean lies in.
std::vector<Component> fit_mixture(const cv::Mat& samples, int k, const std::string& name) {
  auto em = cv::ml::EM::create();
  em->setClustersNumber(k);
  em->setCovarianceMatrixType(cv::ml::EM::COV_MAT_GENERIC);
  em->setTermCriteria(cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-4));
  if (!em->trainEM(samples)) throw std::invalid_argument("EM did not converge for class " + name);
  const cv::Mat means = em->getMeans();
  const cv::Mat weights = em->getWeights();
  std::vector<cv::Mat> covs;
  em->getCovs(covs);
  std::vector<Component> out;
  constexpr double kCellVariance = 64.0 / 12.0;
  for (int j = 0; j < k; ++j) {
    const double w = weights.at<double>(0, j);
    if (!(w > 1e-6)) continue;
    Component c;
    c.log_weight = std::log(w);
    for (int a = 0; a < 3; ++a) c.mean[static_cast<std::size_t>(a)] = means.at<double>(j, a);
    std::array<double, 9> cov{};
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) cov[static_cast<std::size_t>(a * 3 + b)] = covs[static_cast<std::size_t>(j)].at<double>(a, b);
      cov[static_cast<std::size_t>(a * 4)] += kCellVariance;
    }
    double det = 0.0;
    if (!invert3(cov, c.inverse, det)) throw std::invalid_argument("a degenerate Gaussian for class " + name);
    c.log_norm = -0.5 * (3.0 * std::log(2.0 * std::numbers::pi) + std::log(det));
    out.push_back(c);
  }
  if (out.empty()) throw std::invalid_argument("EM found no component for class " + name);
  return out;
}

bool in_hue(double h, double lo, double hi) { return lo <= hi ? (h >= lo && h <= hi) : (h >= lo || h <= hi); }

[[noreturn]] void bad_file(const std::filesystem::path& file, const std::string& what) {
  throw std::runtime_error(file.string() + ": " + what);
}

}  // namespace

Yuv table_cell_centre(std::size_t index) {
  return {static_cast<std::uint8_t>(((index >> 10) & 31U) * 8 + 4), static_cast<std::uint8_t>(((index >> 5) & 31U) * 8 + 4),
          static_cast<std::uint8_t>((index & 31U) * 8 + 4)};
}

ColourTable ColourTable::from_hs_boxes(std::span<const HsBox> boxes) {
  ColourTable t;
  for (std::size_t i = 0; i < kTableCells; ++i) {
    const Hsi c = rgb_to_hsi(yuv_to_rgb(table_cell_centre(i)));
    for (const auto& b : boxes) {
      if (in_hue(c.h_deg, b.h_min_deg, b.h_max_deg) && c.s >= b.s_min && c.s <= b.s_max && c.i >= b.i_min &&
          c.i <= b.i_max) {
        t.cells_[i] = b.cls;
        break;
      }
    }
  }
  return t;
}

ColourTable ColourTable::train(std::span<const LabelledPixel> pixels, const TrainOptions& options) {
  std::array<std::vector<Yuv>, kMaxClasses> by_class;
  for (const auto& p : pixels) {
    if (p.cls == kUnknown || p.cls >= kMaxClasses) continue;
    by_class[p.cls].push_back(p.colour);
  }
  std::mt19937_64 rng(options.seed);
  cv::theRNG().state = options.seed;  // EM's k-means start
  struct Model {
    ColourClass cls;
    double log_prior;
    std::vector<Component> mixture;
  };
  std::vector<Model> models;
  double total = 0.0;
  for (const auto& v : by_class) total += static_cast<double>(v.size());
  if (total == 0.0) throw std::invalid_argument("no labelled pixels to train on");
  std::vector<double> priors;
  for (std::size_t c = 1; c < kMaxClasses; ++c) {
    auto& px = by_class[c];
    if (px.empty()) continue;
    const std::string name = colour_class_name(static_cast<ColourClass>(c));
    const int k = options.class_components[c] > 0 ? options.class_components[c] : options.components;
    if (k < 1 || px.size() < static_cast<std::size_t>(4 * k)) {
      throw std::invalid_argument("class " + name + " has " + std::to_string(px.size()) + " pixels, too few for " +
                                  std::to_string(k) + " components (at least " + std::to_string(4 * k) + ")");
    }
    const double share = static_cast<double>(px.size()) / total;
    if (px.size() > options.max_pixels_per_class) {
      std::shuffle(px.begin(), px.end(), rng);
      px.resize(options.max_pixels_per_class);
    }
    cv::Mat samples(static_cast<int>(px.size()), 3, CV_64F);
    for (std::size_t i = 0; i < px.size(); ++i) {
      samples.at<double>(static_cast<int>(i), 0) = px[i].y;
      samples.at<double>(static_cast<int>(i), 1) = px[i].u;
      samples.at<double>(static_cast<int>(i), 2) = px[i].v;
    }
    const double scale = options.prior_scale[c] > 0.0 ? options.prior_scale[c] : 1.0;
    priors.push_back(share * scale);
    models.push_back({static_cast<ColourClass>(c), 0.0, fit_mixture(samples, k, name)});
  }
  double prior_sum = 0.0;
  for (double p : priors) prior_sum += p;
  const double bg = std::clamp(options.background_prior, 0.0, 0.99);
  for (std::size_t m = 0; m < models.size(); ++m) models[m].log_prior = std::log((1.0 - bg) * priors[m] / prior_sum);
  // The background: uniform over the 256^3 colour cube.
  const double log_background = bg > 0.0 ? std::log(bg) - 3.0 * std::log(256.0) : -1e300;

  ColourTable t;
  std::vector<double> log_post(models.size());
  for (std::size_t i = 0; i < kTableCells; ++i) {
    const Yuv c = table_cell_centre(i);
    const std::array<double, 3> x{static_cast<double>(c.y), static_cast<double>(c.u), static_cast<double>(c.v)};
    double best = log_background;
    std::size_t best_model = models.size();
    for (std::size_t m = 0; m < models.size(); ++m) {
      log_post[m] = models[m].log_prior + log_density(models[m].mixture, x);
      if (log_post[m] > best) {
        best = log_post[m];
        best_model = m;
      }
    }
    if (best_model == models.size()) continue;
    double norm = std::exp(log_background - best);
    for (double lp : log_post) norm += std::exp(lp - best);
    if (1.0 / norm >= options.min_posterior) t.cells_[i] = models[best_model].cls;
  }
  return t;
}

void ColourTable::classify(const YuyvView& frame, ClassImage& out) const {
  if (out.width() != frame.width() || out.height() != frame.height()) {
    throw std::invalid_argument("ColourTable::classify: the class image is " + std::to_string(out.width()) + " x " +
                                std::to_string(out.height()) + ", the frame " + std::to_string(frame.width()) + " x " +
                                std::to_string(frame.height()));
  }
  const ColourClass* cells = cells_.data();
  const int pairs = frame.width() / 2;
  for (int v = 0; v < frame.height(); ++v) {
    const std::uint8_t* p = frame.row(v);
    ColourClass* o = out.row(v);
    for (int k = 0; k < pairs; ++k, p += 4, o += 2) {
      const std::size_t uv = (static_cast<std::size_t>(p[1] >> 3) << 5) | static_cast<std::size_t>(p[3] >> 3);
      o[0] = cells[(static_cast<std::size_t>(p[0] >> 3) << 10) | uv];
      o[1] = cells[(static_cast<std::size_t>(p[2] >> 3) << 10) | uv];
    }
  }
}

void ColourTable::save(const std::filesystem::path& file) const {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) bad_file(file, "cannot be written");
  const std::size_t n = colour_class_count() - 1;
  out << kMagic << ' ' << kVersion << "\nclasses " << n;
  for (std::size_t c = 1; c <= n; ++c) out << ' ' << colour_class_name(static_cast<ColourClass>(c));
  out << "\ncells " << kTableCells << '\n';
  out.write(reinterpret_cast<const char*>(cells_.data()), static_cast<std::streamsize>(cells_.size()));
  out.close();
  if (!out) bad_file(file, "writing failed");
}

ColourTable ColourTable::load(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) bad_file(file, "cannot be read");
  std::string line;
  if (!std::getline(in, line)) bad_file(file, "empty; expected a colour table starting \"" + std::string(kMagic) + "\"");
  {
    std::istringstream s(line);
    std::string magic;
    int version = 0;
    s >> magic >> version;
    if (magic != kMagic) bad_file(file, "not a colour table: line 1 is \"" + line.substr(0, 60) + "\", expected \"" + kMagic + " 1\"");
    if (version != kVersion) {
      bad_file(file, "colour table version " + std::to_string(version) + ", this program reads version " +
                         std::to_string(kVersion));
    }
  }
  std::array<ColourClass, kMaxClasses> map{};
  std::size_t n = 0;
  if (!std::getline(in, line)) bad_file(file, "truncated after line 1; expected \"classes <n> <names>\"");
  {
    std::istringstream s(line);
    std::string word;
    s >> word >> n;
    if (word != "classes" || !s || n == 0 || n >= kMaxClasses) {
      bad_file(file, "line 2 is \"" + line.substr(0, 60) + "\", expected \"classes <n> <names>\" with n from 1 to " +
                         std::to_string(kMaxClasses - 1));
    }
    for (std::size_t c = 1; c <= n; ++c) {
      if (!(s >> word)) bad_file(file, "line 2 names " + std::to_string(c - 1) + " classes, not " + std::to_string(n));
      const auto cls = colour_class_named(word);
      if (!cls) bad_file(file, "line 2 names the colour \"" + word + "\", which is not a field colour");
      map[c] = *cls;
    }
  }
  if (!std::getline(in, line) || line != "cells " + std::to_string(kTableCells)) {
    bad_file(file, "line 3 is \"" + line.substr(0, 60) + "\", expected \"cells " + std::to_string(kTableCells) + "\"");
  }
  ColourTable t;
  in.read(reinterpret_cast<char*>(t.cells_.data()), static_cast<std::streamsize>(kTableCells));
  if (static_cast<std::size_t>(in.gcount()) != kTableCells) {
    bad_file(file, "truncated: " + std::to_string(in.gcount()) + " of " + std::to_string(kTableCells) + " cell bytes");
  }
  if (in.peek() != std::char_traits<char>::eof()) bad_file(file, "has bytes after its " + std::to_string(kTableCells) + " cells");
  for (std::size_t i = 0; i < kTableCells; ++i) {
    const ColourClass c = t.cells_[i];
    if (c > n) bad_file(file, "cell " + std::to_string(i) + " holds class " + std::to_string(c) + " of " + std::to_string(n));
    t.cells_[i] = map[c];
  }
  return t;
}

}  // namespace touchline::vision
