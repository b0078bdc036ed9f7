// The mission automaton as data: the shipped file loads and decides as the supervisor needs;
// a file that breaks a safety rule or names an unknown condition is an error naming the field.
#include <gtest/gtest.h>

#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_mission/mission_automaton.hpp"

namespace om = orchard_mission;
using om::Condition;

namespace {

om::MissionAutomaton shipped() {
  return om::MissionAutomaton::loadFile(std::string(ORCHARD_CONFIG_DIR) +
                                        "/mission_automaton.yaml");
}

// The error text of loading `yaml`, or "" if it loads.
std::string loadError(const std::string& yaml) {
  try {
    om::MissionAutomaton::loadString(yaml, "a.yaml");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

const std::string kGuards = R"(initial: running
transitions:
  - {if: [finished], mode: finished, command: stop, path: none}
  - {if: [stop_rule], mode: stopped, command: stop, path: none}
  - {if: [operator_needed], mode: stalled, command: stop, path: none}
  - {if: [paused], mode: paused, command: halt, path: none}
)";

}  // namespace

TEST(MissionAutomaton, ShippedFileDecidesInItsSafetyOrder) {
  const auto a = shipped();
  EXPECT_EQ(a.initialMode(), "running");
  om::MissionConditions c;
  EXPECT_EQ(a.step("running", c).mode, "running");
  EXPECT_EQ(a.step("running", c).command, om::Command::kContinue);
  // Lost beats everything, including an avoidance path in the headland.
  c[Condition::kOnPath] = c[Condition::kObstacle] = true;
  c[Condition::kAvoidAllowed] = c[Condition::kAvoidanceFound] = true;
  EXPECT_EQ(a.step("running", c).command, om::Command::kAvoid);
  c[Condition::kStopRule] = true;
  EXPECT_EQ(a.step("avoiding", c).mode, "stopped");
  EXPECT_EQ(a.step("avoiding", c).command, om::Command::kStop);
  c[Condition::kStopRule] = false;
  // Never round a mover.
  c[Condition::kMover] = true;
  EXPECT_EQ(a.step("running", c).mode, "halted");
  c[Condition::kMover] = false;
  // Dense trees: no avoidance allowed -> halt, and hold the halt while it is recent.
  c[Condition::kAvoidAllowed] = false;
  EXPECT_EQ(a.step("running", c).command, om::Command::kHalt);
  c[Condition::kOnPath] = c[Condition::kObstacle] = false;
  c[Condition::kObstacleRecent] = true;
  EXPECT_EQ(a.step("halted", c).mode, "halted");
  EXPECT_EQ(a.step("running", c).mode, "running") << "recent only holds a halt";
  // A stall waited out at idle; its alternatives used up: stop and ask.
  c[Condition::kStallWait] = true;
  const auto& w = a.step("halted", c);
  EXPECT_EQ(w.mode, "waiting");
  EXPECT_TRUE(w.idle);
  c[Condition::kOperatorNeeded] = true;
  EXPECT_EQ(a.step("waiting", c).mode, "stalled");
  EXPECT_EQ(a.step("waiting", c).command, om::Command::kStop);
  for (const auto& m :
       {"running", "avoiding", "halted", "waiting", "stalled", "stopped", "paused", "finished"})
    EXPECT_NE(std::find(a.modes().begin(), a.modes().end(), m), a.modes().end()) << m;
}

TEST(MissionAutomaton, UnsafeOrUnknownFilesAreErrorsNamingTheField) {
  const std::string last = "  - {mode: running, command: continue, path: direct}\n";
  EXPECT_EQ(
      loadError(kGuards + "  - {if: [obstacle], mode: halted, command: halt, path: none}\n" + last),
      "");
  // unknown condition
  std::string e =
      loadError(kGuards + "  - {if: [obstacel], mode: halted, command: halt, path: none}\n" + last);
  EXPECT_NE(e.find("transitions[4].if[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("obstacel"), std::string::npos) << e;
  // avoid without a path
  e = loadError(
      kGuards +
      "  - {if: [on_path, avoid_allowed], mode: avoiding, command: avoid, path: avoidance}\n"
      "  - {if: [obstacle], mode: halted, command: halt, path: none}\n" +
      last);
  EXPECT_NE(e.find("avoidance_found"), std::string::npos) << e;
  // nothing halts for an obstacle before the tractor continues
  e = loadError(kGuards + last);
  EXPECT_NE(e.find("obstacle"), std::string::npos) << e;
  // stop_rule decided after a transition that moves
  e = loadError(R"(initial: running
transitions:
  - {if: [finished], mode: finished, command: stop, path: none}
  - {if: [on_avoidance_path, avoid_allowed], mode: avoiding, command: continue, path: avoidance}
  - {if: [stop_rule], mode: stopped, command: stop, path: none}
  - {if: [operator_needed], mode: stalled, command: stop, path: none}
  - {if: [paused], mode: paused, command: halt, path: none}
  - {if: [obstacle], mode: halted, command: halt, path: none}
)" + last);
  EXPECT_NE(e.find("stop_rule"), std::string::npos) << e;
  // the last must be unconditional
  e = loadError(kGuards +
                "  - {if: [obstacle], mode: halted, command: halt, path: none}\n"
                "  - {if: [\"!mover\"], mode: running, command: continue, path: direct}\n");
  EXPECT_NE(e.find("unconditional"), std::string::npos) << e;
  // from an unknown mode; unknown command; idle while moving
  e = loadError(
      kGuards +
      "  - {if: [obstacle], mode: halted, command: halt, path: none}\n"
      "  - {from: [haltd], if: [obstacle_recent], mode: halted, command: halt, path: none}\n" +
      last);
  EXPECT_NE(e.find("haltd"), std::string::npos) << e;
  e = loadError(kGuards + "  - {if: [obstacle], mode: halted, command: brake, path: none}\n" +
                last);
  EXPECT_NE(e.find("brake"), std::string::npos) << e;
  e = loadError(kGuards +
                "  - {if: [obstacle], mode: halted, command: halt, path: none}\n"
                "  - {mode: running, command: continue, path: direct, idle: true}\n");
  EXPECT_NE(e.find("idle"), std::string::npos) << e;
}
