// Trains the semantic model (quantisers + stochastic automaton) from labelled samples CSVs
// (trainer.hpp format, e.g. from semantic_dataset or extract_indicators). ROS-free.
//
// usage: train_semantic --samples CSV [--samples CSV ...] --out MODEL.yaml
//          [--features y_gp,y_fs,...] [--max-levels N] [--levels NAME=N,...]
//          [--estimator factorised|joint]
//          [--transition-alpha A] [--output-alpha A] [--speed-boundaries B,..|none]
//          [--yaw-rate-boundaries B,..|none] [--max-gap S] [--quiet]
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "orchard_semantic/automaton.hpp"
#include "orchard_semantic/dataset.hpp"
#include "orchard_semantic/trainer.hpp"

namespace os = orchard_semantic;

namespace {
void usage() {
  std::cerr
      << "usage: train_semantic --samples CSV [--samples CSV ...] --out MODEL.yaml\n"
         "         [--features y_gp,y_fs,...] [--max-levels N] [--levels NAME=N,...]\n"
         "         [--estimator factorised|joint]\n"
         "         [--transition-alpha A] [--output-alpha A] [--speed-boundaries B,...|none]\n"
         "         [--yaw-rate-boundaries B,...|none] [--max-gap S] [--quiet]\n";
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::vector<double> numbers(const std::string& s) {
  std::vector<double> out;
  if (s == "none") return out;  // a single level
  for (const auto& x : splitList(s)) out.push_back(std::stod(x));
  return out;
}

std::string basename(const std::string& p) {
  const auto k = p.find_last_of('/');
  return k == std::string::npos ? p : p.substr(k + 1);
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> samples;
  std::string out;
  std::vector<std::string> features;
  os::TrainerOptions o;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument("missing value");
      return argv[++i];
    };
    try {
      if (a == "--samples") {
        samples.push_back(next());
      } else if (a == "--out") {
        out = next();
      } else if (a == "--features") {
        features = splitList(next());
      } else if (a == "--max-levels") {
        o.quantiser.max_levels = std::stoi(next());
      } else if (a == "--levels") {
        for (const auto& item : splitList(next())) {
          const auto eq = item.find('=');
          if (eq == std::string::npos || eq == 0)
            throw std::invalid_argument("'" + item + "' is not NAME=LEVELS");
          o.feature_max_levels[item.substr(0, eq)] = std::stoi(item.substr(eq + 1));
        }
      } else if (a == "--estimator") {
        const std::string e = next();
        if (e == "factorised") {
          o.estimator = os::LEstimator::kFactorised;
        } else if (e == "joint") {
          o.estimator = os::LEstimator::kJoint;
        } else {
          throw std::invalid_argument("'" + e + "' is not factorised or joint");
        }
      } else if (a == "--transition-alpha") {
        o.transition_alpha = std::stod(next());
      } else if (a == "--output-alpha") {
        o.output_alpha = std::stod(next());
      } else if (a == "--speed-boundaries") {
        o.motion.speed_boundaries = numbers(next());
      } else if (a == "--yaw-rate-boundaries") {
        o.motion.yaw_rate_boundaries = numbers(next());
      } else if (a == "--max-gap") {
        o.max_gap = std::stod(next());
      } else if (a == "--quiet") {
        quiet = true;
      } else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        std::cerr << "train_semantic: unknown argument '" << a << "'\n";
        usage();
        return 2;
      }
    } catch (const std::exception& e) {
      std::cerr << "train_semantic: bad value for " << a << ": " << e.what() << "\n";
      return 2;
    }
  }
  if (samples.empty() || out.empty()) {
    usage();
    return 2;
  }
  try {
    os::SampleSet set = os::readSamplesCsvs(samples, 100.0 * o.max_gap);
    if (!features.empty()) set = os::selectFeatures(set, features);
    for (const auto& s : samples) o.source += (o.source.empty() ? "" : " ") + basename(s);
    const bool tty = ::isatty(STDERR_FILENO) != 0;
    std::string last_stage;
    auto progress = [&](const std::string& stage, double f) {
      if (quiet || (!tty && stage == last_stage)) return;
      last_stage = stage;
      const int pct = static_cast<int>(100.0 * f);
      if (tty) {
        std::fprintf(stderr, "\rtrain_semantic: [%-40s] %3d%% %-24s",
                     std::string(static_cast<std::size_t>(pct * 40 / 100), '#').c_str(), pct,
                     stage.c_str());
      } else {
        std::fprintf(stderr, "train_semantic: %3d%% %s\n", pct, stage.c_str());
      }
    };
    os::TrainingReport report;
    const os::SemanticModel model = os::train(set, o, progress, &report);
    if (!quiet && tty) std::fprintf(stderr, "\n");
    os::saveTrainedModel(model, out);
    // The quantiser design per feature.
    std::printf("train_semantic: %zu samples, %zu labelled, %zu transitions\n", set.samples.size(),
                report.labelled, report.transitions);
    const auto& names = os::stateNames();
    for (std::size_t i = 0; i < set.features.size(); ++i) {
      const os::QuantiserDesign& d = report.quantisers[i];
      std::printf("  %-10s %zu Bayes boundaries -> %zu levels, training error %.3f\n",
                  set.features[i].c_str(), d.bayes_boundaries.size(), d.levels.size(),
                  d.training_error);
      for (const auto& l : d.levels) {
        std::printf(
            "    [%10.4g, %10.4g)  best %-12s", l.lower, l.upper,
            l.best_class >= 0 ? names[static_cast<std::size_t>(l.best_class)].c_str() : "-");
        for (double m : l.mass) std::printf(" %7.0f", m);
        std::printf("\n");
      }
    }
    std::printf("train_semantic: %d output symbols (%zu seen), %d inputs, %zu entries of L -> %s\n",
                model.alphabet().size(), report.seen_symbols, model.motion().inputs(),
                model.automaton().entryCount(), out.c_str());
  } catch (const std::exception& e) {
    std::cerr << "train_semantic: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
