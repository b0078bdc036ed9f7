// Localisation supervisor automaton (SPEC.md section 3): the shipped data, single and
// multiple faults, hysteresis of re-inclusion, semantic layering, a long random sequence of
// temporal faults, and the load-time validation of the data.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/supervisor.hpp"

using orchard_common::DataFileError;
using orchard_localisation::Hypothesis;
using orchard_localisation::ModeGives;
using orchard_localisation::MotionModel;
using orchard_localisation::SensorDecision;
using orchard_localisation::Supervisor;
using orchard_localisation::SupervisorModel;

namespace {

const std::string kFile = std::string(ORCHARD_CONFIG_DIR) + "/localisation_supervisor.yaml";

SupervisorModel shipped() { return SupervisorModel::loadFile(kFile); }

SensorDecision h1(const std::string& s, bool isolated = true) {
  return {s, Hypothesis::kH1, isolated};
}
SensorDecision h0(const std::string& s) { return {s, Hypothesis::kH0, true}; }

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

double hold(const SupervisorModel& m, const std::string& s) {
  return m.holdTimes()[*m.sensorIndex(s)];
}

// The mode the brief expects when exactly `faulty` is excluded, in a tree row (all available).
const std::map<std::string, std::string> kSingleFaultMode = {{"gps", "no_gps"},
                                                             {"gyro", "full"},
                                                             {"encoder", "gps_only"},
                                                             {"steering", "full"},
                                                             {"laser_rows", "full"}};

}  // namespace

TEST(SupervisorModel, LoadsShippedAutomaton) {
  const SupervisorModel m = shipped();
  const std::vector<std::string> sensors = {"gps", "gyro", "encoder", "steering", "laser_rows"};
  EXPECT_EQ(m.sensors(), sensors);
  for (double h : m.holdTimes()) EXPECT_GT(h, 0.0);
  for (const char* s : {"open_field", "headland", "dense_trees", "sparse_trees", "end_of_row"})
    EXPECT_TRUE(m.semanticIndex(s)) << s;
  const std::size_t rows = *m.sensorIndex("laser_rows");
  EXPECT_TRUE(m.semanticStates()[*m.semanticIndex("headland")].unavailable[rows]);
  EXPECT_TRUE(m.semanticStates()[*m.semanticIndex("open_field")].unavailable[rows]);
  EXPECT_FALSE(m.semanticStates()[*m.semanticIndex("dense_trees")].unavailable[rows]);
  // All sensors valid -> full; nothing valid -> lost.
  EXPECT_EQ(m.modes()[m.modeFor(std::vector<bool>(6, true))].name, "full");
  EXPECT_EQ(m.modes()[m.modeFor(std::vector<bool>(6, false))].name, "lost");
  // Only the encoder and gyro: dead reckoning; only laser rows: position_only.
  EXPECT_EQ(m.modes()[m.modeFor({false, true, true, false, false, false})].name, "dead_reckoning");
  EXPECT_EQ(m.modes()[m.modeFor({false, false, false, false, true, false})].name, "position_only");
  EXPECT_EQ(m.modes()[m.modeFor({true, false, false, false, false, false})].name, "gps_only");
}

// The position invariant over all 2^n vectors (32): 'lost' (gives none) iff no position source.
TEST(SupervisorModel, LostExactlyWithoutPositionSource) {
  const SupervisorModel m = shipped();
  const std::size_t n = m.sensors().size();
  for (unsigned mask = 0; mask < (1u << n); ++mask) {
    std::vector<bool> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = (mask >> i) & 1u;
    const bool gps = v[0], gyro = v[1], enc = v[2], steer = v[3], rows = v[4];
    const bool position = gps || (enc && (gyro || steer)) || rows;
    const auto& mode = m.modes()[m.modeFor(v)];
    EXPECT_EQ(mode.gives == ModeGives::kNone, !position) << "mask " << mask;
    EXPECT_EQ(mode.name == "lost", !position) << "mask " << mask;
  }
}

