#include "vision_command.hpp"

#include "exit_status.hpp"

#include <iostream>
#include <optional>
#include <stdexcept>

#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/colour_training.hpp"

namespace touchline::apps {

namespace {

// "orange=0.2" into the class and the number; nullopt (and a message) when malformed.
std::optional<std::pair<vision::ColourClass, double>> class_value(const std::string& text, const char* option,
                                                                  std::string& error) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) {
    error = std::string(option) + " " + text + ": expected <class>=<number>, e.g. orange=0.2";
    return std::nullopt;
  }
  const std::string name = text.substr(0, eq);
  const auto cls = vision::colour_class_named(name);
  if (!cls) {
    error = std::string(option) + " " + text + ": \"" + name + "\" is not a field colour";
    return std::nullopt;
  }
  try {
    std::size_t used = 0;
    const double v = std::stod(text.substr(eq + 1), &used);
    if (used != text.size() - eq - 1 || !(v > 0.0)) throw std::invalid_argument("");
    return std::pair{*cls, v};
  } catch (const std::exception&) {
    error = std::string(option) + " " + text + ": expected a number above 0 after '='";
    return std::nullopt;
  }
}
}  // namespace

void add_vision_commands(CLI::App& app, VisionArgs& a, VisionCommands& c) {
  auto* vision = app.add_subcommand("vision", "Colour tables for the vision pipeline");
  vision->require_subcommand(1);
  c.train = vision->add_subcommand(
      "train", "Build a colour lookup table from labelled pictures (EM per class) and report its held-out confusion");
  c.train->add_option("--images", a.images, "Folder of the pictures (binary PPM or PGM) the labels name")
      ->required()
      ->check(CLI::ExistingDirectory);
  c.train->add_option("--labels", a.labels, "Labels file (TOML): per [[image]], [[image.region]]s of class and rect")
      ->required()
      ->check(CLI::ExistingFile);
  c.train->add_option("--out", a.out, "The table file to write (.lut)")->required();
  c.train->add_option("--components", a.components, "Gaussians per class")->capture_default_str()->check(CLI::Range(1, 8));
  c.train->add_option("--class-components", a.class_components, "Gaussians of one class, <class>=N (repeatable)");
  c.train->add_option("--prior", a.priors,
                      "Scale a class's prior, <class>=FACTOR (repeatable; below 1 cuts its false positives)");
  c.train->add_option("--min-posterior", a.min_posterior, "A cell whose best posterior is below this stays unknown")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  c.train->add_option("--background-prior", a.background_prior,
                      "Prior of 'none of them' (uniform over the colours): how far classes reach")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.99));
  c.train->add_option("--holdout", a.holdout, "Share of the labelled pixels held out to measure the confusion")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.9));
  c.train->add_option("--seed", a.seed, "Seed of the held-out split and of EM's start")->capture_default_str();
}

bool vision_command_chosen(const VisionCommands& c) { return c.train && *c.train; }

int run_vision_command(const VisionArgs& a, const VisionCommands&) {
  vision::TrainOptions options;
  options.components = a.components;
  options.min_posterior = a.min_posterior;
  options.background_prior = a.background_prior;
  options.seed = a.seed;
  std::string error;
  for (const auto& text : a.class_components) {
    const auto cv = class_value(text, "--class-components", error);
    if (!cv) return fail(error, kUsage);
    if (cv->second != static_cast<int>(cv->second) || cv->second > 8) {
      return fail("--class-components " + text + ": expected a whole number from 1 to 8", kUsage);
    }
    options.class_components[cv->first] = static_cast<int>(cv->second);
  }
  for (const auto& text : a.priors) {
    const auto cv = class_value(text, "--prior", error);
    if (!cv) return fail(error, kUsage);
    options.prior_scale[cv->first] = cv->second;
  }

  vision::TrainingSet set;
  try {
    set = vision::load_training_set(a.images, a.labels);
  } catch (const std::runtime_error& e) {
    return fail(e.what(), kUsage);
  }
  const auto split = vision::split_held_out(set.pixels, a.holdout, a.seed);
  std::cout << "labelled " << set.pixels.size() << " pixels in " << set.regions << " regions of " << set.images
            << " pictures; training on " << split.train.size() << ", holding out " << split.held_out.size() << '\n';
  vision::ColourTable table;
  try {
    table = vision::ColourTable::train(split.train, options);
  } catch (const std::invalid_argument& e) {
    return fail(std::string("training failed: ") + e.what(), kFailure);
  }
  std::size_t known = 0;
  for (auto c : table.cells()) known += c != vision::kUnknown;
  std::cout << "table: " << known << " of " << vision::kTableCells << " cells name a class\n";
  if (!split.held_out.empty()) {
    std::cout << "held-out confusion:\n" << vision::format_confusion(vision::confusion(table, split.held_out));
  }
  try {
    table.save(a.out);
  } catch (const std::runtime_error& e) {
    return fail(e.what(), kFailure);
  }
  std::cout << "wrote " << a.out << '\n';
  return kOk;
}

}  // namespace touchline::apps
