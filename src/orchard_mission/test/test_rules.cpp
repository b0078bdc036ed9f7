// Rule tables: shipped file valid and covering, validation errors, the SPEC.md examples.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_mission/rules.hpp"

namespace om = orchard_mission;
using orchard_common::DataFileError;
using orchard_map::Label;

namespace {

const std::string kRulesFile = std::string(ORCHARD_CONFIG_DIR) + "/mission_rules.yaml";

std::string shippedText() {
  std::ifstream f(kRulesFile);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

const om::Rules& rules() {
  static const om::Rules r = om::Rules::loadFile(kRulesFile);
  return r;
}

// Treatment and max speed of the default tractor (TractorSpec).
constexpr double kTreat = 1.5, kMax = 3.0;

om::Action act(om::TaskState t, Label map, Label seen, bool consistent,
               const std::string& mode = "full") {
  return rules().evaluate(t, map, seen, consistent, mode, kTreat, kMax);
}

std::string replaced(const std::string& from, const std::string& to) {
  std::string s = shippedText();
  const auto i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  if (i != std::string::npos) s.replace(i, from.size(), to);
  return s;
}

void expectError(const std::string& yaml, const std::string& field_part,
                 const std::string& what_part) {
  try {
    om::Rules::loadString(yaml, "bad_rules.yaml");
    FAIL() << "no error, expected " << field_part;
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "bad_rules.yaml");
    EXPECT_NE(e.field().find(field_part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what_part), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Rules, ShippedFileCoversEveryCombinationAndTheLocalisationModes) {
  // Every (semantic, task) cell is defined (load validates; here: sane values).
  for (int s = 1; s <= orchard_map::kNumLabels; ++s) {
    for (int t = 0; t < om::kNumTaskStates; ++t) {
      const auto& c = rules().cell(static_cast<Label>(s), static_cast<om::TaskState>(t));
      EXPECT_GE(c.max_speed.resolve(kTreat, kMax), 0.0);
    }
  }
  // The localisation supervisor's mode names (its shipped file) are all covered.
  const auto loc = orchard_common::DataNode::loadFile(
      std::string(ORCHARD_REPO_DIR) +
      "/src/orchard_localisation/config/localisation_supervisor.yaml");
  std::vector<std::string> names;
  for (std::size_t i = 0; i < loc["modes"].size(); ++i) {
    names.push_back(loc["modes"].at(i)["name"].asString());
  }
  EXPECT_EQ(names.size(), 6u);
  EXPECT_NO_THROW(rules().requireModes(names));
  EXPECT_THROW(rules().requireModes({"full", "warp_drive"}), std::invalid_argument);
}

TEST(Rules, ValidationErrors) {
  // A combination left out.
  expectError(replaced("task: [paused, finished]", "task: [paused]"), "table",
              "finished is not covered");
  // A combination given twice.
  expectError(replaced("task: [paused, finished]", "task: [paused, finished, turning]"), "table[8]",
              "already given");
  expectError(replaced("semantic: sparse_trees, task: driving_lane",
                       "semantic: sparse_tree, task: driving_lane"),
              "semantic", "unknown semantic state `sparse_tree`");
  expectError(replaced("task: [paused, finished]", "task: [paused, done]"), "task",
              "unknown task state `done`");
  expectError(replaced("obstacle: halt, tools: true, reduced_rpm: true}\n  - {semantic: dense",
                       "obstacle: swerve, tools: true, reduced_rpm: true}\n  - {semantic: dense"),
              "obstacle", "none, avoid or halt");
  expectError(replaced("max_speed: 2.5", "max_speed: fast"), "max_speed", "fast");
  expectError(replaced("stop: true}", "stop: false}"), "localisation_modes.lost", "stop: true");
  expectError(replaced("lost:           {", "lozt:           {"), "localisation_modes", "lost");
  expectError(replaced("semantic_supervisor:\n", "semantic_supervisor:\n  compatible: []\n"),
              "semantic_supervisor.compatible", "semantic supervisor's alone");
  expectError(replaced("semantic_supervisor:\n", "semantic_supervisor:\n  compatible_: []\n"),
              "semantic_supervisor.compatible_", "unknown field");
  expectError(replaced("inconsistent: {max_speed: treatment, tools: false",
                       "inconsistent: {max_speed: treatment, tools: true"),
              "inconsistent.tools", "must be false");
  expectError(replaced("\ntable:\n", "\ntabel:\n"), "tabel", "");
}

TEST(Rules, SpecExamples) {
  using om::ObstacleBehaviour;
  using om::TaskState;
  // Dense trees detected as sparse trees: the semantic supervisor's table tolerates it, so it
  // declares consistency; spraying still allowed, the map's row applies.
  auto a = act(TaskState::kDrivingLane, Label::kDenseTrees, Label::kSparseTrees, true);
  EXPECT_TRUE(a.tools_allowed);
  EXPECT_TRUE(a.semantic_consistent);
  EXPECT_EQ(a.semantic, Label::kDenseTrees);
  // While the supervisor still declares an inconsistency (its recovery hold), a frame whose
  // detection equals the map changes nothing: no tools until the verdict changes.
  a = act(TaskState::kDrivingLane, Label::kDenseTrees, Label::kDenseTrees, false);
  EXPECT_FALSE(a.tools_allowed);
  EXPECT_FALSE(a.semantic_consistent);
  // Map says dense trees but sensors say headland: spraying NOT allowed, and the stricter
  // dense-trees behaviour (halt, treatment speed) stays.
  a = act(TaskState::kDrivingLane, Label::kDenseTrees, Label::kHeadland, false);
  EXPECT_FALSE(a.tools_allowed);
  EXPECT_FALSE(a.semantic_consistent);
  EXPECT_EQ(a.obstacle, ObstacleBehaviour::kHalt);
  EXPECT_LE(a.max_speed, kTreat);
  // Spraying in open field or headland is prevented.
  EXPECT_FALSE(
      act(TaskState::kDrivingLane, Label::kHeadland, Label::kHeadland, true).tools_allowed);
  EXPECT_FALSE(act(TaskState::kTurning, Label::kOpenField, Label::kOpenField, true).tools_allowed);
  // Headland: avoidance allowed, higher speed (than in dense trees).
  const auto head = act(TaskState::kTurning, Label::kHeadland, Label::kHeadland, true);
  const auto dense = act(TaskState::kDrivingLane, Label::kDenseTrees, Label::kDenseTrees, true);
  EXPECT_EQ(head.obstacle, ObstacleBehaviour::kAvoid);
  EXPECT_GT(head.max_speed, dense.max_speed);
  // Dense trees: no avoidance, halt with reduced rpm; speed <= treatment speed; tools allowed.
  EXPECT_EQ(dense.obstacle, ObstacleBehaviour::kHalt);
  EXPECT_TRUE(dense.reduced_rpm);
  EXPECT_LE(dense.max_speed, kTreat);
  EXPECT_TRUE(dense.tools_allowed);
  // Localisation lost: stop.
  const auto lost = act(TaskState::kTurning, Label::kHeadland, Label::kHeadland, true, "lost");
  EXPECT_TRUE(lost.stop);
  EXPECT_EQ(lost.max_speed, 0.0);
  EXPECT_FALSE(lost.tools_allowed);
  // An unknown mode name is treated as lost.
  EXPECT_TRUE(act(TaskState::kTurning, Label::kHeadland, Label::kHeadland, true, "bogus").stop);
  // Degraded: dead reckoning -> no tools, no avoidance, capped speed.
  const auto dr =
      act(TaskState::kTurning, Label::kHeadland, Label::kHeadland, true, "dead_reckoning");
  EXPECT_EQ(dr.obstacle, ObstacleBehaviour::kHalt);
  EXPECT_LE(dr.max_speed, 1.0);
  EXPECT_FALSE(
      act(TaskState::kDrivingLane, Label::kDenseTrees, Label::kDenseTrees, true, "dead_reckoning")
          .tools_allowed);
  // Paused / finished: stand still.
  EXPECT_EQ(act(TaskState::kPaused, Label::kHeadland, Label::kHeadland, true).max_speed, 0.0);
  // Never above the tractor's max speed.
  for (int s = 1; s <= orchard_map::kNumLabels; ++s) {
    const auto l = static_cast<Label>(s);
    EXPECT_LE(act(TaskState::kTransit, l, l, true).max_speed, kMax);
  }
}
