// Stalls as events: the per-state timeout, the alternatives in turn, progress ends a stall,
// the operator resumes; the supervisor's modes and reports while stalled; the expected end.
#include <gtest/gtest.h>

#include <string>

#include "orchard_mission/mission_supervisor.hpp"
#include "orchard_mission/rules.hpp"
#include "orchard_mission/stall.hpp"

#include "minimal_rules.hpp"

namespace om = orchard_mission;
using orchard_map::Label;

namespace {

om::Rules shippedRules() {
  return om::Rules::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_rules.yaml");
}

om::MissionSupervisor makeSupervisor() {
  return om::MissionSupervisor(
      shippedRules(),
      om::MissionAutomaton::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_automaton.yaml"),
      om::TractorSpec{}, om::SupervisorParams{1.0});
}

}  // namespace

TEST(Stall, AlternativesInTurnThenTheOperator) {
  const om::Rules rules = shippedRules();
  ASSERT_TRUE(rules.stall());
  const om::StallParams& p = *rules.stall();
  const auto& head = p.rule(Label::kHeadland);
  ASSERT_EQ(head.actions.front(), om::StallAction::kReplan);
  om::StallMonitor m(p);
  double t = 0.0, s = 0.0;
  // Progress: never a stall.
  for (; t < 100.0; t += 0.1, s += 0.1)
    EXPECT_FALSE(m.update(t, s, Label::kHeadland, "", true).stalled);
  // Blocked: a stall exactly after the headland timeout, dated from the last progress.
  const double t_block = t;
  while (!m.update(t, s, Label::kHeadland, "an obstacle", true).stalled) t += 0.1;
  EXPECT_NEAR(t - t_block, head.timeout, 0.11);
  EXPECT_NEAR(m.status().since, t_block - 0.1, 0.11);
  EXPECT_EQ(m.status().action, om::StallAction::kReplan);
  EXPECT_EQ(m.status().count, 1);
  EXPECT_NE(m.status().reason.find("an obstacle"), std::string::npos) << m.status().reason;
  // Each alternative for the timeout, then ask_operator and stay there.
  for (std::size_t k = 1; k < head.actions.size(); ++k) {
    const double t0 = t;
    while (m.update(t, s, Label::kHeadland, "", true).attempt < static_cast<int>(k)) t += 0.1;
    EXPECT_NEAR(t - t0, head.timeout, 0.11);
    EXPECT_EQ(m.status().action, head.actions[k]);
  }
  EXPECT_EQ(m.status().action, om::StallAction::kAskOperator);
  for (int k = 0; k < 1000; ++k) m.update(t += 0.1, s, Label::kHeadland, "", true);
  EXPECT_EQ(m.status().action, om::StallAction::kAskOperator);
  EXPECT_NE(m.status().reason.find("/mission/resume"), std::string::npos);
  // The operator resumes: no stall until another timeout passes.
  m.resume(t);
  EXPECT_FALSE(m.update(t += 0.1, s, Label::kHeadland, "", true).stalled);
  // Small creeping (< min_progress) is no progress; min_progress is.
  const double t1 = t;
  while (!m.update(t += 0.1, s += 0.002, Label::kHeadland, "", true).stalled) {
  }
  EXPECT_NEAR(t - t1, head.timeout, 0.2);
  EXPECT_EQ(m.status().count, 2);
  s += p.min_progress;
  EXPECT_FALSE(m.update(t += 0.1, s, Label::kHeadland, "", true).stalled);
  // Paused or finished: time does not count.
  for (int k = 0; k < 5000; ++k)
    EXPECT_FALSE(m.update(t += 0.1, s, Label::kHeadland, "", false).stalled);
  EXPECT_FALSE(m.update(t += 0.1, s, Label::kHeadland, "", true).stalled);
}

TEST(Stall, RowsWaitLongerThanHeadlandsAndNeverReplan) {
  const om::StallParams p = *shippedRules().stall();
  for (Label l : {Label::kDenseTrees, Label::kSparseTrees, Label::kEndOfRow}) {
    EXPECT_GE(p.rule(l).timeout, p.rule(Label::kHeadland).timeout);
    for (auto a : p.rule(l).actions) EXPECT_NE(a, om::StallAction::kReplan);
  }
}

