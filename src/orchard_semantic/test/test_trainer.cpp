// Trainer on synthetic labelled tours, the baselines, and the CSV readers.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "orchard_semantic/trainer.hpp"

namespace orchard_semantic {
namespace {

// Synthetic tour at 4 Hz (the chapter's indicator rate): open field, then rows entered and
// left through end-of-row and headland segments. Indicator means per state overlap heavily
// (noise sd 0.25 against mean differences 0.1-0.3: perceptual aliasing) so a single frame is
// ambiguous; persistence and the transition structure disambiguate.
struct StateModel {
  double gp, fs, ls, o, speed, yaw;
};
const StateModel kStates[5] = {
    {0.9, 1.0, 0.1, 0.1, 2.0, 0.0},     // open_field
    {0.8, 0.7, 0.4, 0.2, 1.2, 0.35},    // headland: turning
    {0.3, 0.2, 0.9, 0.9, 1.5, 0.0},     // dense_trees
    {0.5, 0.4, 0.7, 0.55, 1.5, 0.0},    // sparse_trees
    {0.6, 0.55, 0.55, 0.4, 1.0, 0.05},  // end_of_row
};

SampleSet tour(unsigned seed, int rows, double t0 = 0.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.25), motion_noise(0.0, 0.05);
  std::uniform_real_distribution<double> dwell(0.7, 1.3);
  SampleSet s;
  s.features = {"y_gp", "y_fs", "y_ls", "y_o"};
  std::vector<std::pair<int, double>> plan{{1, 15.0}};
  for (int r = 0; r < rows; ++r) {
    plan.push_back({2, 8.0});
    plan.push_back({5, 3.0});
    plan.push_back({r % 3 == 2 ? 4 : 3, 40.0});
    plan.push_back({5, 3.0});
  }
  plan.push_back({2, 8.0});
  plan.push_back({1, 10.0});
  double t = t0;
  for (const auto& [z, duration] : plan) {
    const double d = duration * dwell(rng);
    const StateModel& m = kStates[z - 1];
    for (double u = 0.0; u < d; u += 0.25) {
      Sample x;
      x.t = t;
      x.label = z;
      x.features = {m.gp + noise(rng), m.fs + noise(rng), m.ls + noise(rng), m.o + noise(rng)};
      x.speed = m.speed + motion_noise(rng);
      x.yaw_rate = m.yaw + motion_noise(rng);
      s.samples.push_back(x);
      t += 0.25;
    }
  }
  return s;
}

SampleSet concat(const SampleSet& a, const SampleSet& b) {
  SampleSet s = a;
  s.samples.insert(s.samples.end(), b.samples.begin(), b.samples.end());
  return s;
}

TEST(Trainer, AutomatonBeatsThePerFrameBaselinesOnAliasedIndicators) {
  const SampleSet training = tour(1, 8), test = tour(2, 6);
  TrainingReport rep;
  TrainerOptions o;
  o.source = "synthetic tour seed 1";
  const SemanticModel m = train(training, o, {}, &rep);
  const double acc_automaton = accuracy(classifySequence(m, test), test);
  const double acc_frame = accuracy(FrameClassifier(m, training).classify(test), test);
  const double acc_kde = accuracy(KdeNaiveBayes(training).classify(test), test);
  RecordProperty("accuracy_automaton", std::to_string(acc_automaton));
  RecordProperty("accuracy_frame", std::to_string(acc_frame));
  RecordProperty("accuracy_kde_naive_bayes", std::to_string(acc_kde));
  std::cout << "accuracy automaton " << acc_automaton << ", per-frame quantised " << acc_frame
            << ", KDE naive Bayes " << acc_kde << ", symbols seen " << rep.seen_symbols << " of "
            << m.alphabet().size() << ", entries " << m.automaton().entryCount() << "\n";
  // Per-frame classifiers are limited by the overlap of the class densities (a Bayes error of
  // roughly 30 % here). The observer integrates >= 8 frames per segment (segments last >= 2 s
  // at 4 Hz) through the transition model; its errors are the few frames of lag at each of the
  // ~30 segment changes (~4 % of 1500 frames). So: >= 88 % and >= 10 points above both.
  EXPECT_GT(acc_automaton, 0.88);
  EXPECT_GT(acc_automaton, acc_frame + 0.10);
  EXPECT_GT(acc_automaton, acc_kde + 0.10);
  // Baselines are real classifiers, clearly better than the majority class (dense, ~55 %).
  EXPECT_GT(acc_frame, 0.58);
  EXPECT_GT(acc_kde, 0.62);
  // The alphabet stays small: at most 4 levels per feature, all designed from the data.
  EXPECT_LE(m.alphabet().size(), 4 * 4 * 4 * 4);
  EXPECT_GT(m.alphabet().size(), 1);
  EXPECT_EQ(rep.quantisers.size(), 4u);
  EXPECT_EQ(rep.labelled, training.samples.size());
  EXPECT_EQ(rep.transitions, training.samples.size() - 1);
  // The tractor never stands still in the tours (v = 0: |speed| < 0.2, no turn): that input
  // keeps each state's pooled dynamics (dwell ~40 s at 4 Hz: self-transition ~0.99), instead of
  // a uniform jump (0.2) that would destroy the belief at the first standstill.
  EXPECT_GT(m.automaton().transition(3, 0)[2], 0.95);
  EXPECT_EQ(m.provenance().at("source"), "synthetic tour seed 1");
  EXPECT_EQ(m.provenance().at("labelled"), std::to_string(training.samples.size()));

  // The joint estimator n(z, v, z', w) also works but generalises worse with this much data.
  o.estimator = LEstimator::kJoint;
  const SemanticModel joint = train(training, o);
  const double acc_joint = accuracy(classifySequence(joint, test), test);
  std::cout << "accuracy joint estimator " << acc_joint << "\n";
  EXPECT_GT(acc_joint, acc_frame);
}

TEST(Trainer, ModelFileRoundTripClassifiesTheSame) {
  const SampleSet training = tour(3, 3), test = tour(4, 2);
  const SemanticModel m = train(training, TrainerOptions{});
  const std::string path = ::testing::TempDir() + "orchard_semantic_trained.yaml";
  saveTrainedModel(m, path);
  {
    std::ifstream in(path);
    std::string first, second;
    std::getline(in, first);
    std::getline(in, second);
    EXPECT_EQ(first.rfind("# Trained by orchard_semantic::train", 0), 0u) << first;
    EXPECT_NE(second.find(std::to_string(training.samples.size()) + " labelled"), std::string::npos)
        << second;
  }
  const SemanticModel r = SemanticModel::loadFile(path);
  EXPECT_EQ(classifySequence(r, test), classifySequence(m, test));
  EXPECT_EQ(r.provenance(), m.provenance());
}

TEST(Trainer, ProgressSequenceBreaksAndBadInput) {
  // Two tours; the second restarts its clock: no transition is counted across the break.
  const SampleSet a = tour(5, 1), b = tour(6, 1);
  SampleSet both = concat(a, b);
  both.samples[3].label = 0;  // unlabelled samples are left out (and break two transitions)
  std::vector<std::pair<std::string, double>> progress;
  TrainingReport rep;
  train(
      both, TrainerOptions{},
      [&](const std::string& stage, double f) { progress.emplace_back(stage, f); }, &rep);
  EXPECT_EQ(rep.labelled, both.samples.size() - 1);
  EXPECT_EQ(rep.transitions, both.samples.size() - 1 - 1 - 2);
  ASSERT_GE(progress.size(), 6u);  // 4 quantisers, counts, behaviour relation, done
  EXPECT_EQ(progress.front().first, "quantiser y_gp");
  EXPECT_DOUBLE_EQ(progress.front().second, 0.0);
  EXPECT_EQ(progress.back().first, "done");
  EXPECT_DOUBLE_EQ(progress.back().second, 1.0);
  for (std::size_t i = 1; i < progress.size(); ++i) {
    EXPECT_GE(progress[i].second, progress[i - 1].second);
  }
  // A time gap longer than max_gap breaks too.
  SampleSet gap = a;
  for (std::size_t k = 100; k < gap.samples.size(); ++k) gap.samples[k].t += 5.0;
  train(gap, TrainerOptions{}, {}, &rep);
  EXPECT_EQ(rep.transitions, gap.samples.size() - 2);

  SampleSet none = a;
  for (auto& x : none.samples) x.label = 0;
  EXPECT_THROW(train(none, TrainerOptions{}), std::invalid_argument);
  SampleSet short_frame = a;
  short_frame.samples[7].features.pop_back();
  EXPECT_THROW(train(short_frame, TrainerOptions{}), std::invalid_argument);
  TrainerOptions bad;
  bad.output_alpha = 0.0;
  EXPECT_THROW(train(a, bad), std::invalid_argument);
}

TEST(Trainer, MissingIndicatorsAreUninformativeForTheObserver) {
  const SampleSet training = tour(7, 3);
  SampleSet test = tour(8, 2);
  const SemanticModel m = train(training, TrainerOptions{});
  // Stereo dropout: y_o missing for 2 s in the middle of a row; the state is kept by the
  // transition model (pure prediction) instead of being lost.
  const std::size_t k0 = 200;
  ASSERT_EQ(test.samples[k0].label, test.samples[k0 + 8].label);
  for (std::size_t k = k0; k < k0 + 8; ++k) test.samples[k].features[3] = std::nan("");
  const auto pred = classifySequence(m, test);
  for (std::size_t k = k0; k < k0 + 8; ++k) EXPECT_EQ(pred[k], test.samples[k].label) << k;
}

std::string writeFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

void expectCsvError(const std::string& text, const std::string& part, bool intervals = false) {
  const std::string path = writeFile("bad.csv", text);
  try {
    if (intervals) {
      readIntervalsCsv(path);
    } else {
      readSamplesCsv(path);
    }
    FAIL() << "no error for: " << text;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + part), std::string::npos) << e.what();
  }
}