TEST(Supervisor, SingleFaultExcludesChangesModeAndReincludesAfterHold) {
  const SupervisorModel m = shipped();
  for (const auto& [sensor, expected] : kSingleFaultMode) {
    Supervisor sup(m, "dense_trees", 0.0);
    ASSERT_EQ(sup.mode(), "full");
    const std::size_t i = *m.sensorIndex(sensor);
    sup.update(1.0, "dense_trees", {h1(sensor)});
    EXPECT_FALSE(sup.validity()[i]) << sensor;
    EXPECT_EQ(sup.mode(), expected) << sensor;
    EXPECT_FALSE(contains(sup.fusedSensors(), sensor)) << sensor;
    EXPECT_FALSE(contains(sup.residualSensors(), sensor)) << sensor;
    // H0 from t = 2 on: the clock starts at 2; still excluded just before 2 + hold.
    const double h = hold(m, sensor);
    sup.update(2.0, "dense_trees", {h0(sensor)});
    sup.update(2.0 + 0.5 * h, "dense_trees", {h0(sensor)});
    sup.update(2.0 + h - 0.01, "dense_trees", {h0(sensor)});
    EXPECT_FALSE(sup.validity()[i]) << sensor << " re-included before its hold time";
    sup.update(2.0 + h, "dense_trees", {h0(sensor)});
    EXPECT_TRUE(sup.validity()[i]) << sensor << " not re-included after its hold time";
    EXPECT_EQ(sup.mode(), "full");
    EXPECT_TRUE(contains(sup.fusedSensors(), sensor));
    if (expected != "full") {
      ASSERT_EQ(sup.history().size(), 2u) << sensor;
      EXPECT_EQ(sup.history()[0].from, "full");
      EXPECT_EQ(sup.history()[0].to, expected);
      EXPECT_DOUBLE_EQ(sup.history()[0].time, 1.0);
      EXPECT_NE(sup.history()[0].reason.find("exclude " + sensor), std::string::npos);
      EXPECT_EQ(sup.history()[1].to, "full");
      EXPECT_DOUBLE_EQ(sup.history()[1].time, 2.0 + h);
      EXPECT_NE(sup.history()[1].reason.find("reinclude " + sensor), std::string::npos);
    }
  }
}

// An H1 during the hold restarts the clock (hysteresis).
TEST(Supervisor, RelapseDuringHoldRestartsClock) {
  const SupervisorModel m = shipped();
  Supervisor sup(m, "dense_trees");
  const double h = hold(m, "gps");
  sup.update(1.0, "dense_trees", {h1("gps")});
  sup.update(2.0, "dense_trees", {h0("gps")});
  sup.update(2.0 + 0.8 * h, "dense_trees", {h1("gps")});
  sup.update(2.0 + 0.9 * h, "dense_trees", {h0("gps")});
  sup.update(2.0 + 1.5 * h, "dense_trees", {h0("gps")});
  EXPECT_FALSE(sup.validity()[0]);
  EXPECT_EQ(sup.mode(), "no_gps");
  sup.update(2.0 + 1.9 * h, "dense_trees", {h0("gps")});
  EXPECT_TRUE(sup.validity()[0]);
}

TEST(Supervisor, MultipleSimultaneousFaultsDownToLastSensor) {
  const SupervisorModel m = shipped();
  Supervisor sup(m, "dense_trees");
  sup.update(1.0, "dense_trees", {h1("gps"), h1("gyro")});
  EXPECT_EQ(sup.mode(), "no_gps");  // encoder + steering + rows
  sup.update(2.0, "dense_trees", {h1("steering")});
  EXPECT_EQ(sup.mode(), "position_only");  // only laser rows give a position
  EXPECT_EQ(sup.fusedSensors(), std::vector<std::string>{"laser_rows"});
  EXPECT_FALSE(sup.lost());
  sup.update(3.0, "dense_trees", {h1("laser_rows")});
  EXPECT_EQ(sup.mode(), "lost");
  EXPECT_TRUE(sup.lost());
  EXPECT_TRUE(sup.fusedSensors().empty());
  // The row ends in the headland: laser rows unavailable anyway, still lost after re-inclusion.
  sup.update(4.0, "headland", {h0("laser_rows")});
  sup.update(4.0 + hold(m, "laser_rows"), "headland", {h0("laser_rows")});
  EXPECT_TRUE(sup.validity()[4]);
  EXPECT_EQ(sup.mode(), "lost");
  sup.update(10.0, "end_of_row", {});
  EXPECT_EQ(sup.mode(), "position_only");
}

