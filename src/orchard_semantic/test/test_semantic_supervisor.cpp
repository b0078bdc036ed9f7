// Semantic supervisor: hysteresis, the compatibility table, the row localiser and mission
// flags, the shipped config and its validation, and the map lookup.
#include <gtest/gtest.h>

#include <optional>

#include "orchard_common/data_file.hpp"
#include "orchard_semantic/semantic_supervisor.hpp"

namespace orchard_semantic {
namespace {

using orchard_common::DataFileError;
using orchard_map::Label;

const std::string kConfig = std::string(ORCHARD_CONFIG_DIR) + "/semantic_supervisor.yaml";

SemanticSupervisorConfig testConfig() {
  SemanticSupervisorConfig c;
  c.inconsistency_hold = 2.0;
  c.recovery_hold = 3.0;
  c.compatible[static_cast<std::size_t>(Label::kSparseTrees) - 1]
              [static_cast<std::size_t>(Label::kDenseTrees) - 1] = true;
  return c;
}

TEST(SemanticSupervisor, InconsistencyMustPersistBeforeItIsDeclared) {
  SemanticSupervisor s(testConfig(), nullptr);
  const double dt = 0.1;  // 10 Hz frames
  double t = 0.0;
  for (; t < 1.0 - 1e-9; t += dt) {
    const auto& o = s.update(t, Label::kDenseTrees, Label::kDenseTrees);
    EXPECT_TRUE(o.consistent);
    EXPECT_TRUE(o.row_localiser_allowed);
  }
  // A 1.5 s blip (shorter than the 2 s hold) of headland detected in dense trees: tolerated.
  const double blip = t;
  for (; t < blip + 1.5 - 1e-9; t += dt) {
    const auto& o = s.update(t, Label::kHeadland, Label::kDenseTrees);
    EXPECT_FALSE(o.compatible);
    EXPECT_TRUE(o.consistent) << t;
    EXPECT_DOUBLE_EQ(o.pending_since, blip);
    EXPECT_FALSE(o.row_localiser_allowed);  // the detected state is not a row state
  }
  EXPECT_TRUE(s.update(t, Label::kDenseTrees, Label::kDenseTrees).consistent);
  EXPECT_LT(s.output().pending_since, 0.0);
  t += dt;
  // A persistent one: declared exactly 2 s after its first frame.
  const double start = t;
  std::optional<double> declared;
  for (; t < start + 6.0; t += dt) {
    const auto& o = s.update(t, Label::kHeadland, Label::kDenseTrees);
    if (!o.consistent && !declared) declared = t;
    if (!o.consistent) EXPECT_FALSE(o.row_localiser_allowed);
  }
  ASSERT_TRUE(declared);
  EXPECT_NEAR(*declared - start, 2.0, dt + 1e-9);
  EXPECT_GE(*declared - start, 2.0 - 1e-9);
  // Recovery needs 3 s of compatible frames; a single incompatible frame restarts the count.
  const double back = t;
  std::optional<double> recovered;
  for (; t < back + 8.0; t += dt) {
    const bool glitch = std::abs(t - (back + 2.0)) < 0.5 * dt;
    const auto& o = s.update(t, glitch ? Label::kHeadland : Label::kDenseTrees, Label::kDenseTrees);
    if (o.consistent && !recovered) recovered = t;
    if (!o.consistent) EXPECT_FALSE(o.row_localiser_allowed);  // until the recovery
  }
  ASSERT_TRUE(recovered);
  EXPECT_NEAR(*recovered - (back + 2.0 + dt), 3.0, dt + 1e-9);
  EXPECT_TRUE(s.output().row_localiser_allowed);
  EXPECT_THROW(s.update(t - 1.0, Label::kDenseTrees, Label::kDenseTrees), std::invalid_argument);
}

TEST(SemanticSupervisor, CompatiblePairsAreNeverDeclaredInconsistent) {
  SemanticSupervisor s(testConfig(), nullptr);
  for (double t = 0.0; t < 10.0; t += 0.1) {
    const auto& o = s.update(t, Label::kSparseTrees, Label::kDenseTrees);
    EXPECT_TRUE(o.compatible);
    EXPECT_TRUE(o.consistent);
    EXPECT_TRUE(o.row_localiser_allowed);
  }
  // The table is directed: dense detected where the map says sparse is not listed here.
  for (double t = 10.0; t < 13.0; t += 0.1) s.update(t, Label::kDenseTrees, Label::kSparseTrees);
  EXPECT_FALSE(s.output().consistent);
  s.reset();
  EXPECT_TRUE(s.output().consistent);
}

TEST(SemanticSupervisor, ZeroHoldDeclaresOnTheFirstFrame) {
  SemanticSupervisorConfig c;
  c.inconsistency_hold = 0.0;
  c.recovery_hold = 0.0;
  SemanticSupervisor s(c, nullptr);
  EXPECT_FALSE(s.update(0.0, Label::kOpenField, Label::kHeadland).consistent);
  EXPECT_TRUE(s.update(0.1, Label::kHeadland, Label::kHeadland).consistent);
  c.recovery_hold = -1.0;
  EXPECT_THROW(SemanticSupervisor(c, nullptr), std::invalid_argument);
}

TEST(SemanticSupervisorConfig, ShippedFileEncodesTheChapterRules) {
  const auto c = SemanticSupervisorConfig::loadFile(kConfig);
  // SPEC section 5: dense trees detected as sparse trees is tolerated (spraying allowed) ...
  EXPECT_TRUE(c.isCompatible(Label::kSparseTrees, Label::kDenseTrees));
  // ... map says dense trees but the sensors say headland is not.
  EXPECT_FALSE(c.isCompatible(Label::kHeadland, Label::kDenseTrees));
  EXPECT_FALSE(c.isCompatible(Label::kOpenField, Label::kDenseTrees));
  for (int z = 1; z <= 5; ++z) {
    EXPECT_TRUE(c.isCompatible(static_cast<Label>(z), static_cast<Label>(z)));
  }
  EXPECT_TRUE(c.row_localiser_states[2]);   // dense
  EXPECT_FALSE(c.row_localiser_states[1]);  // headland
}

void expectConfigError(const std::string& text, const std::string& field, const std::string& value,
                       const std::string& reason_part) {
  try {
    SemanticSupervisorConfig::loadString(text, "sup.yaml");
    FAIL() << "no error for " << field;
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "sup.yaml");
    EXPECT_EQ(e.field(), field) << e.what();
    if (!value.empty()) EXPECT_EQ(e.value(), value) << e.what();
    EXPECT_NE(e.reason().find(reason_part), std::string::npos) << e.what();
  }
}

TEST(SemanticSupervisorConfig, ValidationErrorsNameFieldAndValue) {
  const std::string ok =
      "inconsistency_hold: 2.0\nrecovery_hold: 3.0\n"
      "compatible:\n  - {detected: sparse_trees, map: dense_trees}\n"
      "row_localiser_states: [dense_trees]\n";
  EXPECT_NO_THROW(SemanticSupervisorConfig::loadString(ok, "sup.yaml"));
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = ok;
    const auto i = s.find(from);
    EXPECT_NE(i, std::string::npos);
    return s.replace(i, from.size(), to);
  };
  expectConfigError(with("detected: sparse_trees", "detected: sparse"), "compatible[0].detected",
                    "'sparse'", "unknown semantic state");
  expectConfigError(with("map: dense_trees", "map: sparse_trees"), "compatible[0]", "",
                    "always compatible with itself");
  // A parameter that no longer does anything is refused, not ignored.
  expectConfigError(with("recovery_hold: 3.0", "recovery_hold: 3.0\nmission_fault_hold: 3.0"),
                    "mission_fault_hold", "", "unknown field");
  expectConfigError(with("recovery_hold: 3.0", "recovery_hold: -3.0"), "recovery_hold", "'-3.0'",
                    "must be in");
  expectConfigError(with("recovery_hold", "recover_hold"), "recover_hold", "", "unknown field");
  expectConfigError(with("[dense_trees]", "[dense_trees, dense_trees]"), "row_localiser_states[1]",
                    "'dense_trees'", "listed twice");
  expectConfigError(with("  - {detected: sparse_trees, map: dense_trees}\n",
                         "  - {detected: sparse_trees, map: dense_trees}\n"
                         "  - {detected: sparse_trees, map: dense_trees}\n"),
                    "compatible[1]", "", "duplicate pair");
  expectConfigError(with("inconsistency_hold: 2.0\n", ""), "inconsistency_hold", "",
                    "required field is missing");
}

