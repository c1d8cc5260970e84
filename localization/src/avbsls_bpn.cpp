#include "touchline/localization/avbsls_bpn.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include <toml++/toml.h>

namespace touchline::localization {

namespace {
double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double normalise(double v, double lo, double hi) { return (v - lo) / (hi - lo); }
}  // namespace

double AvbslsBpn::forward(double n0, double n1, std::array<double, kHidden>* h) const {
  double out = w_.output[kHidden];
  for (int j = 0; j < kHidden; ++j) {
    const auto& w = w_.hidden[static_cast<std::size_t>(j)];
    const double y = sigmoid(w[0] * n0 + w[1] * n1 + w[2]);  // the hidden layer's y (step 3)
    if (h != nullptr) (*h)[static_cast<std::size_t>(j)] = y;
    out += w_.output[static_cast<std::size_t>(j)] * y;  // y_k, linear output
  }
  return out;
}

double AvbslsBpn::refine(double length_px, double first_cm) const {
  const double n0 = normalise(length_px, w_.in_lo[0], w_.in_hi[0]);
  const double n1 = normalise(first_cm, w_.in_lo[1], w_.in_hi[1]);
  return first_cm + w_.out_lo + forward(n0, n1, nullptr) * (w_.out_hi - w_.out_lo);
}

std::array<double, 2> AvbslsBpn::gradient(double length_px, double first_cm) const {
  const double n0 = normalise(length_px, w_.in_lo[0], w_.in_hi[0]);
  const double n1 = normalise(first_cm, w_.in_lo[1], w_.in_hi[1]);
  std::array<double, kHidden> h{};
  forward(n0, n1, &h);
  double d0 = 0.0, d1 = 0.0;
  for (std::size_t j = 0; j < kHidden; ++j) {
    const double s = w_.output[j] * h[j] * (1.0 - h[j]);
    d0 += s * w_.hidden[j][0];
    d1 += s * w_.hidden[j][1];
  }
  const double scale = w_.out_hi - w_.out_lo;
  return {d0 * scale / (w_.in_hi[0] - w_.in_lo[0]), 1.0 + d1 * scale / (w_.in_hi[1] - w_.in_lo[1])};
}

double AvbslsBpn::rms_cm(std::span<const BpnSample> samples) const {
  double sum = 0.0;
  for (const auto& s : samples) sum += std::pow(refine(s.length_px, s.first_cm) - s.true_cm, 2);
  return samples.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(samples.size()));
}

AvbslsBpn AvbslsBpn::train(std::span<const BpnSample> samples, int epochs, double rate, std::uint64_t seed) {
  if (samples.size() < 3) throw std::invalid_argument("BPN: expected at least 3 samples, found " + std::to_string(samples.size()));
  if (epochs < 1 || !(rate > 0.0))
    throw std::invalid_argument("BPN: expected epochs >= 1 and a positive learning rate, found " + std::to_string(epochs) +
                                " and " + std::to_string(rate));
  Weights w;
  w.in_lo = {samples[0].length_px, samples[0].first_cm};
  w.in_hi = w.in_lo;
  w.out_lo = w.out_hi = samples[0].true_cm - samples[0].first_cm;
  for (const auto& s : samples) {
    if (!std::isfinite(s.length_px) || !std::isfinite(s.first_cm) || !std::isfinite(s.true_cm))
      throw std::invalid_argument("BPN: a sample is not finite");
    w.in_lo = {std::min(w.in_lo[0], s.length_px), std::min(w.in_lo[1], s.first_cm)};
    w.in_hi = {std::max(w.in_hi[0], s.length_px), std::max(w.in_hi[1], s.first_cm)};
    w.out_lo = std::min(w.out_lo, s.true_cm - s.first_cm);
    w.out_hi = std::max(w.out_hi, s.true_cm - s.first_cm);
  }
  if (!(w.in_hi[0] > w.in_lo[0]) || !(w.in_hi[1] > w.in_lo[1]))
    throw std::invalid_argument("BPN: the samples' lengths and distances must vary");
  if (!(w.out_hi > w.out_lo)) w.out_hi = w.out_lo + 1.0;  // IBDMS exact on every sample: nothing to learn
  // Step 2: small random weights.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> init(-0.5, 0.5);
  for (auto& n : w.hidden)
    for (auto& v : n) v = init(rng);
  for (auto& v : w.output) v = init(rng);

  AvbslsBpn net(w);
  std::vector<std::size_t> order(samples.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::array<double, kHidden> h{};
  // Steps 3-6: forward, the output's error, back-propagation, the weights updated per
  // sample at the learning rate; step 7: repeat for `epochs` passes, in a shuffled order.
  for (int e = 0; e < epochs; ++e) {
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t i : order) {
      const auto& s = samples[i];
      const double n0 = normalise(s.length_px, w.in_lo[0], w.in_hi[0]);
      const double n1 = normalise(s.first_cm, w.in_lo[1], w.in_hi[1]);
      const double target = normalise(s.true_cm - s.first_cm, w.out_lo, w.out_hi);
      const double err = net.forward(n0, n1, &h) - target;  // delta of the linear output
      auto& nw = net.w_;
      for (std::size_t j = 0; j < kHidden; ++j) {
        const double delta = err * nw.output[j] * h[j] * (1.0 - h[j]);
        nw.output[j] -= rate * err * h[j];
        nw.hidden[j][0] -= rate * delta * n0;
        nw.hidden[j][1] -= rate * delta * n1;
        nw.hidden[j][2] -= rate * delta;
      }
      nw.output[kHidden] -= rate * err;
    }
  }
  return net;
}

