#pragma once
// `touchline vision train`: builds a colour lookup table from labelled pictures (one
// Gaussian mixture per class by EM, maximum a posteriori per table cell), reports its
// confusion on held-out pixels, and writes the table (docs/vision.md, ## Colour).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace touchline::apps {

struct VisionArgs {
  std::string images;
  std::string labels;
  std::string out;
  int components = 2;
  std::vector<std::string> class_components;  // class=N
  std::vector<std::string> priors;            // class=SCALE
  double min_posterior = 0.5;
  double background_prior = 0.05;
  double holdout = 0.2;
  std::uint64_t seed = 1;
};

struct VisionCommands {
  CLI::App* train = nullptr;
};

void add_vision_commands(CLI::App& app, VisionArgs& args, VisionCommands& commands);
bool vision_command_chosen(const VisionCommands& commands);
// Exit status: 0 the table is written, 1 training or writing failed, 2 a usage error or
// bad input (labels, pictures, class names).
int run_vision_command(const VisionArgs& args, const VisionCommands& commands);

}  // namespace touchline::apps