TEST(SemanticSupervisor, UsesTheMapStateAtThePose) {
  const auto map = orchard_map::OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) +
                                                     "/maps/default_orchard.yaml");
  // Find a dense-trees and a headland point of the default map.
  std::optional<orchard_map::Point2> dense, headland;
  const auto& b = map.bounds();
  for (double x = b.min.x(); x <= b.max.x() && !(dense && headland); x += 0.5) {
    for (double y = b.min.y(); y <= b.max.y(); y += 0.5) {
      const orchard_map::Point2 p(x, y);
      const Label l = map.labelAt(p);
      if (l == Label::kDenseTrees && !dense) dense = p;
      if (l == Label::kHeadland && !headland) headland = p;
    }
  }
  ASSERT_TRUE(dense && headland);
  SemanticSupervisor s(SemanticSupervisorConfig::loadFile(kConfig), &map);
  EXPECT_EQ(s.update(0.0, Label::kDenseTrees, *dense).map_state, Label::kDenseTrees);
  EXPECT_TRUE(s.output().row_localiser_allowed);
  EXPECT_EQ(s.update(0.1, Label::kDenseTrees, *headland).map_state, Label::kHeadland);
  EXPECT_FALSE(s.output().compatible);
  EXPECT_FALSE(s.output().row_localiser_allowed);  // map state headland: no rows to follow
  SemanticSupervisor no_map(SemanticSupervisorConfig{}, nullptr);
  EXPECT_THROW(no_map.update(0.0, Label::kDenseTrees, *dense), std::invalid_argument);
}

}  // namespace
}  // namespace orchard_semantic
