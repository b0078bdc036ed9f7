// Evaluates a trained semantic model on held-out labelled samples, side by side with two
// per-frame baselines (trainer.hpp): the automaton's observer (classifySequence, with the
// nodelet's smoothing floor), the per-frame classifier on the same quantised features
// (FrameClassifier, counted on the model's training CSVs) and naive Bayes on the continuous
// features (KdeNaiveBayes, same training CSVs, the model's features). ROS-free.
//
// usage: evaluate_semantic --model MODEL.yaml --train CSV [--train CSV ...]
//          --samples CSV [--samples CSV ...] [--json OUT] [--observer-floor EPS] [--hold S]
//          [--predictions PREFIX]
// --predictions writes PREFIX<n>.csv per samples file n (0, 1, ...): t, true label, the three
// classifiers' states (names; empty = unlabelled / no estimate), to see where they err.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "orchard_semantic/automaton.hpp"
#include "orchard_semantic/dataset.hpp"
#include "orchard_semantic/trainer.hpp"

namespace os = orchard_semantic;

namespace {
void usage() {
  std::cerr << "usage: evaluate_semantic --model MODEL.yaml --train CSV [--train CSV ...]\n"
               "         --samples CSV [--samples CSV ...] [--json OUT] [--observer-floor EPS]\n"
               "         [--hold S] [--predictions PREFIX]\n";
}

std::string jnum(double x) {
  if (!std::isfinite(x)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

std::string json(const os::ClassifierScores& s) {
  std::string o = "{\"frames\": " + std::to_string(s.frames) +
                  ", \"accuracy\": " + jnum(s.accuracy()) + ", \"recall\": {";
  const auto r = s.recall();
  for (std::size_t z = 0; z < r.size(); ++z) {
    o += (z ? ", \"" : "\"") + os::stateNames()[z] + "\": " + jnum(r[z]);
  }
  o += "}, \"confusion\": [";
  for (std::size_t i = 0; i < s.confusion.size(); ++i) {
    o += i ? ", [" : "[";
    for (std::size_t j = 0; j < s.confusion[i].size(); ++j) {
      o += (j ? ", " : "") + std::to_string(s.confusion[i][j]);
    }
    o += "]";
  }
  std::size_t within1 = 0;
  for (double d : s.delays) within1 += d <= 1.0 ? 1 : 0;
  o += "], \"changes\": " + std::to_string(s.changes) +
       ", \"detected\": " + std::to_string(s.detected) +
       ", \"detected_within_1s\": " + std::to_string(within1) +
       ", \"delay_mean\": " + jnum(s.meanDelay()) + ", \"delay_max\": " + jnum(s.maxDelay()) + "}";
  return o;
}

void print(const char* name, const os::ClassifierScores& s) {
  std::printf(
      "%s: accuracy %.4f over %zu frames; changes %zu, detected %zu, delay mean %.2f s, "
      "max %.2f s\n",
      name, s.accuracy(), s.frames, s.changes, s.detected, s.meanDelay(), s.maxDelay());
  const auto r = s.recall();
  std::printf("  recall:");
  for (std::size_t z = 0; z < r.size(); ++z) {
    std::printf(" %s %.3f", os::stateNames()[z].c_str(), r[z]);
  }
  std::printf("\n  confusion (rows true, columns predicted, open_field..end_of_row):\n");
  for (const auto& row : s.confusion) {
    std::printf("   ");
    for (std::size_t c : row) std::printf(" %7zu", c);
    std::printf("\n");
  }
}
}  // namespace

int main(int argc, char** argv) {
  std::string model_file, json_out, predictions;
  std::vector<std::string> train, samples;
  os::ObserverOptions oo;
  oo.floor = 1e-6;  // the semantic nodelet's ~observer_floor default
  oo.possible_threshold = 1e-3;
  double hold = 0.5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument("missing value");
      return argv[++i];
    };
    try {
      if (a == "--model") {
        model_file = next();
      } else if (a == "--train") {
        train.push_back(next());
      } else if (a == "--samples") {
        samples.push_back(next());
      } else if (a == "--json") {
        json_out = next();
      } else if (a == "--observer-floor") {
        oo.floor = std::stod(next());
      } else if (a == "--predictions") {
        predictions = next();
      } else if (a == "--hold") {
        hold = std::stod(next());
      } else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        std::cerr << "evaluate_semantic: unknown argument '" << a << "'\n";
        usage();
        return 2;
      }
    } catch (const std::exception& e) {
      std::cerr << "evaluate_semantic: bad value for " << a << ": " << e.what() << "\n";
      return 2;
    }
  }
  if (model_file.empty() || train.empty() || samples.empty()) {
    usage();
    return 2;
  }
  try {
    const auto load0 = std::chrono::steady_clock::now();
    const os::SemanticModel model = os::SemanticModel::loadFile(model_file);
    const double load_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - load0).count();
    std::printf("model %s loaded and validated in %.3f s\n", model_file.c_str(), load_s);
    const std::vector<std::string> names = model.featureNames();
    const os::SampleSet training = os::selectFeatures(os::readSamplesCsvs(train), names);
    const os::FrameClassifier frame(model, training);
    const os::KdeNaiveBayes kde(training);
    os::ClassifierScores s_auto, s_frame, s_kde;
    for (std::size_t n = 0; n < samples.size(); ++n) {
      const std::string& path = samples[n];
      const os::SampleSet held = os::selectFeatures(os::readSamplesCsv(path), names);
      const std::vector<int> pa = os::classifySequence(model, held, oo);
      const std::vector<int> pf = frame.classify(held);
      const std::vector<int> pk = kde.classify(held);
      s_auto.add(os::scorePredictions(pa, held, hold));
      s_frame.add(os::scorePredictions(pf, held, hold));
      s_kde.add(os::scorePredictions(pk, held, hold));
      if (!predictions.empty()) {
        const std::string out = predictions + std::to_string(n) + ".csv";
        std::ofstream f(out);
        if (!f) throw std::runtime_error("cannot write " + out);
        auto name = [](int z) {
          return z >= 1 && z <= os::kNumStates ? os::stateNames()[static_cast<std::size_t>(z - 1)]
                                               : std::string();
        };
        f << "t,label,automaton,frame_classifier,kde_naive_bayes\n";
        for (std::size_t k = 0; k < held.samples.size(); ++k) {
          char t[32];
          std::snprintf(t, sizeof t, "%.4f", held.samples[k].t);
          f << t << ',' << name(held.samples[k].label) << ',' << name(pa[k]) << ',' << name(pf[k])
            << ',' << name(pk[k]) << '\n';
        }
        if (!f) throw std::runtime_error("error writing " + out);
      }
      std::fprintf(stderr, "evaluate_semantic: %s done\n", path.c_str());
    }
    print("automaton", s_auto);
    print("frame classifier (quantised)", s_frame);
    print("KDE naive Bayes (continuous)", s_kde);
    if (!json_out.empty()) {
      std::ofstream j(json_out);
      if (!j) throw std::runtime_error("cannot write " + json_out);
      j << "{\"automaton\": " << json(s_auto) << ",\n \"frame_classifier\": " << json(s_frame)
        << ",\n \"kde_naive_bayes\": " << json(s_kde) << ",\n \"hold\": " << jnum(hold)
        << ", \"model\": \"" << model_file << "\", \"model_load_s\": " << jnum(load_s) << "}\n";
      if (!j) throw std::runtime_error("error writing " + json_out);
    }
  } catch (const std::exception& e) {
    std::cerr << "evaluate_semantic: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