TEST(Supervisor, NonIsolatedAlarmExcludesNothingButIsReported) {
  const SupervisorModel m = shipped();
  Supervisor sup(m, "dense_trees");
  sup.update(1.0, "dense_trees", {h1("gyro", false), h1("steering", false)});
  EXPECT_TRUE(sup.ambiguous());
  EXPECT_EQ(sup.mode(), "full");
  EXPECT_EQ(sup.validity(), std::vector<bool>(m.sensors().size(), true));
  sup.update(1.1, "dense_trees", {});
  EXPECT_FALSE(sup.ambiguous());
}

TEST(Supervisor, HeadlandDoesNotFuseLaserRowsEvenWhenValid) {
  const SupervisorModel m = shipped();
  Supervisor sup(m, "dense_trees");
  EXPECT_TRUE(contains(sup.fusedSensors(), "laser_rows"));
  sup.update(1.0, "headland", {});
  EXPECT_TRUE(sup.validity()[*m.sensorIndex("laser_rows")]);
  EXPECT_FALSE(contains(sup.fusedSensors(), "laser_rows"));
  EXPECT_FALSE(contains(sup.residualSensors(), "laser_rows"));
  // Without GPS and odometry heading, headland leaves no position source: lost; in the row the
  // laser rows come back.
  sup.update(2.0, "headland", {h1("gps"), h1("encoder")});
  EXPECT_EQ(sup.mode(), "lost");
  sup.update(3.0, "sparse_trees", {});
  EXPECT_EQ(sup.mode(), "position_only");
  EXPECT_NE(sup.history().back().reason.find("semantic headland -> sparse_trees"),
            std::string::npos);
}

// Random temporal faults at random instants and in random sequence (fixed seed). The decision
// stream per sensor is what the tests produce: H1 while the fault is active, then H0; some
// alarms come as non-isolated groups.
TEST(Supervisor, RandomFaultSequenceKeepsInvariants) {
  const SupervisorModel m = shipped();
  const std::size_t n = m.sensors().size();
  const std::vector<std::string> semantic = {"open_field", "headland", "dense_trees",
                                             "sparse_trees", "end_of_row"};
  std::mt19937 rng(20120527);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Supervisor sup(m, "dense_trees");
  std::vector<double> fault_until(n, -1.0);
  std::vector<double> last_h1(n, -1e9);  // last H1 event (isolated or for an excluded sensor)
  std::vector<bool> prev_valid(n, true);
  std::string sem = "dense_trees";
  int lost = 0, exclusions = 0, reinclusions = 0, ambiguous = 0;
  const double dt = 0.1;  // 10 Hz decisions
  for (int k = 1; k <= 20000; ++k) {
    const double t = k * dt;
    if (u01(rng) < 0.01) sem = semantic[rng() % semantic.size()];
    std::vector<SensorDecision> events;
    const bool group = u01(rng) < 0.003;
    for (std::size_t s = 0; s < n; ++s) {
      if (u01(rng) < 0.004) fault_until[s] = t + 10.0 * u01(rng);  // temporal fault, up to 10 s
      const bool faulty = t < fault_until[s];
      if (faulty) {
        events.push_back(h1(m.sensors()[s]));
        last_h1[s] = t;
      } else if (u01(rng) < 0.9) {  // decisions may be missing at some instants
        events.push_back(h0(m.sensors()[s]));
      }
    }
    if (group) {
      const std::size_t a = rng() % n, b = (a + 1 + rng() % (n - 1)) % n;
      events.push_back(h1(m.sensors()[a], false));
      events.push_back(h1(m.sensors()[b], false));
      if (!sup.validity()[a]) last_h1[a] = t;
      if (!sup.validity()[b]) last_h1[b] = t;
    }
    sup.update(t, sem, events);
    if (group) {
      ++ambiguous;
      EXPECT_TRUE(sup.ambiguous());
    }
    const std::vector<bool> usable = sup.usable();
    // The mode is the one the data gives for the vector.
    ASSERT_EQ(sup.mode(), m.modes()[m.modeFor(usable)].name) << "t=" << t;
    // Never fused while excluded or unavailable.
    for (const auto& f : sup.fusedSensors()) ASSERT_TRUE(usable[*m.sensorIndex(f)]) << f;
    for (std::size_t s = 0; s < n; ++s) {
      if (t < fault_until[s]) ASSERT_FALSE(sup.validity()[s]) << "faulty sensor still valid";
      if (!prev_valid[s] && sup.validity()[s]) {
        ++reinclusions;
        // Re-included only after H0 held for its hold time since the last H1 (the H0 clock
        // starts at the first H0 after it, at least one step later).
        ASSERT_GE(t - last_h1[s], m.holdTimes()[s] + dt - 1e-9) << m.sensors()[s] << " t=" << t;
      }
      if (prev_valid[s] && !sup.validity()[s]) ++exclusions;
    }
    // 'lost' only when no position source is usable.
    ASSERT_EQ(sup.lost(), !m.positionAvailable(usable)) << "t=" << t;
    lost += sup.lost();
    prev_valid = sup.validity();
  }
  // The sequence exercised what it was meant to (not a vacuous run).
  EXPECT_GT(exclusions, 200);
  EXPECT_GT(reinclusions, 200);
  EXPECT_GT(ambiguous, 20);
  EXPECT_GT(lost, 0);
  EXPECT_GT(sup.history().size(), 100u);
}

