#pragma once
// The AVBSLS paper's improved IBDMS (sec. 3.6, 4.6, Fig. 15): a back-propagation network with
// two inputs (the length F_H or F_V, and the approximate distance D_K from IBDMS), one hidden
// layer of ten sigmoid neurons, one linear output, trained by gradient descent at a learning
// rate of 0.1 on calibration samples (known distances). One network per mode: near on F_H,
// mid on F_V.
//
// Inputs and output are normalised to [0, 1] by the training samples' ranges (step 1: to the
// activation function's range). Beyond the paper: the network's output is the correction to
// the IBDMS distance, not the distance itself; IBDMS is already close, and the network's
// limited precision then goes into the small part that is wrong.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

namespace touchline::localization {

struct BpnSample {
  double length_px = 0.0;  // F_H or F_V, calibrated to the frame's centre
  double first_cm = 0.0;   // D_K by IBDMS from that length
  double true_cm = 0.0;    // the known distance
};

class AvbslsBpn {
 public:
  static constexpr int kHidden = 10;

  // Throws std::invalid_argument for fewer than 3 samples, samples not finite, inputs
  // that do not vary, epochs < 1 or a rate not positive.
  static AvbslsBpn train(std::span<const BpnSample> samples, int epochs, double rate = 0.1, std::uint64_t seed = 1);

  // The refined D_K; does not allocate.
  double refine(double length_px, double first_cm) const;
  // d refine / d length, d refine / d first.
  std::array<double, 2> gradient(double length_px, double first_cm) const;

  // Root-mean-square error of refine() over samples, cm.
  double rms_cm(std::span<const BpnSample> samples) const;

  struct Weights {
    std::array<double, 2> in_lo{}, in_hi{};  // normalisation of (length, first)
    double out_lo = 0.0, out_hi = 0.0;       // of the correction true - first
    std::array<std::array<double, 3>, kHidden> hidden{};  // per neuron: length, first, bias
    std::array<double, kHidden + 1> output{};             // per neuron, then bias
  };
  explicit AvbslsBpn(const Weights& w) : w_(w) {}
  const Weights& weights() const { return w_; }

 private:
  double forward(double n0, double n1, std::array<double, kHidden>* h) const;
  Weights w_;
};

struct AvbslsBpns {
  std::optional<AvbslsBpn> near;  // on F_H
  std::optional<AvbslsBpn> mid;   // on F_V
};

// The weights file: [near] and/or [mid], each with in_lo, in_hi, out_range, hidden
// (ten arrays of three) and output (eleven numbers). Throws std::runtime_error
// "file:line: key: expected ..., found ..." (or the file when it cannot be written).
AvbslsBpns load_avbsls_bpns(const std::filesystem::path& path);
void save_avbsls_bpns(const std::filesystem::path& path, const AvbslsBpns& bpns, const std::string& comment);

}  // namespace touchline::localization
