// Tool gate truth table: on iff every condition holds.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "orchard_mission/tool_gate.hpp"

namespace om = orchard_mission;
using orchard_map::Label;
using orchard_map::OrchardMap;

namespace {

const OrchardMap& defaultMap() {
  static const OrchardMap map =
      OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml");
  return map;
}

// Inside the cherry block (treatment area with the sprayer), lane c02|c03, and in the dense
// apple block (no treatment area).
const om::Pose2 kInArea{70.5, 35.0, M_PI / 2};
const om::Pose2 kOutside{6.75, 45.0, M_PI / 2};

om::ToolGateInput allGood(double now) {
  om::ToolGateInput in;
  in.now = now;
  in.rules_allow = true;
  in.mission_wants = true;
  in.rules_stamp = now;
  in.pose = kInArea;
  in.pose_stamp = now - 0.1;
  in.localisation_lost = false;
  in.localisation_stamp = now - 0.2;
  in.semantic_state = Label::kDenseTrees;
  in.semantic_consistent = true;
  in.semantic_stamp = now - 0.25;
  return in;
}

}  // namespace

TEST(ToolGate, TruthTable) {
  ASSERT_TRUE(defaultMap().toolAllowedAt(kInArea.p(), "sprayer"));
  ASSERT_FALSE(defaultMap().toolAllowedAt(kOutside.p(), "sprayer"));
  const om::ToolGate gate(defaultMap());
  constexpr int kConditions = 7;
  int on_count = 0;
  for (int mask = 0; mask < (1 << kConditions); ++mask) {
    auto in = allGood(100.0);
    auto bit = [&](int i) { return (mask >> i) & 1; };
    in.rules_allow = bit(0);
    in.mission_wants = bit(1);
    in.pose = bit(2) ? kInArea : kOutside;
    in.semantic_state = bit(3) ? Label::kDenseTrees : Label::kHeadland;
    in.localisation_lost = !bit(4);
    in.semantic_consistent = bit(5);
    if (!bit(6)) in.pose_stamp = 100.0 - 0.6;  // older than the 0.5 s timeout
    const auto d = gate.evaluate(in);
    const bool expected = mask == (1 << kConditions) - 1;
    EXPECT_EQ(d.on, expected) << "mask " << mask << ": " << d.reason;
    on_count += d.on;
  }
  EXPECT_EQ(on_count, 1);
}

TEST(ToolGate, FreshnessRowStatesAndReasons) {
  const om::ToolGate gate(defaultMap());
  auto in = allGood(50.0);
  EXPECT_EQ(gate.evaluate(in).reason, "on");
  // Each stamp alone, just inside / outside the timeout, and from the future.
  for (double* stamp :
       {&in.rules_stamp, &in.pose_stamp, &in.localisation_stamp, &in.semantic_stamp}) {
    const double keep = *stamp;
    *stamp = 50.0 - 0.5;
    EXPECT_TRUE(gate.evaluate(in).on);
    *stamp = 50.0 - 0.51;
    EXPECT_FALSE(gate.evaluate(in).on);
    *stamp = 50.0 + 0.6;
    EXPECT_FALSE(gate.evaluate(in).on);
    *stamp = std::nan("");
    EXPECT_FALSE(gate.evaluate(in).on);
    *stamp = keep;
  }
  // Row states: dense, sparse, end of row; never open field or headland.
  for (Label l : {Label::kDenseTrees, Label::kSparseTrees, Label::kEndOfRow}) {
    in.semantic_state = l;
    EXPECT_TRUE(gate.evaluate(in).on);
  }
  for (Label l : {Label::kOpenField, Label::kHeadland}) {
    in.semantic_state = l;
    const auto d = gate.evaluate(in);
    EXPECT_FALSE(d.on);
    EXPECT_EQ(d.reason, "not next to tree rows");
  }
  in = allGood(50.0);
  in.pose.x = std::nan("");
  EXPECT_FALSE(gate.evaluate(in).on);
  // Another tool than the area lists: off.
  om::ToolGateParams mower;
  mower.tool = "mower";
  EXPECT_FALSE(om::ToolGate(defaultMap(), mower).evaluate(allGood(50.0)).on);
  // Lost localisation names the reason.
  in = allGood(50.0);
  in.localisation_lost = true;
  EXPECT_EQ(gate.evaluate(in).reason, "localisation lost");
}