TEST(Csv, SamplesReaderParsesLabelsAndMissingValues) {
  const std::string path = writeFile("samples.csv",
                                     "# recorded on the test bench\n"
                                     "t,label,y_gp,y_fs,speed,yaw_rate\n"
                                     "0.0,open_field,0.9,1.0,2.0,0.0\n"
                                     "\n"
                                     "0.25,3,0.3,nan,1.5,-0.1\n"
                                     "0.5,,0.4,0.2,1.5,0.0\n");
  const SampleSet s = readSamplesCsv(path);
  EXPECT_EQ(s.features, (std::vector<std::string>{"y_gp", "y_fs"}));
  ASSERT_EQ(s.samples.size(), 3u);
  EXPECT_EQ(s.samples[0].label, 1);
  EXPECT_EQ(s.samples[1].label, 3);
  EXPECT_TRUE(std::isnan(s.samples[1].features[1]));
  EXPECT_DOUBLE_EQ(s.samples[1].yaw_rate, -0.1);
  EXPECT_EQ(s.samples[2].label, 0);
  EXPECT_EQ(s.labelled(), 2u);
}

TEST(Csv, BadSampleLinesAreNamed) {
  const std::string h = "t,label,y_gp,speed,yaw_rate\n";
  expectCsvError(h + "0,open_field,0.5,1,0\n0.25,open_field,abc,1,0\n",
                 ":3: y_gp = 'abc': not a number");
  expectCsvError(h + "0,forest,0.5,1,0\n", ":2: label = 'forest': unknown semantic state");
  expectCsvError(h + "0,open_field,0.5,1\n", ":2: line = '4 columns': expected 5 columns");
  expectCsvError(h + "nan,open_field,0.5,1,0\n", ":2: t = 'nan': not a finite number");
  expectCsvError("time,label,y_gp,speed,yaw_rate\n", ":1: header column 1 = 'time': expected 't'");
  expectCsvError("t,label,y_gp,y_gp,speed,yaw_rate\n",
                 ":1: header column 4 = 'y_gp': empty or "
                 "duplicate feature name");
  expectCsvError("t,label,speed,yaw_rate\n", ":1: header");
  EXPECT_THROW(readSamplesCsv("/nonexistent/samples.csv"), std::runtime_error);
}

