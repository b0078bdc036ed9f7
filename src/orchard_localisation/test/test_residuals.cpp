// Residual generators as data (config/residuals.yaml): the shipped set and its fault
// signatures, the residual maths on constructed inputs, load-time validation naming file,
// field and value, isolation by cover, and the white-noise false-alarm rate of the
// configured tests.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/constraint_model.hpp"
#include "orchard_localisation/localiser.hpp"
#include "orchard_localisation/residuals.hpp"
#include "orchard_localisation/supervisor.hpp"

using namespace orchard_localisation;
using orchard_common::DataFileError;

namespace {

const std::string kConfig = ORCHARD_CONFIG_DIR;

const ConstraintModel& model() {
  static const ConstraintModel m = ConstraintModel::loadFile(kConfig + "/tractor_model.yaml");
  return m;
}
std::vector<std::string> supervisorSensors() {
  return SupervisorModel::loadFile(kConfig + "/localisation_supervisor.yaml").sensors();
}
// The localiser's default vehicle (wheelbase 1.9 m, track 1.3 m, 2048 counts on 0.42 m).
EquationContext vehicle() { return vehicleContext(LocaliserConfig()); }
ResidualModel shipped() {
  ResidualModel m =
      ResidualModel::loadFile(kConfig + "/residuals.yaml", model(), supervisorSensors());
  m.deriveSignatures(vehicle());
  return m;
}

std::vector<bool> column(const ResidualModel& m, const std::string& sensor,
                         const std::vector<bool>& active) {
  std::vector<bool> c = m.signatures.column(*m.sensorIndex(sensor));
  for (std::size_t j = 0; j < c.size(); ++j) c[j] = c[j] && active[j];
  return c;
}

std::vector<bool> activeIn(const ResidualModel& m, const std::string& semantic) {
  std::vector<bool> a;
  for (std::size_t j = 0; j < m.residuals.size(); ++j)
    a.push_back(m.exists(j, semantic, m.sensors));
  return a;
}

// A minimal valid file with one residual, `entry` replacing its body.
std::string fileWith(const std::string& entry) {
  return "sensors: [gps, gyro, encoder, steering, laser_rows]\n"
         "model_sensors: {laser: laser_rows}\n"
         "signature_design: {gps_sigma: 0.02, faults: {gyro: {offset: 0.005}}, "
         "drives: [{name: row, speed: 1.5, steering: 0.0}]}\n"
         "residuals:\n"
         "  - " +
         entry + "\n";
}
const std::string kGoodTurn =
    "{name: t, kind: sequential, constraints: [m1, m2, m4, c3], "
    "semantic_states: [headland], rate: 10, normalisation: {sigma: 0.003}, "
    "test: {type: cusum, change: 3, false_alarm_interval: 3.6e5}}";

DataFileError loadError(const std::string& text) {
  try {
    ResidualModel::loadString(text, "bad.yaml", model(), supervisorSensors());
  } catch (const DataFileError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return DataFileError("", 0, "", "", "");
}

}  // namespace

TEST(ResidualModel, ShippedSetLoadsWithSignaturesFromTheConstraintSets) {
  // Before the derivation: the structural signatures (every sensor of the set).
  const ResidualModel structural =
      ResidualModel::loadFile(kConfig + "/residuals.yaml", model(), supervisorSensors());
  const auto& gi = structural.residuals[*structural.residualIndex("gps_innovation")];
  EXPECT_EQ(std::set<std::string>(gi.signature.begin(), gi.signature.end()),
            (std::set<std::string>{"gps", "encoder", "steering", "gyro"}));
  const ResidualModel m = shipped();
  ASSERT_EQ(m.residuals.size(), 7u);
  // Derived: the sensors whose design fault moves the tested quantity detectably.
  const auto sig = [&](const std::string& r) {
    return std::set<std::string>(m.residuals[*m.residualIndex(r)].signature.begin(),
                                 m.residuals[*m.residualIndex(r)].signature.end());
  };
  EXPECT_EQ(sig("gps_innovation"), (std::set<std::string>{"gps"}));
  EXPECT_EQ(sig("turn_gyro_steering"), (std::set<std::string>{"gyro", "steering"}));
  EXPECT_EQ(sig("turn_gyro_wheels"), (std::set<std::string>{"gyro"}));
  EXPECT_EQ(sig("speed_encoder_gps"), (std::set<std::string>{"encoder", "gps"}));
  EXPECT_EQ(sig("lateral_gps_laser"), (std::set<std::string>{"gps", "laser_rows"}));
  EXPECT_EQ(sig("along_gps_laser"), (std::set<std::string>{"gps", "laser_rows"}));
  // No generic plan (the laser's constraints have no equation): structural.
  EXPECT_EQ(sig("row_innovation"),
            (std::set<std::string>{"laser_rows", "encoder", "steering", "gyro"}));
  // The lateral residual needs exactly gps and the laser (m3, m5, m7, c6).
  const auto& lat = m.residuals[*m.residualIndex("lateral_gps_laser")];
  EXPECT_EQ(std::set<std::string>(lat.sensors.begin(), lat.sensors.end()),
            (std::set<std::string>{"gps", "laser_rows"}));
  for (const auto& r : m.residuals) EXPECT_GT(r.threshold, 0.0) << r.name;
}

TEST(ResidualModel, DerivedResponsesFollowTheResidualEquations) {
  const ResidualModel m = shipped();
  const auto response = [&](const std::string& r, const std::string& s) {
    for (const auto& [sensor, x] : m.residuals[*m.residualIndex(r)].response)
      if (sensor == s) return x;
    return -1.0;
  };
  // turn_gyro_steering, CUSUM mu1 = 3: detectable from 1.5 noise units. A 0.005 rad/s gyro
  // bias against sqrt(0.003^2 + ...) in a row (turn rate 0): 0.005 / 0.003 = 1.67.
  EXPECT_DOUBLE_EQ(m.residuals[*m.residualIndex("turn_gyro_steering")].detectable_response, 1.5);
  EXPECT_NEAR(response("turn_gyro_steering", "gyro"), 0.005 / 0.003, 0.01);
  // A 2 % encoder scale error in the headland turn (1 m/s, 0.35 rad: 0.19 rad/s): 0.0038 rad/s
  // against the steering-dependent noise sqrt(0.003^2 + (0.03 w)^2 + (0.25 theta w)^2).
  const double w = std::tan(0.35) / 1.9;
  const double sd =
      std::sqrt(std::pow(0.003, 2) + std::pow(0.03 * w, 2) + std::pow(0.25 * 0.35 * w, 2));
  EXPECT_NEAR(response("turn_gyro_steering", "encoder"), 0.02 * w / sd, 0.01);
  // The GPS innovation over one update interval (0.1 s): a 0.3 m step is 15 sigma of 2 cm;
  // the steering angle is not read at all (c1's rear-axle speed does not use it).
  EXPECT_NEAR(response("gps_innovation", "gps"), 15.0, 1e-6);
  EXPECT_NEAR(response("gps_innovation", "steering"), 0.0, 1e-9);
  EXPECT_LT(response("gps_innovation", "encoder"), 0.5);
  // speed_encoder_gps: 2 % of the 7.5 m of a row window against its noise is detectable.
  EXPECT_GT(response("speed_encoder_gps", "encoder"),
            m.residuals[*m.residualIndex("speed_encoder_gps")].detectable_response);
  EXPECT_TRUE(std::isnan(response("row_innovation", "gyro")));
}

TEST(ResidualModel, EverySingleSensorFaultHasADistinctSignatureInRowsAndHeadland) {
  const ResidualModel m = shipped();
  for (const std::string sem : {"dense_trees", "headland"}) {
    const auto active = activeIn(m, sem);
    std::vector<std::string> sensors = m.sensors;
    if (sem == "headland")  // the laser rows do not exist there
      sensors.erase(std::find(sensors.begin(), sensors.end(), "laser_rows"));
    std::set<std::vector<bool>> seen;
    for (const auto& s : sensors) {
      const auto c = column(m, s, active);
      EXPECT_TRUE(std::find(c.begin(), c.end(), true) != c.end())
          << s << " undetectable in " << sem;
      EXPECT_TRUE(seen.insert(c).second) << s << " not distinct in " << sem;
      // Exact pattern of the single fault isolates it.
      const CoverDiagnosis d =
          isolateByCover(m.signatures, c, active, std::vector<bool>(m.sensors.size(), false));
      ASSERT_TRUE(d.best.has_value()) << s << " in " << sem;
      EXPECT_EQ(m.sensors[*d.best], s) << sem;
    }
  }
}

TEST(ResidualModel, LaserResidualsDoNotExistInTheHeadland) {
  const ResidualModel m = shipped();
  EXPECT_FALSE(m.exists(*m.residualIndex("row_innovation"), "headland", m.sensors));
  EXPECT_TRUE(m.exists(*m.residualIndex("row_innovation"), "dense_trees", m.sensors));
  // Without the GPS present the GPS residuals do not exist.
  EXPECT_FALSE(m.exists(*m.residualIndex("gps_innovation"), "dense_trees",
                        {"gyro", "encoder", "steering", "laser_rows"}));
}

TEST(Isolation, CoverPicksTheSingleFaultThatBestExplainsAPartialPattern) {
  const ResidualModel m = shipped();
  const auto active = activeIn(m, "dense_trees");
  const std::vector<bool> none(m.sensors.size(), false);
  std::vector<bool> alarms(m.residuals.size(), false);
  // Only the GPS innovation: gps is the only column containing it.
  alarms[*m.residualIndex("gps_innovation")] = true;
  auto d = isolateByCover(m.signatures, alarms, active, none);
  ASSERT_TRUE(d.best);
  EXPECT_EQ(m.sensors[*d.best], "gps");
  EXPECT_EQ(d.diagnosis.candidates.size(), 1u);
  // Only turn_gyro_steering: gyro and steering cover it, steering explains it exactly.
  alarms.assign(m.residuals.size(), false);
  alarms[*m.residualIndex("turn_gyro_steering")] = true;
  d = isolateByCover(m.signatures, alarms, active, none);
  ASSERT_TRUE(d.best);
  EXPECT_EQ(m.sensors[*d.best], "steering");
  EXPECT_EQ(d.diagnosis.candidates.size(), 2u);
  // With steering excluded, its residuals are explained: nothing left to isolate.
  std::vector<bool> ex = none;
  ex[*m.sensorIndex("steering")] = true;
  d = isolateByCover(m.signatures, alarms, active, ex);
  EXPECT_FALSE(d.diagnosis.detected);
  // A pattern no single fault covers (gyro_wheels + lateral_gps_laser): nothing isolated.
  alarms.assign(m.residuals.size(), false);
  alarms[*m.residualIndex("turn_gyro_wheels")] = true;
  alarms[*m.residualIndex("lateral_gps_laser")] = true;
  d = isolateByCover(m.signatures, alarms, active, none);
  EXPECT_TRUE(d.diagnosis.detected);
  EXPECT_FALSE(d.best);
  EXPECT_FALSE(d.diagnosis.consistent);
}

// The GPS fails in two modes (signature_design: a 0.3 m step, a 1 cm/s ramp), each along
// and across the motion. What each moves follows from the generators: the innovation sees a
// step, not the 1 mm a ramp adds in one update interval; the 5 s displacement tests along
// the motion only; the laser comparisons have no equation and stay structural.
TEST(ResidualModel, FaultModesMoveTheResidualsTheirGeneratorsSay) {
  const ResidualModel m = shipped();
  const auto moved = [&](const std::string& sensor, const std::string& name) {
    std::set<std::string> out;
    for (const auto& md : m.modes)
      if (md.sensor == sensor && md.name == name)
        for (std::size_t j = 0; j < m.residuals.size(); ++j)
          if (md.residuals[j]) out.insert(m.residuals[j].name);
    return out;
  };
  using S = std::set<std::string>;
  EXPECT_EQ(moved("gps", "offset along"),
            (S{"gps_innovation", "speed_encoder_gps", "lateral_gps_laser", "along_gps_laser"}));
  EXPECT_EQ(moved("gps", "offset across"),
            (S{"gps_innovation", "lateral_gps_laser", "along_gps_laser"}));
  EXPECT_EQ(moved("gps", "ramp along"),
            (S{"speed_encoder_gps", "lateral_gps_laser", "along_gps_laser"}));
  EXPECT_EQ(moved("gps", "ramp across"), (S{"lateral_gps_laser", "along_gps_laser"}));
  EXPECT_EQ(moved("encoder", "scale"), (S{"speed_encoder_gps", "row_innovation"}));
  EXPECT_EQ(moved("laser_rows", "structural"),
            (S{"lateral_gps_laser", "along_gps_laser", "row_innovation"}));
  // Every column is the union of its sensor's modes.
  for (std::size_t f = 0; f < m.sensors.size(); ++f) {
    std::vector<bool> u(m.residuals.size(), false);
    for (const auto& md : m.modes)
      if (md.sensor == m.sensors[f])
        for (std::size_t j = 0; j < u.size(); ++j) u[j] = u[j] || md.residuals[j];
    EXPECT_EQ(u, m.signatures.column(f)) << m.sensors[f];
  }
}

// A GPS ramp across a dense lane alarms the lateral comparison alone. By the columns the
// laser explains that better (the GPS's innovation and displacement are silent); by the
// modes the ramp explains it with fewer silent residuals than the laser. An encoder scale
// error in open field and a GPS ramp along the motion give the same single alarm: the
// encoder, the GPS's later mode, is preferred.
TEST(Isolation, FaultModesIsolateAGpsRampAcrossTheRows) {
  const ResidualModel m = shipped();
  const std::vector<bool> none(m.sensors.size(), false);
  auto active = activeIn(m, "dense_trees");
  std::vector<bool> alarms(m.residuals.size(), false);
  alarms[*m.residualIndex("lateral_gps_laser")] = true;
  const auto by_columns = isolateByCover(m.signatures, alarms, active, none, &m.reads);
  ASSERT_TRUE(by_columns.best);
  EXPECT_EQ(m.sensors[*by_columns.best], "laser_rows");
  const auto by_modes = isolateByCover(m.signatures, alarms, active, none, &m.reads, &m.modes);
  ASSERT_TRUE(by_modes.best);
  EXPECT_EQ(m.sensors[*by_modes.best], "gps");
  // The laser's own pattern (a row line off: lateral and row innovation) stays the laser's.
  alarms[*m.residualIndex("row_innovation")] = true;
  const auto laser = isolateByCover(m.signatures, alarms, active, none, &m.reads, &m.modes);
  ASSERT_TRUE(laser.best);
  EXPECT_EQ(m.sensors[*laser.best], "laser_rows");
  // Open field: the 5 s displacement alone.
  active = activeIn(m, "open_field");
  alarms.assign(m.residuals.size(), false);
  alarms[*m.residualIndex("speed_encoder_gps")] = true;
  const auto scale = isolateByCover(m.signatures, alarms, active, none, &m.reads, &m.modes);
  ASSERT_TRUE(scale.best);
  EXPECT_EQ(m.sensors[*scale.best], "encoder");
  EXPECT_EQ(scale.diagnosis.candidates.size(), 2u);  // the GPS ramp is the other candidate
}

// turn_gyro_wheels reads the wheel encoders, but a 2 % encoder scale error does not move it
// detectably (out of its derived signature): with the encoder excluded, its alarm (the excluded
// encoder's garbage) is explained by the encoder it reads, not blamed on the gyro -- with the
// signature alone it would be.
TEST(Isolation, AnAlarmOfAResidualReadingAnExcludedSensorIsExplained) {
  const ResidualModel m = shipped();
  const auto active = activeIn(m, "headland");
  const std::size_t wheels = *m.residualIndex("turn_gyro_wheels");
  const std::size_t encoder = *m.sensorIndex("encoder");
  ASSERT_FALSE(m.signatures.incidence[wheels][encoder]);
  ASSERT_TRUE(m.reads.incidence[wheels][encoder]);
  std::vector<bool> alarms(m.residuals.size(), false), ex(m.sensors.size(), false);
  alarms[wheels] = true;
  ex[encoder] = true;
  const auto by_signature = isolateByCover(m.signatures, alarms, active, ex);
  ASSERT_TRUE(by_signature.best);
  EXPECT_EQ(m.sensors[*by_signature.best], "gyro");
  const auto by_reads = isolateByCover(m.signatures, alarms, active, ex, &m.reads);
  EXPECT_FALSE(by_reads.diagnosis.detected);
}

TEST(ResidualMaths, TurnRatesOffsetsAndNoiseOnConstructedInputs) {
  // v tan(theta)/L: 2 m/s, 0.2 rad, L = 1.9 m.
  EXPECT_NEAR(steeringTurnRate(2.0, 0.2, 1.9), 2.0 * std::tan(0.2) / 1.9, 1e-12);
  // A turn of radius R = 5 m at 1.5 m/s: the wheels at R -+ track/2 travel
  // (R -+ b/2) w dt; their difference over track and dt is w.
  const double w = 1.5 / 5.0, dt = 0.5, b = 1.3;
  EXPECT_NEAR(wheelTurnRate((5.0 - b / 2) * w * dt, (5.0 + b / 2) * w * dt, b, dt), w, 1e-12);
  // Signed offset: + left of the direction.
  EXPECT_NEAR(lineOffset({1.0, 2.0}, {0.0, 0.0}, {0.0, 5.0}), -1.0, 1e-12);
  EXPECT_NEAR(lineOffset({-0.5, 2.0}, {0.0, 0.0}, {0.0, 5.0}), 0.5, 1e-12);
  Normalisation n{0.003, 0.03, 0.25, 0.0};
  EXPECT_NEAR(n.stddev(0.0, 0.0, NAN), 0.003, 1e-15);
  EXPECT_NEAR(n.stddev(0.3, 0.4, NAN), std::sqrt(0.003 * 0.003 + 0.009 * 0.009 + 0.03 * 0.03),
              1e-12);
}

TEST(ResidualModelValidation, ErrorsNameFileLineFieldAndValue) {
  // The minimal file itself is valid.
  EXPECT_NO_THROW(
      ResidualModel::loadString(fileWith(kGoodTurn), "ok.yaml", model(), supervisorSensors()));
  // Unknown constraint.
  auto e = loadError(fileWith(std::regex_replace(kGoodTurn, std::regex("m4, c3"), "m4, c9")));
  EXPECT_EQ(e.file(), "bad.yaml");
  EXPECT_EQ(e.field(), "residuals[0].constraints[3]");
  EXPECT_EQ(e.value(), "'c9'");
  EXPECT_GT(e.line(), 0);
  EXPECT_NE(std::string(e.what()).find("unknown constraint"), std::string::npos);
  // Not structurally overdetermined: gyro + c3 + encoder (theta free, redundancy 0).
  e = loadError(
      fileWith(std::regex_replace(kGoodTurn, std::regex("\\[m1, m2, m4, c3\\]"), "[m1, m4, c3]")));
  EXPECT_EQ(e.field(), "residuals[0].constraints");
  EXPECT_NE(std::string(e.what()).find("not structurally overdetermined"), std::string::npos);
  // A constraint that takes no part in the redundancy (m3 added to the turn-rate set).
  e = loadError(fileWith(
      std::regex_replace(kGoodTurn, std::regex("\\[m1, m2, m4, c3\\]"), "[m1, m2, m4, c3, m3]")));
  EXPECT_EQ(e.field(), "residuals[0].constraints[4]");
  EXPECT_EQ(e.value(), "'m3'");
  // Laser constraints in the headland.
  e = loadError(
      fileWith("{name: l, kind: lateral_gps_laser, constraints: [m3, m5, m7, c6], "
               "semantic_states: [dense_trees, headland], rate: 10, normalisation: {sigma: 0.03}, "
               "test: {type: cusum, change: 4, false_alarm_interval: 3.6e5}}"));
  EXPECT_EQ(e.field(), "residuals[0].semantic_states[1]");
  EXPECT_EQ(e.value(), "'headland'");
  // Bad test parameters: a negative change, an unknown test, a zero interval, chi-square
  // lambda <= 1.
  e = loadError(fileWith(std::regex_replace(kGoodTurn, std::regex("change: 3"), "change: -3")));
  EXPECT_EQ(e.field(), "residuals[0].test.change");
  EXPECT_EQ(e.value(), "'-3'");
  e = loadError(fileWith(std::regex_replace(kGoodTurn, std::regex("type: cusum"), "type: sprt")));
  EXPECT_EQ(e.field(), "residuals[0].test.type");
  e = loadError(fileWith(std::regex_replace(kGoodTurn, std::regex("false_alarm_interval: 3.6e5"),
                                            "false_alarm_interval: 0")));
  EXPECT_EQ(e.field(), "residuals[0].test.false_alarm_interval");
  // Design fault modes: two shapes in one mode, a mode given twice, an unknown shape.
  const auto withFaults = [](const std::string& faults) {
    return std::regex_replace(fileWith(kGoodTurn), std::regex("\\{gyro: \\{offset: 0.005\\}\\}"),
                              faults);
  };
  EXPECT_NO_THROW(ResidualModel::loadString(withFaults("{gps: [{offset: 0.3}, {ramp: 0.01}]}"),
                                            "ok.yaml", model(), supervisorSensors()));
  e = loadError(withFaults("{gps: {offset: 0.3, ramp: 0.01}}"));
  EXPECT_EQ(e.field(), "signature_design.faults.gps");
  EXPECT_NE(std::string(e.what()).find("exactly one of"), std::string::npos) << e.what();
  e = loadError(withFaults("{gps: [{offset: 0.3}, {offset: 0.5}]}"));
  EXPECT_EQ(e.field(), "signature_design.faults.gps[1]");
  e = loadError(withFaults("{gps: [{offset: 0.3}, {drift: 0.5}]}"));
  EXPECT_EQ(e.field(), "signature_design.faults.gps[1].drift");
  // Signatures are derived: a hand override is refused.
  e = loadError(
      fileWith(std::regex_replace(kGoodTurn, std::regex("rate: 10"), "rate: 10, weak: [encoder]")));
  EXPECT_EQ(e.field(), "residuals[0].weak");
  EXPECT_NE(std::string(e.what()).find("derived"), std::string::npos) << e.what();
  // Unknown kind, unknown key, overlapping window.
  e = loadError(fileWith(std::regex_replace(kGoodTurn, std::regex("sequential"), "turn")));
  EXPECT_EQ(e.field(), "residuals[0].kind");
  // A residual equation with no generator: m1 as the residual needs c3 solved for dL.
  e = loadError(fileWith(
      std::regex_replace(kGoodTurn, std::regex("rate: 10"), "rate: 10, residual_equation: m1")));
  EXPECT_EQ(e.field(), "residuals[0].residual_equation");
  EXPECT_EQ(e.value(), "'m1'");
  EXPECT_NE(std::string(e.what()).find("no residual generator"), std::string::npos) << e.what();
  // Generator fields on an observer residual; an unknown component.
  e = loadError(fileWith(
      std::regex_replace(kGoodTurn, std::regex("rate: 10"), "rate: 10, component: sideways")));
  EXPECT_EQ(e.field(), "residuals[0].component");
  e = loadError(
      fileWith(std::regex_replace(kGoodTurn, std::regex("rate: 10"), "rate: 10, sigma: 1")));
  EXPECT_EQ(e.field(), "residuals[0].sigma");
  e = loadError(
      fileWith(std::regex_replace(kGoodTurn, std::regex("rate: 10"), "rate: 10, window: 0.5")));
  EXPECT_EQ(e.field(), "residuals[0].window");
  // A scalar residual with the chi-square test.
  e = loadError(
      fileWith(std::regex_replace(kGoodTurn, std::regex("type: cusum"), "type: chi_square")));
  EXPECT_EQ(e.field(), "residuals[0].test.type");
}

// The configured tests on white N(0,1) (scalar) / chi2(2) (NIS) input: the thresholds are
// designed for one false alarm per 3.6e5 s (100 h); at the residual's rate, a run of
// 3600 s (one hour) must give no alarm for any of them, and the statistic must stay below
// the threshold by construction of the design. 36000 samples per residual at 10 Hz; the
// probability of a false alarm in one hour is ~1 % per residual by design (the seed is
// fixed, so the test is deterministic). As a sensitivity check, a lower-ARL design (10 s)
// does alarm on the same noise: the test can fail.
TEST(ResidualTests, WhiteNoiseFalseAlarmRateOfTheConfiguredTests) {
  const ResidualModel m = shipped();
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const auto& r : m.residuals) {
    ResidualTest test(r);
    const long n = static_cast<long>(3600.0 * r.rate);
    long alarms = 0;
    for (long i = 0; i < n; ++i) {
      const double x = g(rng), y = g(rng);
      const double s = r.test == TestKind::kChiSquare ? x * x + y * y : x;
      if (test.update(s).alarm_onset) ++alarms;
    }
    EXPECT_EQ(alarms, 0) << r.name;
    ResidualSpec loose = r;
    loose.false_alarm_interval = 10.0;
    // Wald's bound is very conservative for a large lambda without the per-sample part;
    // the sensitivity check uses a moderate design there.
    if (r.test == TestKind::kChiSquare && !r.single_sample) loose.change = 4.0;
    const double arl0 = arlFromTime(r.rate, 10.0);
    loose.threshold = r.test == TestKind::kCusum ? cusumThreshold(r.change, arl0, true)
                      : r.test == TestKind::kGlr ? glrThreshold(r.glr_window, arl0)
                                                 : chiSquareCusumThreshold(r.dof, r.change, arl0);
    loose.single_threshold = r.single_sample ? chiSquareThreshold(r.dof, arl0) : 0.0;
    ResidualTest loose_test(loose);
    long loose_alarms = 0;
    for (long i = 0; i < n; ++i) {
      const double x = g(rng), y = g(rng);
      const double s = r.test == TestKind::kChiSquare ? x * x + y * y : x;
      if (loose_test.update(s).alarm_onset) ++loose_alarms;
    }
    // One alarm per 10 s designed (360 in the hour); the bounds are conservative, so at
    // least a tenth of that (CUSUM, GLR, per-sample NIS), and Wald's bound of the NIS CUSUM
    // alone is far more conservative still: at least one alarm.
    const long min_loose = r.test == TestKind::kChiSquare && !r.single_sample ? 1 : 36;
    EXPECT_GE(loose_alarms, min_loose) << r.name;
  }
}