TEST(ToolGate, MarginsAtTheTreatmentAreasBorder) {
  // The cherry block's treatment area ends at y = 71.5 (north). Driving north at 1.5 m/s
  // with a 5 cm position sigma, the tool must be inside for 0.5 s more of travel plus
  // 0.3 m + 3 sigma: on until y = 71.5 - (0.75 + 0.45) = 70.3, off from there on.
  const om::ToolGate gate(defaultMap());
  om::ToolGateInput in = allGood(100.0);
  in.speed = 1.5;
  in.position_sigma = 0.05;
  in.pose = {70.5, 70.2, M_PI / 2};
  EXPECT_TRUE(gate.evaluate(in).on) << gate.evaluate(in).reason;
  in.pose.y = 70.4;
  const om::ToolGateDecision d = gate.evaluate(in);
  EXPECT_FALSE(d.on);
  EXPECT_EQ(d.reason, "too close to the treatment area's border");
  // Faster means earlier: at 3 m/s it is already off at 70.2.
  in.pose.y = 70.2;
  in.speed = 3.0;
  EXPECT_FALSE(gate.evaluate(in).on);
  // A poor estimate (sigma 0.5 m) closes it 1.8 m from the border even standing still...
  in.speed = 0.0;
  in.position_sigma = 0.5;
  in.pose.y = 69.9;
  EXPECT_FALSE(gate.evaluate(in).on);
  // ... and behind the tractor too: entering the area from its south end (y = -1.5), the
  // pose must be 0.3 m + 3 sigma = 0.45 m inside.
  in.position_sigma = 0.05;
  in.pose.y = -1.1;
  EXPECT_FALSE(gate.evaluate(in).on);
  in.pose.y = -1.0;
  EXPECT_TRUE(gate.evaluate(in).on) << gate.evaluate(in).reason;
  // A non-finite sigma is treated as unknown: off.
  in.position_sigma = std::nan("");
  EXPECT_FALSE(gate.evaluate(in).on);
}

TEST(ToolGate, NoSprayWhereTheSensorsSeeNoCanopy) {
  // The canopy view (semantic wall indicators) overrules a pose that says "inside": at 1.5 m/s
  // the walls must go on for 0.75 m (reaction) + 0.3 m ahead and have begun by 0.75 m ahead.
  const om::ToolGate gate(defaultMap());
  auto in = allGood(100.0);
  in.speed = 1.5;
  in.canopy_known = true;
  in.canopy_stamp = 99.9;
  in.canopy_start = -6.0;
  in.canopy_end = 6.0;  // deep in the lane
  EXPECT_TRUE(gate.evaluate(in).on) << gate.evaluate(in).reason;
  in.canopy_end = 1.2;  // the last tree's canopy ends 1.2 m ahead: still on (> 1.05 m)
  EXPECT_TRUE(gate.evaluate(in).on);
  in.canopy_end = 1.0;  // within the reaction distance + margin: off, before passing it
  auto d = gate.evaluate(in);
  EXPECT_FALSE(d.on);
  EXPECT_EQ(d.reason, "no canopy sensed beside the tractor");
  in.canopy_end = 6.0;
  in.canopy_start = 1.0;  // entering: the canopy starts 1 m ahead, beyond the 0.75 m reach
  EXPECT_FALSE(gate.evaluate(in).on);
  in.canopy_start = 0.5;  // within the reach: open now, the valve lags the reaction time
  EXPECT_TRUE(gate.evaluate(in).on);
  in.canopy_start = 6.0;  // no walls at all (the "none" sentinels of the indicators)
  in.canopy_end = -6.0;
  EXPECT_FALSE(gate.evaluate(in).on);
  in.canopy_start = -6.0;
  in.canopy_end = 6.0;
  in.canopy_stamp = 99.0;  // stale view: off
  EXPECT_EQ(gate.evaluate(in).reason, "canopy view stale");
  in.canopy_stamp = 99.9;
  in.canopy_end = std::nan("");
  EXPECT_FALSE(gate.evaluate(in).on);
  // without a semantic level (canopy_known false) the rest of the gate decides
  in.canopy_known = false;
  EXPECT_TRUE(gate.evaluate(in).on);
}