// --- the weights file -----------------------------------------------------------------

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const toml::node* at, const std::string& what) {
  throw std::runtime_error(path.string() + ":" + std::to_string(at != nullptr ? at->source().begin.line : 0) + ": " + what);
}

std::string found(const toml::node* n) {
  if (n == nullptr) return "nothing";
  if (const auto a = n->as_array()) return "an array of " + std::to_string(a->size());
  if (n->is_string()) return "a string";
  if (n->is_table()) return "a table";
  if (const auto v = n->value<double>()) return std::to_string(*v);
  return "another type";
}

template <std::size_t N>
std::array<double, N> numbers(const std::filesystem::path& path, const toml::table& t, const toml::node* n,
                              const std::string& key) {
  const toml::array* a = n != nullptr ? n->as_array() : nullptr;
  if (a == nullptr || a->size() != N)
    fail(path, n != nullptr ? n : &t, key + ": expected an array of " + std::to_string(N) + " numbers, found " + found(n));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    const auto v = a->get(i)->value<double>();
    if (!v || !std::isfinite(*v))
      fail(path, a->get(i), key + "[" + std::to_string(i) + "]: expected a finite number, found " + found(a->get(i)));
    out[i] = *v;
  }
  return out;
}

AvbslsBpn read_net(const std::filesystem::path& path, const toml::table& t, const std::string& name) {
  AvbslsBpn::Weights w;
  w.in_lo = numbers<2>(path, t, t.get("in_lo"), name + ".in_lo");
  w.in_hi = numbers<2>(path, t, t.get("in_hi"), name + ".in_hi");
  const auto out = numbers<2>(path, t, t.get("out_range"), name + ".out_range");
  w.out_lo = out[0];
  w.out_hi = out[1];
  if (!(w.in_hi[0] > w.in_lo[0] && w.in_hi[1] > w.in_lo[1] && w.out_hi > w.out_lo))
    fail(path, t.get("in_hi"), name + ": expected in_hi > in_lo and out_range increasing, found them not");
  const toml::node* hn = t.get("hidden");
  const toml::array* ha = hn != nullptr ? hn->as_array() : nullptr;
  if (ha == nullptr || ha->size() != AvbslsBpn::kHidden)
    fail(path, hn != nullptr ? hn : &t, name + ".hidden: expected 10 arrays of 3 weights (one per hidden neuron), found " + found(hn));
  for (std::size_t j = 0; j < AvbslsBpn::kHidden; ++j)
    w.hidden[j] = numbers<3>(path, t, ha->get(j), name + ".hidden[" + std::to_string(j) + "]");
  w.output = numbers<AvbslsBpn::kHidden + 1>(path, t, t.get("output"), name + ".output");
  return AvbslsBpn(w);
}

}  // namespace

AvbslsBpns load_avbsls_bpns(const std::filesystem::path& path) {
  toml::table root;
  try {
    root = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(path.string() + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " +
                             std::string(e.description()));
  }
  AvbslsBpns out;
  for (const char* name : {"near", "mid"}) {
    const toml::node* n = root.get(name);
    if (n == nullptr) continue;
    const toml::table* t = n->as_table();
    if (t == nullptr) fail(path, n, std::string("[") + name + "]: expected a table, found " + found(n));
    (std::string(name) == "near" ? out.near : out.mid) = read_net(path, *t, name);
  }
  if (!out.near && !out.mid) fail(path, &root, "expected a [near] or a [mid] network, found neither");
  return out;
}

void save_avbsls_bpns(const std::filesystem::path& path, const AvbslsBpns& bpns, const std::string& comment) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path.string() + ": cannot write");
  f << "# AVBSLS BPN weights (sec. 3.6, 4.6): 2 inputs, 10 sigmoid hidden neurons, a linear output.\n";
  if (!comment.empty()) f << "# " << comment << '\n';
  char buf[64];
  const auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  for (const auto& [name, net] : {std::pair{"near", &bpns.near}, std::pair{"mid", &bpns.mid}}) {
    if (!*net) continue;
    const auto& w = (*net)->weights();
    f << "\n[" << name << "]\n";
    f << "in_lo = [" << num(w.in_lo[0]) << ", " << num(w.in_lo[1]) << "]\n";
    f << "in_hi = [" << num(w.in_hi[0]) << ", " << num(w.in_hi[1]) << "]\n";
    f << "out_range = [" << num(w.out_lo) << ", " << num(w.out_hi) << "]\n";
    f << "hidden = [\n";
    for (const auto& n : w.hidden) f << "  [" << num(n[0]) << ", " << num(n[1]) << ", " << num(n[2]) << "],\n";
    f << "]\noutput = [";
    for (std::size_t i = 0; i < w.output.size(); ++i) f << (i ? ", " : "") << num(w.output[i]);
    f << "]\n";
  }
  if (!f) throw std::runtime_error(path.string() + ": cannot write");
}

}  // namespace touchline::localization