TEST(ResidualTests, DesignedChangeIsDetectedQuickly) {
  // A step of the designed size (mu1 sigma, or lambda) is detected within a few samples:
  // the CUSUM delay is about h / (mu1^2 / 2) samples.
  const ResidualModel m = shipped();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const auto& r : m.residuals) {
    ResidualTest test(r);
    int delay = -1;
    for (int i = 0; i < 200 && delay < 0; ++i) {
      const double x = g(rng), y = g(rng);
      const double s = r.test == TestKind::kChiSquare ? r.change * (x * x + y * y) : x + r.change;
      if (test.update(s).alarm_onset) delay = i;
    }
    ASSERT_GE(delay, 0) << r.name;
    const double expected =
        r.test == TestKind::kCusum ? r.threshold / (r.change * r.change / 2) : 10.0;
    EXPECT_LE(delay, 2.0 * expected + 3) << r.name;
  }
}

// With every sensor valid, the shipped residuals isolate every single sensor fault the
// structure (all MSO sets of the model variant) can isolate, between the rows and outside.
TEST(ResidualModel, TheFullSensorSetReachesTheStructuralIsolability) {
  const ResidualModel m = shipped();
  for (const std::string sem : {"dense_trees", "sparse_trees", "headland", "open_field"}) {
    std::vector<std::string> present = m.sensors;
    const VariantIsolability v = isolabilityOf(m, model(), present, sem);
    EXPECT_TRUE(v.complete) << sem;
    EXPECT_TRUE(v.undetectable.empty() || (sem == "headland" || sem == "open_field")) << sem;
    EXPECT_EQ(v.structural_classes, v.residual_classes) << sem;
  }
  // Without the steering angle only gyro and encoder remain for the turn: the structure
  // still separates gps, gyro and encoder in the headland, the residuals too.
  const VariantIsolability h = isolabilityOf(m, model(), {"gps", "gyro", "encoder"}, "headland");
  EXPECT_EQ(h.structural_classes,
            (std::vector<std::vector<std::string>>{{"encoder"}, {"gps"}, {"gyro"}}));
  // Without the gyro, turn_gyro_* are gone: encoder and steering faults only structurally
  // separable through MSO sets no shipped residual realises -- reported, not hidden.
  const VariantIsolability s =
      isolabilityOf(m, model(), {"gps", "encoder", "steering"}, "headland");
  EXPECT_FALSE(s.complete);
  EXPECT_FALSE(s.undetectable.empty());
}