TEST(Supervisor, RejectsUnknownNamesAndTimeGoingBack) {
  Supervisor sup(shipped(), "dense_trees", 5.0);
  EXPECT_THROW(sup.update(6.0, "dense_trees", {h1("lidar")}), std::invalid_argument);
  EXPECT_THROW(sup.update(6.0, "forest", {}), std::invalid_argument);
  EXPECT_THROW(sup.update(4.0, "dense_trees", {}), std::invalid_argument);
  EXPECT_THROW(Supervisor(shipped(), "forest"), std::invalid_argument);
}

namespace {

const std::string kSmall = R"(sensors:
  gps: {hold_time: 1.0}
  encoder: {hold_time: 1.0}
semantic_states:
  open_field: {unavailable: []}
position_sources: [[gps], [encoder]]
motion_models:
  - {name: wheels, speed: encoder, turn: encoder}
  - {name: gnss, speed: gps, turn: none}
  - {name: none, speed: none, turn: none}
modes:
  - {name: full, all: [gps, encoder], fuse: [gps, encoder], gives: pose}
  - {name: gnss, all: [gps], fuse: [gps], gives: position}
  - {name: dr, all: [encoder], fuse: [encoder], gives: pose}
  - {name: lost, fuse: [], gives: none}
)";

DataFileError loadError(const std::string& text) {
  try {
    SupervisorModel::loadString(text, "bad.yaml");
  } catch (const DataFileError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return DataFileError("", 0, "", "", "");
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

}  // namespace

TEST(SupervisorModel, ValidationErrorsNameFileFieldAndValue) {
  EXPECT_NO_THROW(SupervisorModel::loadString(kSmall, "small.yaml"));
  {
    const auto e = loadError(replaced(kSmall, "all: [encoder]", "all: [odometer]"));
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.field(), "modes[2].all[0]");
    EXPECT_EQ(e.value(), "'odometer'");  // DataNode quotes the value as written
  }
  {
    const auto e = loadError(replaced(kSmall, "gps: {hold_time: 1.0}", "gps: {hold_time: -2}"));
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.field(), "sensors.gps.hold_time");
    EXPECT_EQ(e.value(), "'-2'");  // DataNode quotes the value as written
  }
  {
    // Without the catch-all 'lost' the empty vector has no mode.
    const auto e = loadError(replaced(kSmall, "  - {name: lost, fuse: [], gives: none}\n", ""));
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.field(), "modes");
    EXPECT_NE(e.reason().find("{gps=0, encoder=0}"), std::string::npos) << e.what();
  }
  {
    // 'lost' before 'dr': encoder alone would give no position though it is a source.
    std::string t = replaced(kSmall, "  - {name: lost, fuse: [], gives: none}\n", "");
    t = replaced(t, "  - {name: dr", "  - {name: lost, fuse: [], gives: none}\n  - {name: dr");
    const auto e = loadError(t);
    EXPECT_EQ(e.field(), "modes[2]");
    EXPECT_NE(e.reason().find("{gps=0, encoder=1}"), std::string::npos) << e.what();
  }
  {
    const auto e = loadError(replaced(kSmall, "fuse: [encoder]", "fuse: [encoder, radar]"));
    EXPECT_EQ(e.field(), "modes[2].fuse[1]");
    EXPECT_EQ(e.value(), "'radar'");  // DataNode quotes the value as written
  }
  {
    const auto e = loadError(
        replaced(kSmall, "gives: pose}\n  - {name: gnss", "gives: orientation}\n  - {name: gnss"));
    EXPECT_EQ(e.field(), "modes[0].gives");
    EXPECT_EQ(e.value(), "'orientation'");  // DataNode quotes the value as written
  }
  {
    const auto e = loadError(replaced(kSmall, "unavailable: []", "unavailable: [laser]"));
    EXPECT_EQ(e.field(), "semantic_states.open_field.unavailable[0]");
    EXPECT_EQ(e.value(), "'laser'");  // DataNode quotes the value as written
  }
  {
    // Without the wheel-difference model, 'dr' would claim a pose with no motion model.
    const auto e =
        loadError(replaced(kSmall, "  - {name: wheels, speed: encoder, turn: encoder}\n", ""));
    EXPECT_EQ(e.field(), "modes[2]");
    EXPECT_NE(e.reason().find("motion model is 'none'"), std::string::npos) << e.what();
  }
  {
    const auto e = loadError(replaced(kSmall, "turn: encoder}", "turn: compass}"));
    EXPECT_EQ(e.field(), "motion_models[0].turn");
    EXPECT_EQ(e.value(), "'compass'");
  }
  {
    const auto e = loadError(replaced(kSmall, "  - {name: none, speed: none, turn: none}\n", ""));
    EXPECT_EQ(e.field(), "motion_models");
  }
  {
    const auto e = loadError(replaced(kSmall, "position_sources", "position_source"));
    EXPECT_NE(std::string(e.what()).find("position_source"), std::string::npos);
  }
}