TEST(Csv, IntervalsLabelAnUnlabelledRun) {
  SampleSet run = tour(9, 1);
  // Intervals from the true labels (what a user writes while watching a bag).
  std::string text = "start,end,label\n";
  std::size_t first = 0;
  for (std::size_t k = 1; k <= run.samples.size(); ++k) {
    if (k == run.samples.size() || run.samples[k].label != run.samples[first].label) {
      const double end = k == run.samples.size() ? run.samples.back().t + 0.25 : run.samples[k].t;
      text += std::to_string(run.samples[first].t) + "," + std::to_string(end) + "," +
              stateNames()[static_cast<std::size_t>(run.samples[first].label - 1)] + "\n";
      first = k;
    }
  }
  const auto iv = readIntervalsCsv(writeFile("intervals.csv", text));
  ASSERT_EQ(iv.size(), 7u);  // open field, headland, end, row, end, headland, open field
  std::vector<int> truth;
  for (auto& x : run.samples) {
    truth.push_back(x.label);
    x.label = 0;
  }
  EXPECT_EQ(applyLabels(run, iv), run.samples.size());
  for (std::size_t k = 0; k < truth.size(); ++k) EXPECT_EQ(run.samples[k].label, truth[k]) << k;
  // Samples outside every interval become unlabelled.
  EXPECT_EQ(applyLabels(run, {{0.0, 1.0, 2}}), 4u);
  EXPECT_EQ(run.samples[4].label, 0);
  EXPECT_EQ(run.samples[0].label, 2);
}

