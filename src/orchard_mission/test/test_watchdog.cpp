#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/watchdog.hpp"

using orchard_common::DataFileError;
using orchard_mission::stopBeyondFence;
using orchard_mission::Watchdog;
using orchard_mission::WatchdogConfig;

namespace {

const std::string kConfig = std::string(ORCHARD_CONFIG_DIR) + "/watchdog.yaml";
const std::string kMap = std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml";

Watchdog shipped() {
  const auto config = WatchdogConfig::loadFile(kConfig);
  return Watchdog(config, orchard_map::Geofence(orchard_map::OrchardMap::loadFile(kMap),
                                                config.geofence_margin));
}

std::string loadError(const std::string& yaml) {
  try {
    WatchdogConfig::loadString(yaml, "watchdog_test.yaml");
  } catch (const DataFileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "loaded although invalid:\n" << yaml;
  return "";
}

const char* kValid = R"(rate: 50.0
startup_grace: 5.0
lifelines:
  - {name: mission supervisor, topic: mission/heartbeat, timeout: 0.15, mission: true}
  - {name: localiser, topic: localisation/odometry, timeout: 0.15}
geofence: {enabled: true, margin: 3.0, plan_margin: 1.5, pose_topic: localisation/odometry}
)";

std::string edit(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

}  // namespace

// Reaction <= 0.2 s (issue: stop and sprayer off within 0.2 s of a kill or hang): a lifeline's
// timeout plus one check period must stay below it in the shipped file.
TEST(Watchdog, ShippedConfigReactsWithinTwoTenthsOfASecond) {
  const auto c = WatchdogConfig::loadFile(kConfig);
  ASSERT_GE(c.lifelines.size(), 2u);
  for (const auto& l : c.lifelines) EXPECT_LE(l.timeout + 1.0 / c.rate, 0.2) << l.name;
  EXPECT_TRUE(c.geofence);
}

TEST(Watchdog, NeverHeardLifelineTripsAfterTheStartupGrace) {
  Watchdog w = shipped();
  EXPECT_FALSE(w.check(100.0).stop) << "the nodes may still be starting";
  for (int k = 0; k <= 98; ++k) w.heard(1, 100.0 + 0.05 * k);  // the localiser beats
  EXPECT_FALSE(w.check(104.9).stop) << w.check(104.9).summary();
  w.heard(1, 105.0);
  const auto s = w.check(105.1);  // respawned after the mission supervisor died: never heard
  ASSERT_TRUE(s.stop);
  EXPECT_NE(s.summary().find("mission supervisor: no mission/heartbeat since the watchdog"),
            std::string::npos)
      << s.summary();
}

TEST(Watchdog, SilentLifelineTripsAfterItsTimeoutAndReleasesWhenBack) {
  Watchdog w = shipped();
  EXPECT_FALSE(w.check(10.0).stop) << "nothing heard yet: the nodes have not started";
  for (int k = 0; k <= 40; ++k) {
    const double t = 10.0 + 0.05 * k;  // 20 Hz until t = 12.0
    w.heard(0, t);
    w.heard(1, t);
    w.pose({12.0, 40.0});
    ASSERT_FALSE(w.check(t + 0.01).stop) << w.check(t + 0.01).summary();
  }
  // The localiser stops at 12.0 (killed or SIGSTOPped); the mission goes on beating.
  w.heard(0, 12.1);
  EXPECT_FALSE(w.check(12.14).stop);
  w.heard(0, 12.15);
  const auto s = w.check(12.16);
  ASSERT_TRUE(s.stop);
  EXPECT_FALSE(s.expected_end);
  ASSERT_EQ(s.reasons.size(), 1u);
  EXPECT_NE(s.reasons[0].find("localiser"), std::string::npos) << s.reasons[0];
  w.heard(1, 12.2);
  EXPECT_FALSE(w.check(12.21).stop) << "a lifeline that is back releases the stop";
}

TEST(Watchdog, ClockGoingBackStartsEveryLifelineAfresh) {
  Watchdog w = shipped();
  w.heard(0, 100.0);
  w.heard(1, 100.0);
  w.heard(0, 3.0);  // a bag looped: t back to 3 s
  EXPECT_FALSE(w.check(3.01).stop) << w.check(3.01).summary();
  EXPECT_FALSE(w.heardOnce(1)) << "the localiser's last message was on the old time line";
  EXPECT_TRUE(w.check(3.5).stop) << "the mission lifeline counts again from 3 s";
}

TEST(Watchdog, FinishedMissionThatExitsIsTheExpectedEnd) {
  Watchdog w = shipped();
  w.heard(0, 5.0, true);
  w.heard(1, 5.0);
  w.heard(1, 5.5);
  auto s = w.check(5.5);
  EXPECT_TRUE(s.stop) << "the stop is held after the end";
  EXPECT_TRUE(s.expected_end);
  w.heard(0, 6.0, false);  // a new mission supervisor beats again, then dies
  w.heard(1, 6.4);
  s = w.check(6.4);
  EXPECT_TRUE(s.stop);
  EXPECT_FALSE(s.expected_end);
}

TEST(Watchdog, PoseOutsideTheGeofenceStops) {
  Watchdog w = shipped();
  w.heard(0, 1.0);
  w.heard(1, 1.0);
  // The default orchard: the south headland ends at y = -14, the mapped road begins at -22.
  w.pose({40.0, -16.5});  // 2.5 m beyond the headland: inside the 3 m margin
  EXPECT_FALSE(w.check(1.01).stop);
  w.pose({40.0, 110.0});  // 6 m north of the north headland
  const auto s = w.check(1.01);
  ASSERT_TRUE(s.stop);
  EXPECT_NE(s.summary().find("3.00 m outside"), std::string::npos) << s.summary();
}

// The mission's guard: off the path and heading out, it halts while the stopping point is
// still inside; on its path it leaves the fence to the planner.
TEST(Watchdog, MissionHaltsOffItsPathBeforeTheFence) {
  const auto config = WatchdogConfig::loadFile(kConfig);
  const orchard_map::Geofence fence(orchard_map::OrchardMap::loadFile(kMap),
                                    config.geofence_margin);
  // North headland of the default orchard ends at y = 104 (x = 40), fence at 107. Heading
  // north at 2 m/s from y = 102: 0.6 s x 2 + 4 / 1.6 = 3.7 m -> stops at 105.7, inside.
  EXPECT_EQ(stopBeyondFence(fence, {40, 102}, M_PI / 2, 2.0, 1.0, 0.5, 0.6, 0.8), 0.0);
  // From y = 104: stops at 107.7, 0.7 m beyond.
  EXPECT_NEAR(stopBeyondFence(fence, {40, 104}, M_PI / 2, 2.0, 1.0, 0.5, 0.6, 0.8), 0.7, 1e-9);
  // On its path (lateral 0.1 m): the planner's margin holds, no halt.
  EXPECT_EQ(stopBeyondFence(fence, {40, 104}, M_PI / 2, 2.0, 0.1, 0.5, 0.6, 0.8), 0.0);
  // Reversing north-facing at 1 m/s moves south: from y = 104 it stays inside.
  EXPECT_EQ(stopBeyondFence(fence, {40, 104}, M_PI / 2, -1.0, 1.0, 0.5, 0.6, 0.8), 0.0);
}

TEST(Watchdog, ConfigErrorsNameFieldAndValue) {
  EXPECT_NO_THROW(WatchdogConfig::loadString(kValid, "ok.yaml"));
  std::string e = loadError(edit(kValid, "timeout: 0.15, mission", "timeout: 0.01, mission"));
  EXPECT_NE(e.find("lifelines[0].timeout"), std::string::npos) << e;
  EXPECT_NE(e.find("0.01"), std::string::npos) << e;
  e = loadError(edit(kValid, ", mission: true", ""));
  EXPECT_NE(e.find("mission: true"), std::string::npos) << e;
  e = loadError(
      edit(kValid, "topic: localisation/odometry, timeout", "topic: mission/heartbeat, timeout"));
  EXPECT_NE(e.find("lifelines[1].topic"), std::string::npos) << e;
  e = loadError(edit(kValid, "margin: 3.0", "margin: -1"));
  EXPECT_NE(e.find("geofence.margin"), std::string::npos) << e;
  e = loadError(edit(kValid, "plan_margin: 1.5", "plan_margin: 4.0"));  // beyond the margin
  EXPECT_NE(e.find("geofence.plan_margin"), std::string::npos) << e;
  e = loadError(edit(kValid, "rate: 50.0", "rate: 50.0\nrat: 5"));
  EXPECT_NE(e.find("rat"), std::string::npos) << e;
  EXPECT_THROW(Watchdog(WatchdogConfig::loadString(kValid, "ok.yaml"), std::nullopt),
               std::invalid_argument);
}