TEST(Stall, BadBlockIsAnErrorNamingTheField) {
  const std::string base = std::string(orchard_mission_test::kMinimalRules) + R"(stall:
  min_progress: 0.5
  states:
)";
  const std::string ok =
      "    open_field: {timeout: 20, try: [ask_operator]}\n"
      "    dense_trees: {timeout: 20, try: [wait_idle, ask_operator]}\n"
      "    sparse_trees: {timeout: 20, try: [ask_operator]}\n"
      "    end_of_row: {timeout: 20, try: [ask_operator]}\n";
  auto error = [&](const std::string& head) {
    try {
      om::Rules::loadString(base + head + ok, "r.yaml");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("    headland: {timeout: 20, try: [wait_idle, ask_operator]}\n"), "");
  std::string e = error("    headland: {timeout: 20, try: [wait_idle]}\n");
  EXPECT_NE(e.find("stall.states.headland.try"), std::string::npos) << e;
  EXPECT_NE(e.find("ask_operator"), std::string::npos) << e;
  e = error("    headland: {timeout: 20, try: [replan, ask_operator]}\n");  // table: halt only
  EXPECT_NE(e.find("never allows avoidance"), std::string::npos) << e;
  e = error("    headland: {timeout: 0, try: [ask_operator]}\n");
  EXPECT_NE(e.find("timeout"), std::string::npos) << e;
  e = error("    headland: {timeout: 20, try: [honk, ask_operator]}\n");
  EXPECT_NE(e.find("honk"), std::string::npos) << e;
  e = error("");
  EXPECT_NE(e.find("headland is missing"), std::string::npos) << e;
}

TEST(Stall, SupervisorReportsWaitsAtIdleAndStopsForTheOperator) {
  // A person stands in a dense lane: halted at once with the reason; a stall after the dense
  // timeout, waited out at idle; then stopped for the operator; the operator resumes and the
  // person has gone: running again.
  auto sup = makeSupervisor();
  const om::StallParams p = *shippedRules().stall();
  om::SupervisorInput i;
  i.task_type = om::TaskType::kLane;
  i.task_name = "lane d04|d05";
  i.map_state = i.detected_state = Label::kDenseTrees;
  i.progress = 50.0;
  i.obstacle.on_path = true;
  i.obstacle.distance = 4.0;
  i.obstacle.where = "at (60.0, 30.0)";
  double t = 0.0;
  auto out = sup.step(i);
  EXPECT_EQ(out.state.mode, "halted");
  EXPECT_NE(out.blocking.find("4.0 m ahead"), std::string::npos) << out.blocking;
  EXPECT_NE(out.blocking.find("(60.0, 30.0)"), std::string::npos) << out.blocking;
  EXPECT_FALSE(out.stall.stalled);
  while (!out.stall.stalled) {
    i.stamp = (t += 0.05);
    out = sup.step(i);
  }
  EXPECT_NEAR(t, p.rule(Label::kDenseTrees).timeout, 0.06);
  EXPECT_EQ(out.state.mode, "waiting");
  EXPECT_TRUE(out.reduced_rpm);
  EXPECT_EQ(out.command, om::Command::kHalt);
  EXPECT_NE(out.blocking.find("stall"), std::string::npos) << out.blocking;
  while (out.state.mode != "stalled") {
    i.stamp = (t += 0.05);
    out = sup.step(i);
    // next_task between the rows: nothing to take first (the nodelet's deferLane says so)
    if (out.defer_requested) sup.skipAlternative(t);
  }
  EXPECT_NEAR(t, 2 * p.rule(Label::kDenseTrees).timeout, 0.16);  // + a tick for next_task
  EXPECT_EQ(out.command, om::Command::kStop);
  // Gone, but the operator has not resumed yet: still stopped.
  i.obstacle = {};
  i.stamp = (t += 2.0);
  EXPECT_EQ(sup.step(i).state.mode, "stalled");
  sup.resume(t);
  i.stamp = (t += 0.05);
  out = sup.step(i);
  EXPECT_EQ(out.state.mode, "running");
  EXPECT_EQ(out.blocking, "");
}

