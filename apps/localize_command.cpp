#include "localize_command.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <iostream>
#include <vector>

#include "exit_status.hpp"
#include "touchline/localization/avbsls_bpn.hpp"
#include "touchline/vision/ibdms.hpp"

namespace touchline::apps {

void add_localize_commands(CLI::App& app, LocalizeArgs& a, LocalizeCommands& c) {
  auto* localize = app.add_subcommand("localize", "Localization tools");
  localize->require_subcommand(1);
  c.train_bpn = localize->add_subcommand(
      "train-bpn", "AVBSLS improved IBDMS: train the near (F_H) and mid (F_V) BPNs on IBDMS calibration samples");
  c.train_bpn->add_option("--samples", a.samples, "CSV: header distance_cm,f_h,f_v, a line per distance (pixels)")
      ->required()
      ->check(CLI::ExistingFile);
  c.train_bpn->add_option("--frame", a.frame, "The frame's size WxH: F_H(max) x F_V(max)")->capture_default_str();
  c.train_bpn->add_option("--width-cm", a.width_cm, "The pole's width, D_SH (cm)")->capture_default_str();
  c.train_bpn->add_option("--height-cm", a.height_cm, "The pole's height, D_SV (cm)")->capture_default_str();
  c.train_bpn->add_option("--epochs", a.epochs, "Passes over the samples")->capture_default_str();
  c.train_bpn->add_option("--rate", a.rate, "Learning rate (the paper's 0.1)")->capture_default_str();
  c.train_bpn->add_option("--seed", a.seed, "Seed of the initial weights and the sample order")->capture_default_str();
  c.train_bpn->add_option("--out", a.out, "The weights file to write")->capture_default_str();
}

bool localize_command_chosen(const LocalizeCommands& c) { return c.train_bpn != nullptr && c.train_bpn->parsed(); }

int run_localize_command(const LocalizeArgs& a, const LocalizeCommands&) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(a.frame.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w <= 0 || h <= 0)
    return fail("--frame '" + a.frame + "': expected WxH, e.g. 320x240", kUsage);
  if (!(a.width_cm > 0.0) || !(a.height_cm > 0.0)) return fail("--width-cm and --height-cm must be positive", kUsage);
  if (a.epochs < 1 || !(a.rate > 0.0)) return fail("--epochs must be at least 1 and --rate positive", kUsage);
  vision::IbdmsSamples samples;
  try {
    samples = vision::read_ibdms_samples(a.samples);
  } catch (const std::exception& e) {
    return fail(e.what(), kFailure);
  }
  localization::AvbslsBpns bpns;
  struct Mode {
    const char* name;
    const std::vector<vision::IbdmsSample>* list;
    double frame, size;
    std::optional<localization::AvbslsBpn>* net;
  };
  const Mode modes[2] = {{"near (F_H)", &samples.horizontal, double(w), a.width_cm, &bpns.near},
                         {"mid (F_V)", &samples.vertical, double(h), a.height_cm, &bpns.mid}};
  for (const auto& m : modes) {
    if (m.list->size() < 3) {
      std::cout << m.name << ": " << m.list->size() << " sample(s), three are needed: skipped\n";
      continue;
    }
    try {
      const auto axis = vision::ibdms_axis_fit(*m.list, m.frame, m.size);
      std::vector<localization::BpnSample> train;
      double ibdms_sq = 0.0;
      for (const auto& s : *m.list) {
        const double first = axis.distance_cm(s.length_px, axis.d_op_cm);
        train.push_back({s.length_px, first, s.distance_cm});
        ibdms_sq += (first - s.distance_cm) * (first - s.distance_cm);
      }
      *m.net = localization::AvbslsBpn::train(train, a.epochs, a.rate, a.seed);
      std::printf("%s, %zu samples: IBDMS (least-squares fit) RMS %.3f cm, with the BPN %.3f cm (on the training "
                  "samples)\n",
                  m.name, train.size(), std::sqrt(ibdms_sq / static_cast<double>(train.size())), (*m.net)->rms_cm(train));
    } catch (const std::invalid_argument& e) {
      return fail(a.samples + ": " + m.name + ": " + e.what(), kFailure);
    }
  }
  if (!bpns.near && !bpns.mid) return fail(a.samples + ": no axis has three samples: nothing trained", kFailure);
  try {
    localization::save_avbsls_bpns(a.out, bpns,
                                   "Written by `touchline localize train-bpn` from " + a.samples + ", " +
                                       std::to_string(a.epochs) + " epochs at rate " + std::to_string(a.rate) + ".");
  } catch (const std::exception& e) {
    return fail(e.what(), kFailure);
  }
  std::cout << "wrote " << a.out << '\n';
  return kOk;
}

}  // namespace touchline::apps
