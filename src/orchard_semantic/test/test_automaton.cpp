// Stochastic automaton, observer recursion (SPEC eqs. 29-30) and the model file.
#include <gtest/gtest.h>

#include <fstream>

#include "orchard_common/data_file.hpp"
#include "orchard_semantic/automaton.hpp"

namespace orchard_semantic {
namespace {

using orchard_common::DataFileError;

// States 3..5 loop on themselves and emit w = 0 or 1 with probability 1/2 (one input v = 0).
void addIdleStates(std::vector<BehaviourEntry>& e, int w_count = 2) {
  for (int z = 3; z <= 5; ++z) {
    for (int w = 0; w < w_count; ++w) e.push_back({z, 0, z, w, 1.0 / w_count});
  }
}

Automaton twoStateExample() {
  std::vector<BehaviourEntry> e{
      {1, 0, 1, 0, 0.6}, {1, 0, 2, 0, 0.1}, {1, 0, 1, 1, 0.2}, {1, 0, 2, 1, 0.1},
      {2, 0, 2, 1, 0.5}, {2, 0, 1, 1, 0.1}, {2, 0, 2, 0, 0.3}, {2, 0, 1, 0, 0.1},
  };
  addIdleStates(e);
  return Automaton(1, 2, e, {0.5, 0.5, 0, 0, 0});
}

TEST(Observer, TwoStepRecursionMatchesTheHandComputation) {
  const Automaton a = twoStateExample();
  Observer obs(a);
  // Step 1, w = 0: P(1) ∝ 0.6*0.5 + 0.1*0.5 = 0.35, P(2) ∝ 0.1*0.5 + 0.3*0.5 = 0.2.
  EXPECT_EQ(obs.step(0, 0), StepStatus::kOk);
  EXPECT_NEAR(obs.predicted()[0], 0.35 / 0.55, 1e-12);
  EXPECT_NEAR(obs.predicted()[1], 0.20 / 0.55, 1e-12);
  EXPECT_DOUBLE_EQ(obs.predicted()[2], 0.0);
  // Filtered z_0: 0.5 (0.6 + 0.1) = 0.35 vs 0.5 (0.1 + 0.3) = 0.2.
  EXPECT_NEAR(obs.filtered()[0], 0.35 / 0.55, 1e-12);
  EXPECT_EQ(obs.mostProbable(), 1);
  // Step 2, w = 1, prior (7/11, 4/11): P(1) ∝ 0.2*7/11 + 0.1*4/11 = 1.8/11,
  // P(2) ∝ 0.1*7/11 + 0.5*4/11 = 2.7/11 -> (0.4, 0.6).
  EXPECT_EQ(obs.step(0, 1), StepStatus::kOk);
  EXPECT_NEAR(obs.predicted()[0], 0.4, 1e-12);
  EXPECT_NEAR(obs.predicted()[1], 0.6, 1e-12);
  // Filtered z_1: 7/11 (0.2 + 0.1) = 2.1/11 vs 4/11 (0.1 + 0.5) = 2.4/11.
  EXPECT_NEAR(obs.filtered()[0], 2.1 / 4.5, 1e-12);
  EXPECT_NEAR(obs.filtered()[1], 2.4 / 4.5, 1e-12);
  EXPECT_EQ(obs.mostProbable(), 2);
  EXPECT_EQ(obs.mostProbableFiltered(), 2);
  EXPECT_EQ(obs.possibleStates(), (std::vector<int>{1, 2}));
  EXPECT_EQ(obs.steps(), 2u);
  EXPECT_EQ(obs.inconsistentSteps(), 0u);
  EXPECT_THROW(obs.step(1, 0), std::invalid_argument);
  EXPECT_THROW(obs.step(0, 2), std::invalid_argument);
}

TEST(Observer, InconsistentInputIsDetectedAndRecoveredWithoutDividingByZero) {
  // State 1 only emits w = 0, state 2 only w = 1; states 3..5 only w = 0.
  std::vector<BehaviourEntry> e{
      {1, 0, 1, 0, 0.9}, {1, 0, 2, 0, 0.1}, {2, 0, 2, 1, 0.8}, {2, 0, 1, 1, 0.2}};
  addIdleStates(e, 1);
  const Automaton a(1, 2, e, {1, 0, 0, 0, 0});
  Observer obs(a);
  // Belief: certainly state 1; w = 1 is impossible from state 1 -> all-zero correction.
  EXPECT_EQ(obs.step(0, 1), StepStatus::kInconsistent);
  EXPECT_EQ(obs.inconsistentSteps(), 1u);
  // Restart from a uniform z_k: only z = 2 emits w = 1, so P(z_{k+1}) = (0.2, 0.8, 0, 0, 0).
  EXPECT_NEAR(obs.predicted()[0], 0.2, 1e-12);
  EXPECT_NEAR(obs.predicted()[1], 0.8, 1e-12);
  EXPECT_NEAR(obs.filtered()[1], 1.0, 1e-12);
  double sum = 0.0;
  for (double p : obs.predicted()) {
    EXPECT_TRUE(std::isfinite(p));
    sum += p;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // Consistent again afterwards.
  EXPECT_EQ(obs.step(0, 1), StepStatus::kOk);
  EXPECT_EQ(obs.lastStatus(), StepStatus::kOk);
  EXPECT_EQ(obs.mostProbable(), 2);
}

TEST(Observer, MissingOrUnknownOutputIsAPurePrediction) {
  // Two outputs declared, w = 1 never emitted for v = 0: uninformative like a missing w.
  std::vector<BehaviourEntry> e{{1, 0, 1, 0, 0.7}, {1, 0, 2, 0, 0.3}, {2, 0, 2, 0, 1.0}};
  addIdleStates(e, 1);
  const Automaton a(1, 2, e, {1, 0, 0, 0, 0});
  EXPECT_FALSE(a.produces(0, 1));
  Observer obs(a);
  EXPECT_EQ(obs.step(0, -1), StepStatus::kUninformative);
  EXPECT_NEAR(obs.predicted()[0], 0.7, 1e-12);  // T(1 | 1) = 0.7
  EXPECT_EQ(obs.step(0, 1), StepStatus::kUninformative);
  EXPECT_NEAR(obs.predicted()[0], 0.49, 1e-12);
  EXPECT_NEAR(obs.predicted()[1], 0.51, 1e-12);
  EXPECT_EQ(obs.uninformativeSteps(), 2u);
  EXPECT_EQ(obs.inconsistentSteps(), 0u);
}

TEST(Observer, FloorKeepsEveryStatePossible) {
  const Automaton a = twoStateExample();
  ObserverOptions o;
  o.floor = 0.05;
  o.possible_threshold = 1e-3;
  Observer obs(a, o);
  obs.step(0, 0);
  for (double p : obs.predicted()) EXPECT_GE(p, 0.05 / 5 - 1e-15);
  EXPECT_EQ(obs.possibleStates().size(), 5u);
  // (1 - eps) * 7/11 + eps / 5.
  EXPECT_NEAR(obs.predicted()[0], 0.95 * 0.35 / 0.55 + 0.01, 1e-12);
  obs.reset();
  EXPECT_DOUBLE_EQ(obs.predicted()[0], 0.5);
  EXPECT_THROW(Observer(a, ObserverOptions{1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(obs.reset({0, 0, 0, 0, 0}), std::invalid_argument);
}

TEST(Automaton, ValidationRejectsBadRelations) {
  std::vector<BehaviourEntry> e{{1, 0, 1, 0, 0.6}, {1, 0, 2, 0, 0.3}};  // sums to 0.9
  std::vector<BehaviourEntry> ok{{1, 0, 1, 0, 1.0}, {2, 0, 2, 0, 1.0}};
  addIdleStates(e, 1);
  addIdleStates(ok, 1);
  try {
    Automaton(1, 1, e, {1, 0, 0, 0, 0});
    FAIL() << "no error for a relation summing to 0.9";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("z = 1 (open_field), v = 0) is 0.9"), std::string::npos)
        << ex.what();
  }
  // Missing row for state 2.
  auto missing = e;
  missing[1].p = 0.4;
  EXPECT_THROW(Automaton(1, 1, missing, {1, 0, 0, 0, 0}), std::invalid_argument);
  auto bad = ok;
  bad.push_back({1, 0, 1, 0, 0.0});  // duplicate
  EXPECT_THROW(Automaton(1, 1, bad, {1, 0, 0, 0, 0}), std::invalid_argument);
  bad = ok;
  bad[0].w = 1;  // output out of range
  EXPECT_THROW(Automaton(1, 1, bad, {1, 0, 0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(Automaton(1, 1, ok, {0.5, 0, 0, 0, 0}), std::invalid_argument);  // P(z0)
  EXPECT_THROW(Automaton(1, 1, ok, {1, 0, 0, 0}), std::invalid_argument);
  const Automaton a(1, 1, ok, {1, 0, 0, 0, 0});
  EXPECT_EQ(a.entryCount(), 5u);
  EXPECT_DOUBLE_EQ(a.L(1, 0, 1, 0), 1.0);
  EXPECT_DOUBLE_EQ(a.L(2, 0, 1, 0), 0.0);
  EXPECT_DOUBLE_EQ(a.transition(2, 0)[1], 1.0);
}

// A small valid model file: one feature (2 levels), one input, self-loops.
std::string modelText() {
  std::string behaviour;
  for (int z = 1; z <= 5; ++z) {
    behaviour += "  - [" + std::to_string(z) + ", 0, " + std::to_string(z) + ", 0, 0.25]\n";
    behaviour += "  - [" + std::to_string(z) + ", 0, " + std::to_string(z) + ", 1, 0.75]\n";
  }
  return "format: orchard_semantic_model\n"
         "version: 1\n"
         "states: [open_field, headland, dense_trees, sparse_trees, end_of_row]\n"
         "provenance: {trainer: hand, samples: 0}\n"
         "features:\n"
         "  - {name: y_gp, boundaries: [0.5]}\n"
         "motion: {speed_boundaries: [], yaw_rate_boundaries: []}\n"
         "inputs: 1\n"
         "outputs: 2\n"
         "initial: [0.2, 0.2, 0.2, 0.2, 0.2]\n"
         "behaviour:\n" +
         behaviour;
}

void expectError(const std::string& text, const std::string& field, const std::string& value,
                 const std::string& reason_part) {
  try {
    SemanticModel::loadString(text, "bad_model.yaml");
    FAIL() << "no error, expected one for " << field;
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "bad_model.yaml");
    EXPECT_EQ(e.field(), field) << e.what();
    if (!value.empty()) EXPECT_EQ(e.value(), value) << e.what();
    EXPECT_NE(e.reason().find(reason_part), std::string::npos) << e.what();
    EXPECT_GT(e.line(), 0) << e.what();
  }
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  return s.replace(i, from.size(), to);
}

TEST(ModelFile, HandWrittenModelLoads) {
  const SemanticModel m = SemanticModel::loadString(modelText(), "model.yaml");
  EXPECT_EQ(m.featureNames(), (std::vector<std::string>{"y_gp"}));
  EXPECT_EQ(m.automaton().inputs(), 1);
  EXPECT_EQ(m.automaton().outputs(), 2);
  EXPECT_EQ(m.outputSymbol({0.7}), 1);
  EXPECT_EQ(m.outputSymbol({std::nan("")}), -1);
  EXPECT_EQ(m.inputSymbol(3.0, 1.0), 0);
  EXPECT_EQ(m.provenance().at("trainer"), "hand");
  EXPECT_EQ(m.featureIndices({"y_o", "y_gp"}), (std::vector<std::size_t>{1}));
  EXPECT_THROW(m.featureIndices({"y_o"}), std::invalid_argument);
}

TEST(ModelFile, ValidationErrorsNameFileFieldAndValue) {
  const std::string t = modelText();
  expectError(replaced(t, "[1, 0, 1, 1, 0.75]", "[1, 0, 1, 1, 1.75]"), "behaviour[1][4]", "'1.75'",
              "must be in [0, 1]");
  expectError(replaced(t, "[2, 0, 2, 1, 0.75]", "[2, 0, 2, 1, 0.7]"), "behaviour[2]", "",
              "sum over (z', w) of L(. | z = 2 (headland), v = 0) is 0.95");
  expectError(replaced(t, "dense_trees, sparse", "dense_tree, sparse"), "states[2]", "'dense_tree'",
              "unknown semantic state");
  expectError(replaced(t, "[3, 0, 3, 0, 0.25]", "[7, 0, 3, 0, 0.25]"), "behaviour[4][0]", "'7'",
              "must be in [1, 5]");
  expectError(replaced(t, "[3, 0, 3, 0, 0.25]", "[3, 0, 3, 2, 0.25]"), "behaviour[4][3]", "'2'",
              "must be in [0, 1]");
  expectError(replaced(t, "[3, 0, 3, 0, 0.25]", "[3, 0, 3, 1, 0.25]"), "behaviour[5]", "",
              "duplicate");
  expectError(replaced(t, "boundaries: [0.5]", "boundaries: [0.5, 0.2]"),
              "features[0].boundaries[1]", "'0.2'", "strictly increasing");
  expectError(replaced(t, "outputs: 2", "outputs: 3"), "outputs", "'3'", "product");
  expectError(replaced(t, "inputs: 1", "inputs: 4"), "inputs", "'4'", "motion levels");
  expectError(replaced(t, "initial: [0.2, 0.2,", "initial: [0.3, 0.2,"), "initial", "", "sum to 1");
  expectError(replaced(t, "behaviour:", "behavior:"), "behavior", "", "unknown field");
  expectError(replaced(t, "{name: y_gp,", "{name: y_gp, bounds: [1],"), "features[0].bounds", "",
              "unknown field");
  expectError(replaced(t, "format: orchard_semantic_model", "format: other"), "format", "'other'",
              "orchard_semantic_model");
  expectError(replaced(t, "speed_boundaries: []", "speed_boundaries: [-1]"),
              "motion.speed_boundaries[0]", "'-1'", "> 0");
  // Missing rows: every (z, v) must have entries.
  std::string no_row = t;
  no_row = replaced(no_row, "  - [5, 0, 5, 0, 0.25]\n", "");
  no_row = replaced(no_row, "  - [5, 0, 5, 1, 0.75]\n", "");
  expectError(no_row, "behaviour", "", "no entry");
  // A missing file is named too.
  try {
    SemanticModel::loadFile("/nonexistent/model.yaml");
    FAIL();
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/model.yaml");
  }
}

TEST(ModelFile, RoundTripThroughAFile) {
  std::vector<BehaviourEntry> e;
  // Two features (3 and 2 levels: N_w = 6), motion 2 x 2 = 4 inputs, irregular probabilities.
  for (int z = 1; z <= 5; ++z) {
    for (int v = 0; v < 4; ++v) {
      double total = 0.0;
      std::vector<BehaviourEntry> row;
      for (int zn = 1; zn <= 5; ++zn) {
        for (int w = 0; w < 6; ++w) {
          if ((z + zn + w + v) % 3 == 0) continue;  // sparse
          const double p = 1.0 / (1.0 + zn * 7 + w * 3 + v);
          row.push_back({z, v, zn, w, p});
          total += p;
        }
      }
      for (auto& r : row) r.p /= total;
      e.insert(e.end(), row.begin(), row.end());
    }
  }
  const Automaton a(4, 6, e, {0.1, 0.2, 0.3, 0.15, 0.25});
  MotionQuantiser mq;
  const SemanticModel m({{"y_gp", Quantiser({-1.0 / 3.0, 2.5})}, {"y_fs", Quantiser({1e-9})}}, mq,
                        a, {{"source", "unit \"test\""}, {"samples", "42"}});
  const std::string path = ::testing::TempDir() + "orchard_semantic_model_roundtrip.yaml";
  m.saveFile(path, {"written by test_automaton"});
  {
    std::ifstream in(path);
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first, "# written by test_automaton");
  }
  const SemanticModel r = SemanticModel::loadFile(path);
  EXPECT_EQ(r.featureNames(), m.featureNames());
  EXPECT_EQ(r.features()[0].quantiser.boundaries(), m.features()[0].quantiser.boundaries());
  EXPECT_EQ(r.features()[1].quantiser.boundaries(), m.features()[1].quantiser.boundaries());
  EXPECT_EQ(r.motion().speed_boundaries, mq.speed_boundaries);
  EXPECT_EQ(r.motion().yaw_rate_boundaries, mq.yaw_rate_boundaries);
  EXPECT_EQ(r.provenance(), m.provenance());
  const auto ea = a.entries(), eb = r.automaton().entries();
  ASSERT_EQ(ea.size(), eb.size());
  for (std::size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].z, eb[i].z);
    EXPECT_EQ(ea[i].v, eb[i].v);
    EXPECT_EQ(ea[i].z_next, eb[i].z_next);
    EXPECT_EQ(ea[i].w, eb[i].w);
    EXPECT_EQ(ea[i].p, eb[i].p);  // written as the shortest exact decimal
  }
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(r.automaton().initial()[i], a.initial()[i]);
  }
  EXPECT_THROW(m.saveFile("/nonexistent/dir/model.yaml"), std::runtime_error);
}

// The trainer's factorised L = T(z' | z, v) O(w | z) is written as version 2: T per (z, v) and
// O per symbol, 5 (N_v + N_w) numbers instead of 25 N_v N_w; it reads back to the same L.
TEST(ModelFile, AFactorisedAutomatonIsWrittenCompactlyAndReadsBackTheSame) {
  const int nv = 2, nw = 9;
  std::vector<std::vector<double>> T(5 * nv, std::vector<double>(5));
  std::vector<std::vector<double>> O(5, std::vector<double>(nw, 0.0));
  for (int z = 1; z <= 5; ++z) {
    for (int v = 0; v < nv; ++v) {
      double s = 0.0;
      for (int zn = 1; zn <= 5; ++zn) s += T[(z - 1) * nv + v][zn - 1] = 1.0 / (z + zn + 3 * v);
      for (double& t : T[(z - 1) * nv + v]) t /= s;
    }
    double s = 0.0;
    for (int w = 0; w < nw; ++w) {
      if ((w + z) % 4 == 0) continue;  // some symbols never seen in a state
      s += O[z - 1][w] = 1.0 / (1.0 + w * z);
    }
    for (double& o : O[z - 1]) o /= s;
  }
  std::vector<BehaviourEntry> e;
  for (int z = 1; z <= 5; ++z)
    for (int v = 0; v < nv; ++v)
      for (int w = 0; w < nw; ++w)
        for (int zn = 1; zn <= 5; ++zn) {
          const double l = T[(z - 1) * nv + v][zn - 1] * O[z - 1][w];
          if (l > 0.0) e.push_back({z, v, zn, w, l});
        }
  const Automaton a(nv, nw, e, {0.2, 0.2, 0.2, 0.2, 0.2});
  MotionQuantiser mq;
  mq.speed_boundaries = {};
  mq.yaw_rate_boundaries = {0.15};
  const SemanticModel m({{"y_gp", Quantiser({1.0, 2.0})}, {"y_fs", Quantiser({3.0, 4.0})}}, mq, a,
                        {});
  const std::string text = m.toYaml();
  EXPECT_NE(text.find("version: 2"), std::string::npos);
  EXPECT_EQ(text.find("behaviour:"), std::string::npos);
  const SemanticModel r = SemanticModel::loadString(text, "compact.yaml");
  ASSERT_EQ(r.automaton().entryCount(), a.entryCount());
  for (const auto& x : e) EXPECT_NEAR(r.automaton().L(x.z_next, x.w, x.z, x.v), x.p, 1e-15);
  // Its errors name the field too.
  expectError(replaced(text, "transition:\n  - [1, 0, [", "transition:\n  - [1, 0, [0.5, "),
              "transition[0][2]", "", "");
  const std::size_t o = text.find("output:\n  - [");
  ASSERT_NE(o, std::string::npos);
  const std::size_t c = text.find(", [", o);
  expectError(text.substr(0, c + 3) + "0.9, " + text.substr(c + 3), "output[0][1]", "", "");
  std::string sums = text;
  const std::size_t t0 = sums.find("transition:\n  - [1, 0, [") + 24;
  // the first decimal of T(1 | 1, 0) = 0.305: the row no longer sums to 1
  sums.replace(t0 + 2, 1, "9");
  expectError(sums, "transition[0]", "", "sums to");
}

}  // namespace
}  // namespace orchard_semantic