TEST(Stall, ExpectedEndFromTheLastMinute) {
  om::ProgressRate r(60.0);
  EXPECT_LT(r.eta(100.0), 0.0);
  for (double t = 0.0; t <= 120.0; t += 0.5) r.update(t, 1.5 * t);
  EXPECT_NEAR(r.eta(300.0), 200.0, 1e-6);
  for (double t = 120.5; t <= 200.0; t += 0.5) r.update(t, 180.0);  // standing for 80 s
  EXPECT_LT(r.eta(300.0), 0.0) << "no progress in the window: unknown, not infinite";
}

TEST(Stall, NextTaskIsSkippedWhereItCannotActAndANewPathRestartsTheCount) {
  const om::Rules rules = om::Rules::loadString(R"(table:
  - {semantic: all, task: all, max_speed: 1.0, obstacle: halt, tools: false, reduced_rpm: false}
localisation_modes:
  full: {max_speed: none, tools: true, avoid: true}
  lost: {max_speed: 0.0, tools: false, avoid: false, stop: true}
semantic_supervisor:
  inconsistent: {max_speed: treatment, tools: false, avoid: false}
stall:
  min_progress: 0.5
  states:
    open_field:   {timeout: 10, try: [next_task, wait_idle, ask_operator]}
    headland:     {timeout: 10, try: [next_task, wait_idle, ask_operator]}
    dense_trees:  {timeout: 10, try: [next_task, wait_idle, ask_operator]}
    sparse_trees: {timeout: 10, try: [next_task, wait_idle, ask_operator]}
    end_of_row:   {timeout: 10, try: [next_task, wait_idle, ask_operator]}
)",
                                                "r.yaml");
  om::StallMonitor m(*rules.stall());
  double t = 0.0;
  while (!m.update(t, 50.0, Label::kDenseTrees, "a crate", true).stalled) t += 0.1;
  EXPECT_EQ(m.status().action, om::StallAction::kNextTask);
  EXPECT_NE(m.status().reason.find("next task"), std::string::npos) << m.status().reason;
  // between the rows there is nothing to take first: the next alternative at once
  m.skip(t);
  EXPECT_EQ(m.status().action, om::StallAction::kWaitIdle);
  EXPECT_EQ(m.status().attempt, 1);
  m.skip(t);
  m.skip(t);  // ask_operator is the end: skipping does not pass it
  EXPECT_EQ(m.status().action, om::StallAction::kAskOperator);
  // A new mission path (progress from 0 on it): resolved, and 0.4 m on it is not progress yet
  // but no stall either until the timeout
  m.restart(t, 0.0);
  EXPECT_FALSE(m.status().stalled);
  const double t0 = t;
  while (!m.update(t += 0.1, 0.4, Label::kHeadland, "", true).stalled) {
  }
  EXPECT_NEAR(t - t0, 10.0, 0.15);
  EXPECT_EQ(m.status().count, 2);
  // The supervisor asks for the deferral while next_task is the alternative.
  om::MissionSupervisor sup(
      rules,
      om::MissionAutomaton::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_automaton.yaml"),
      om::TractorSpec{}, om::SupervisorParams{1.0});
  om::SupervisorInput in;
  in.map_state = in.detected_state = Label::kHeadland;
  in.task_type = om::TaskType::kTurn;
  in.obstacle.on_path = true;
  in.obstacle.distance = 3.0;
  om::SupervisorOutput out;
  for (in.stamp = 0.0; in.stamp < 10.5; in.stamp += 0.1) out = sup.step(in);
  EXPECT_TRUE(out.stall.stalled);
  EXPECT_TRUE(out.defer_requested);
  EXPECT_EQ(out.state.mode, "waiting") << "halted at idle while the rest is planned";
  sup.skipAlternative(in.stamp);
  out = sup.step(in);
  EXPECT_FALSE(out.defer_requested);
  EXPECT_EQ(out.stall.action, om::StallAction::kWaitIdle);
}