// Every validity vector (2^n) in every semantic state: the motion model of the mode reads
// only sensors the mode fuses (so never an excluded one), and a mode claiming a pose has a
// speed and a turn-rate source.
TEST(Supervisor, EveryValidityVectorPredictsFromFusedSensorsOnly) {
  const SupervisorModel m = shipped();
  const std::size_t n = m.sensors().size();
  ASSERT_EQ(n, 5u);  // gps, gyro, encoder, steering, laser_rows
  std::set<std::string> seen;
  for (const auto& sem : m.semanticStates()) {
    for (unsigned mask = 0; mask < (1u << n); ++mask) {
      Supervisor sup(m, sem.name, 0.0);
      std::vector<SensorDecision> events;
      for (std::size_t i = 0; i < n; ++i)
        if (!(mask & (1u << i))) events.push_back(h1(m.sensors()[i]));
      sup.update(1.0, sem.name, events);
      for (std::size_t i = 0; i < n; ++i)
        ASSERT_EQ(sup.validity()[i], bool(mask & (1u << i))) << m.sensors()[i];
      const MotionModel& mm = sup.motionModel();
      seen.insert(mm.name);
      const auto fused = sup.fusedSensors();
      for (std::size_t s : mm.sensors) {
        EXPECT_TRUE(sup.validity()[s]) << mm.name << " reads excluded " << m.sensors()[s];
        EXPECT_NE(std::find(fused.begin(), fused.end(), m.sensors()[s]), fused.end())
            << mm.name << " in mode " << sup.mode();
      }
      if (sup.modeData().gives == ModeGives::kPose) {
        EXPECT_NE(mm.speed, "none") << sup.mode();
        EXPECT_NE(mm.turn, "none") << sup.mode();
      }
      if (mask == 0) EXPECT_EQ(mm.name, "none");
    }
  }
  // Every model of the file is reachable, the GNSS-velocity ones included.
  for (const auto& mm : m.motionModels()) EXPECT_TRUE(seen.count(mm.name)) << mm.name;
}