TEST(Csv, BadIntervalLinesAreNamed) {
  const std::string h = "start,end,label\n";
  expectCsvError(h + "0,10,headland\n5,20,dense_trees\n",
                 ":3: start = '5': overlaps the interval of line 2", true);
  expectCsvError(h + "10,5,headland\n", ":2: end = '5': must be greater than start", true);
  expectCsvError(h + "0,5,\n", ":2: label = '': a label is required", true);
  expectCsvError(h + "0,5,9\n", ":2: label = '9': unknown semantic state", true);
  expectCsvError("begin,end,label\n", ":1: header column 1 = 'begin': expected 'start'", true);
}

TEST(Trainer, PerFeatureLevelCapsOverrideTheGlobalOne) {
  const SampleSet training = tour(3, 3);
  TrainerOptions o;
  o.quantiser.max_levels = 2;
  const SemanticModel two = train(training, o);
  for (const auto& f : two.features()) EXPECT_LE(f.quantiser.levels(), 2u) << f.name;
  // one feature may have more levels; the others keep the global cap
  const std::string first = training.features.front();
  o.feature_max_levels[first] = 1;
  const SemanticModel one = train(training, o);
  EXPECT_EQ(one.features().front().quantiser.levels(), 1u);
  EXPECT_EQ(one.provenance().at("max_levels_" + first), "1");
  // errors name the feature
  o.feature_max_levels = {{"y_nonexistent", 3}};
  try {
    train(training, o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("y_nonexistent"), std::string::npos) << e.what();
  }
  o.feature_max_levels = {{first, 0}};
  EXPECT_THROW(train(training, o), std::invalid_argument);
}

}  // namespace
}  // namespace orchard_semantic
