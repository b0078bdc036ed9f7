// Localisation benchmark (issue 5), ROS-free: runs orchard_sim::Simulation open loop
// in-process and feeds the SAME sensor stream to the three localiser variants (supervised,
// unsupervised, gated); truth from Simulation::truth(). Prints a table and writes JSON.
//
//   evaluate_localisation [--scenario FILE]... | [--suite quick|full] [--seed N]
//                         [--duration S] [--json OUT] [--progress] [--gps-artifacts]
//                         [--only NAME] [--trace] [--history S]
// --history S: the localiser's filter history for late inputs (default its own, 2 s; 0 =
// none), to measure what keeping it costs (in-process every input comes in order).
// --trace (diagnostics, stderr): one line per second of the supervised variant (truth,
// estimate, label, mode, rows, GPS quality, alarms), its row features against the truth
// ("n" inliers/returns/trees), and at the end the row-feature calibration figures (offset
// shortfall mean/std, heading RMS per canopy radius: where row_canopy_depth_factor and the
// noise floors come from);
// ORCHARD_TRACE_FROM / ORCHARD_TRACE_TO (s) print every residual at every truth tick.
//
// Suites: "full" = the fault-free default orchard (scenarios/fault_free.yaml) with seeds
// 1..6 x 600 s (one simulated hour) + one scenario per single fault, generated in code from
// scenarios/fault_free.yaml (faults placed in the first dense lane d01|d02, 0-67 s on the
// default route, under the canopy; a 2 cm/s GPS ramp and a 0.3 m step among them, which a
// Mahalanobis gate does not see); "quick" = 120 s fault-free + the 2 m GPS step.
// The simulator's unscripted GPS artifacts on leaving the canopy (GpsParams::
// artifact_rate_per_exit) are off unless --gps-artifacts: they are faults without a fault
// window, and the fault-free false-alarm figure is meant for a fault-free run.
//
// Metrics per variant: lateral RMSE (m, perpendicular to the lane, while the truth label is
// dense_trees/sparse_trees/end_of_row and outside fault windows), heading RMSE, the worst
// lateral error in each fault window (+2 s), the detection delay of each fault (first alarm
// of a residual, or data check, whose signature contains the faulty sensor), false alarms
// per hour outside the fault windows (+5 s margin), isolation (the sensors excluded during
// the window are exactly the faulty one), and the localiser's cost (time per scan, per
// second of data).
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "orchard_common/geometry.hpp"
#include "orchard_localisation/localiser.hpp"
#include "orchard_localisation/residuals.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_sim/scenario.hpp"
#include "orchard_sim/simulation.hpp"

namespace ol = orchard_localisation;
namespace os = orchard_sim;

namespace {

const std::string kRepo = ORCHARD_REPO_DIR;
std::map<double, std::array<double, 6>> g_stats;
// --trace: the trees' bearings against the truth per canopy radius: n, sum err, sum err^2,
// sum z^2 (z = err / reported sd), n |z| > 3, sum along-row error of the truth (m).
std::map<double, std::array<double, 6>> g_tree_stats;
double g_history = -1.0;  // --history S: the localiser's filter history (cost comparison)
constexpr double kWindowAfter = 2.0;  // s after a fault for the worst error
constexpr double kFalseMargin = 5.0;  // s after a fault before alarms count as false
constexpr int kVariants = 3;
const ol::FusionVariant kVariantList[kVariants] = {
    ol::FusionVariant::kSupervised, ol::FusionVariant::kUnsupervised, ol::FusionVariant::kGated};

struct Options {
  std::vector<std::string> scenarios;
  std::string suite;
  long seed = -1;
  double duration = -1.0;
  std::string json;
  bool progress = false;
  bool artifacts = false;
  bool trace = false;
  std::string only;
  int count = 27;
};

struct Job {
  std::string name;
  os::Scenario scenario;
  std::vector<std::string> labels;  ///< per fault: its kind in the summary ("" = sensor_type)
};

std::string modelSensor(const std::string& sim_sensor) {
  return sim_sensor == "laser" ? "laser_rows" : sim_sensor;
}

struct FaultResult {
  std::string sensor, type;
  double start = 0, end = 0;
  double worst_lateral = 0.0;
  double detection_delay = -1.0;  // -1: missed
  std::set<std::string> excluded;
  bool isolable = true;
  /// Its sensor excluded, and only it (a single fault isolated).
  bool excludedAlone() const { return excluded == std::set<std::string>{modelSensor(sensor)}; }
};

struct VariantResult {
  double lat_sq = 0.0;
  long lat_n = 0;
  double head_sq = 0.0;
  long head_n = 0;
  double worst_lateral_rows = 0.0;
  long invalid = 0, samples = 0;
  std::vector<FaultResult> faults;
  long false_alarms = 0;
  std::map<std::string, long> false_by_residual;
  long false_exclusions = 0;
  double outside_time = 0.0;
  double cpu = 0.0;  // s in the localiser
  long scans = 0;
  std::vector<bool> prev_alarm;
  std::vector<bool> prev_valid;
  double along_sq = 0.0;  // along the lane, in rows
  // Consistency of the position covariance (all samples outside fault windows): NEES
  // e' P^-1 e of the 2-D position (mean 2 if consistent) and how often it exceeds the 99 %
  // quantile of chi-square(2), 9.21 (1 % if consistent).
  double nees_sum = 0.0;
  long nees_n = 0, nees_out = 0;
  double lat_rmse() const { return lat_n ? std::sqrt(lat_sq / lat_n) : NAN; }
  double along_rmse() const { return lat_n ? std::sqrt(along_sq / lat_n) : NAN; }
  double nees_mean() const { return nees_n ? nees_sum / nees_n : NAN; }
  double nees_outside() const { return nees_n ? double(nees_out) / nees_n : NAN; }
  double head_rmse() const { return head_n ? std::sqrt(head_sq / head_n) : NAN; }
};

struct RunResult {
  std::string name;
  double sim_time = 0.0, wall = 0.0;
  VariantResult v[kVariants];
};

ol::LocaliserConfig baseConfig(ol::FusionVariant v) {
  ol::LocaliserConfig c;
  c.variant = v;
  const std::string cfg = kRepo + "/src/orchard_localisation/config/";
  c.constraint_model_file = cfg + "tractor_model.yaml";
  c.supervisor_file = cfg + "localisation_supervisor.yaml";
  c.residuals_file = cfg + "residuals.yaml";
  c.reorder_delay = 0.0;  // in-process: every input arrives in order
  if (g_history >= 0.0) c.history_length = g_history;
  // Calibration (orchard_drivers OdometryParameters from tools/calibrate_odometry on the
  // simulated tractor): the 1 % base slip makes the encoders indicate 1/0.99 of the ground
  // distance; the gyro's constant bias is 0.001 rad/s (sensors.hpp OdometryParams).
  c.encoder_scale = 1.0 / 0.99;
  c.gyro_bias = 0.001;
  // Process noise from the simulator (sensors.hpp, tractor.hpp): gyro 0.002 rad/s white at
  // 100 Hz -> 0.0002 rad/sqrt(s); bias random walk 1e-4 rad/s/sqrt(s); slip jitter 0.5 %
  // and turn-dependent slip -> ~2 cm/sqrt(m).
  c.ekf.gyro_noise_density = 0.0002;
  c.ekf.gyro_bias_walk = 0.0001;
  c.ekf.sigma_distance = 0.02;
  c.ekf.sigma_steering = 0.005;
  // Row features: the localiser's defaults (localiserRowParams()).
  return c;
}

/// The lane's direction at the true pose (the true heading outside lanes).
Eigen::Vector2d laneDirection(const orchard_map::OrchardMap& map, const os::TractorState& truth) {
  if (auto lane = map.laneAt({truth.x, truth.y}, truth.yaw))
    return map.lanes()[lane->index].direction();
  return {std::cos(truth.yaw), std::sin(truth.yaw)};
}

/// Position error across (lateral) and along the lane, m (absolute values).
double lateralError(const orchard_map::OrchardMap& map, const os::TractorState& truth,
                    const Eigen::Vector3d& est) {
  const Eigen::Vector2d dir = laneDirection(map, truth);
  const Eigen::Vector2d e(est.x() - truth.x, est.y() - truth.y);
  return std::abs(dir.x() * e.y() - dir.y() * e.x());
}
double alongError(const orchard_map::OrchardMap& map, const os::TractorState& truth,
                  const Eigen::Vector3d& est) {
  return std::abs(
      laneDirection(map, truth).dot(Eigen::Vector2d(est.x() - truth.x, est.y() - truth.y)));
}

RunResult runJob(const Job& job, const Options& opt) {
  RunResult res;
  res.name = job.name;
  const auto wall0 = std::chrono::steady_clock::now();
  auto map = std::make_shared<const orchard_map::OrchardMap>(
      orchard_map::OrchardMap::loadFile(job.scenario.map_file));
  os::SimulationParams params;
  if (!opt.artifacts) params.gps.artifact_rate_per_exit = 0.0;
  os::Simulation sim(job.scenario, map, params, true);
  std::vector<ol::Localiser> locs;
  for (auto v : kVariantList) locs.emplace_back(map, baseConfig(v));
  const ol::ResidualModel& rm = locs[0].residualModel();
  const std::size_t nres = locs[0].residuals().size();
  for (int i = 0; i < kVariants; ++i) {
    res.v[i].prev_alarm.assign(nres, false);
    res.v[i].prev_valid.assign(rm.sensors.size(), true);
    for (const auto& f : job.scenario.faults) {
      FaultResult fr;
      fr.sensor = f.sensor;
      fr.type = f.type;
      fr.start = f.start;
      fr.end = f.start + f.duration;
      fr.isolable = f.sensor != "stereo";
      res.v[i].faults.push_back(fr);
    }
  }
  // Residual name -> sensors it implicates (signature, or the data check's sensor).
  std::vector<std::set<std::string>> implicates(nres);
  for (std::size_t j = 0; j < rm.residuals.size(); ++j)
    implicates[j] =
        std::set<std::string>(rm.residuals[j].signature.begin(), rm.residuals[j].signature.end());
  for (std::size_t k = 0; k < rm.data_timeouts.size(); ++k)
    implicates[rm.residuals.size() + k] = {rm.data_timeouts[k].first};

  const double laser_max = params.laser.max_range;
  double next_progress = 60.0;
  int last_quality = -1;
  std::string semantic[kVariants] = {"open_field", "open_field", "open_field"};
  while (!sim.finished()) {
    const os::SimOutputs& out = sim.step();
    const double t = out.t;
    for (int i = 0; i < kVariants; ++i) {
      ol::Localiser& loc = locs[i];
      const auto c0 = std::chrono::steady_clock::now();
      if (out.gyro && out.gyro->valid) loc.addGyro(out.gyro->stamp, out.gyro->yaw_rate);
      if (out.steering && out.steering->valid)
        loc.addSteering(out.steering->stamp, out.steering->angle);
      if (out.encoders)
        loc.addEncoders(out.encoders->stamp, out.encoders->left, out.encoders->right);
      if (out.gps && out.gps->valid) {
        const auto& g = *out.gps;
        last_quality = g.quality;
        Eigen::Matrix2d cov = Eigen::Matrix2d::Identity() * 100.0;
        if (std::isfinite(g.sigma_east) && std::isfinite(g.sigma_north))
          cov = Eigen::Vector2d(g.sigma_east * g.sigma_east, g.sigma_north * g.sigma_north)
                    .asDiagonal();
        loc.addGps(g.stamp, g.position, cov, g.quality);
      }
      if (out.laser) {
        ol::LaserScan2D s;
        s.angle_min = out.laser->angle_min;
        s.angle_increment = out.laser->angle_increment;
        s.range_min = 0.05;
        s.range_max = laser_max;
        s.ranges.assign(out.laser->ranges.begin(), out.laser->ranges.end());
        loc.addScan(out.laser->stamp, s);
        ++res.v[i].scans;
      }
      if (out.truth) {
        // The semantic state at the estimated pose (what the semantic observer gives).
        std::string sem = "open_field";
        if (loc.initialised()) {
          const auto e = loc.estimate();
          sem = orchard_map::labelName(map->labelAt({e.pose.x(), e.pose.y()}));
        }
        if (sem != semantic[i]) {
          loc.setSemanticState(t, sem, true);
          semantic[i] = sem;
        }
      }
      loc.flush(t);
      res.v[i].cpu += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
    }
    if (!out.truth) continue;
    const os::TractorState& truth = sim.truth();
    const bool in_rows = out.label == orchard_map::Label::kDenseTrees ||
                         out.label == orchard_map::Label::kSparseTrees ||
                         out.label == orchard_map::Label::kEndOfRow;
    bool in_fault = false, in_margin = false;
    for (const auto& f : job.scenario.faults) {
      in_fault = in_fault || (t >= f.start && t < f.start + f.duration + kWindowAfter);
      in_margin = in_margin || (t >= f.start && t < f.start + f.duration + kFalseMargin);
    }
    const double dt_truth = 1.0 / params.truth_rate;
    if (opt.trace) {
      for (const auto& f : locs[0].lastRowFeatures()) {
        const auto& row = map->rows()[f.row];
        const auto q = orchard_map::queryLine(row.start, row.end, {truth.x, truth.y}, truth.yaw);
        const double sgn = q.lateral_offset > 0 ? 1.0 : -1.0;
        auto& st = g_stats[row.canopy_radius];
        st[0] += 1;
        st[1] += sgn * (q.lateral_offset - f.lateral_offset);
        st[2] += std::pow(q.lateral_offset - f.lateral_offset, 2);
        st[3] += std::pow(orchard_common::wrapAngle(f.heading - q.heading_error), 2);
        st[4] += f.lateral_variance;
        st[5] += f.heading_variance;
      }
    }
    if (opt.trace && out.laser) {  // the scan of this step: truth at its stamp
      const auto bearings = locs[0].lastTreeBearings();
      const ol::LocaliserConfig cfg0 = baseConfig(ol::FusionVariant::kSupervised);
      const auto& m = cfg0.laser_mount;
      const double c = std::cos(truth.yaw), sn = std::sin(truth.yaw);
      const Eigen::Vector2d laser(truth.x + c * m.x - sn * m.y, truth.y + sn * m.x + c * m.y);
      for (const auto& b : bearings) {
        const Eigen::Vector2d d = b.position - laser;
        const double err =
            orchard_common::wrapAngle(b.bearing - (std::atan2(d.y(), d.x()) - truth.yaw - m.yaw));
        const double var = ol::treeBearingVariance(b, cfg0.tree_position_sigma);
        auto& st = g_tree_stats[map->rows()[b.row].canopy_radius];
        st[0] += 1;
        st[1] += err;
        st[2] += err * err;
        st[3] += err * err / var;
        st[4] += std::abs(err) > 3.0 * std::sqrt(var) ? 1 : 0;
        st[5] += std::abs(err) * b.reach / b.sin_row;
        if (std::getenv("ORCHARD_TRACE_TREES") && std::abs(err) > 3.0 * std::sqrt(var))
          std::fprintf(stderr,
                       "tree t=%.2f row %zu k %d n %zu range %.2f reach %.2f sin %.2f err %.4f "
                       "est-along-err %.3f\n",
                       t, b.row, b.index, b.returns, b.range, b.reach, b.sin_row, err,
                       b.along_error);
      }
    }
    for (int i = 0; i < kVariants; ++i) {
      VariantResult& vr = res.v[i];
      const ol::Localiser& loc = locs[i];
      if (!loc.initialised()) continue;
      ++vr.samples;
      const auto e = loc.estimate();
      if (!e.valid) ++vr.invalid;
      const double lat = lateralError(*map, truth, e.pose);
      const double dh = orchard_common::wrapAngle(e.pose.z() - truth.yaw);
      if (!in_fault) {
        if (in_rows) {
          const double along = alongError(*map, truth, e.pose);
          vr.lat_sq += lat * lat;
          vr.along_sq += along * along;
          ++vr.lat_n;
          vr.worst_lateral_rows = std::max(vr.worst_lateral_rows, lat);
        }
        vr.head_sq += dh * dh;
        ++vr.head_n;
        const Eigen::Vector2d ep(e.pose.x() - truth.x, e.pose.y() - truth.y);
        const Eigen::Matrix2d P = e.covariance.topLeftCorner<2, 2>();
        if (P.determinant() > 0.0) {
          const double nees = ep.dot(P.inverse() * ep);
          vr.nees_sum += nees;
          ++vr.nees_n;
          if (nees > 9.21) ++vr.nees_out;
        }
      }
      const auto reps = loc.residuals();
      const auto& sup = loc.supervisor();
      for (std::size_t k = 0; k < job.scenario.faults.size(); ++k) {
        FaultResult& fr = vr.faults[k];
        if (t < fr.start || t >= fr.end + kWindowAfter) continue;
        fr.worst_lateral = std::max(fr.worst_lateral, lat);
        if (fr.detection_delay < 0 && t < fr.end + kWindowAfter) {
          for (std::size_t j = 0; j < reps.size(); ++j)
            if (reps[j].alarm && reps[j].active && implicates[j].count(modelSensor(fr.sensor))) {
              fr.detection_delay = t - fr.start;
              break;
            }
        }
        for (std::size_t s = 0; s < rm.sensors.size(); ++s) {
          const auto si = sup.model().sensorIndex(rm.sensors[s]);
          if (si && !sup.validity()[*si]) fr.excluded.insert(rm.sensors[s]);
        }
      }
      if (!in_margin) {
        vr.outside_time += dt_truth;
        for (std::size_t j = 0; j < reps.size(); ++j) {
          const bool a = reps[j].alarm && reps[j].active;
          if (a && !vr.prev_alarm[j]) {
            ++vr.false_alarms;
            ++vr.false_by_residual[reps[j].name];
          }
        }
        for (std::size_t s = 0; s < rm.sensors.size(); ++s) {
          const auto si = sup.model().sensorIndex(rm.sensors[s]);
          const bool valid = !si || sup.validity()[*si];
          if (!valid && vr.prev_valid[s]) ++vr.false_exclusions;
        }
      }
      for (std::size_t j = 0; j < reps.size(); ++j)
        vr.prev_alarm[j] = reps[j].alarm && reps[j].active;
      for (std::size_t s = 0; s < rm.sensors.size(); ++s) {
        const auto si = sup.model().sensorIndex(rm.sensors[s]);
        vr.prev_valid[s] = !si || sup.validity()[*si];
      }
    }
    static const double trace_from =
        std::getenv("ORCHARD_TRACE_FROM") ? std::atof(std::getenv("ORCHARD_TRACE_FROM")) : 1e18;
    static const double trace_to =
        std::getenv("ORCHARD_TRACE_TO") ? std::atof(std::getenv("ORCHARD_TRACE_TO")) : -1;
    if (opt.trace && t >= trace_from && t <= trace_to) {
      for (const auto& r : locs[0].residuals())
        if (r.active)
          std::fprintf(stderr, " %s %.2f/%.1f/%.1f", r.name.c_str(), r.value, r.statistic,
                       r.threshold);
      std::fprintf(stderr, "  @%.2f\n", t);
    }
    if (opt.trace && std::fmod(t + 1e-9, 1.0) < 0.019) {
      const auto e = locs[0].estimate();
      std::string al;
      for (const auto& r : locs[0].residuals())
        if (r.alarm && r.active) al += r.name + " ";
      const auto rf = locs[0].lastRowFeatures();
      std::fprintf(stderr,
                   "t=%6.2f truth %7.2f %7.2f %6.3f est %7.2f %7.2f %6.3f %-12s %-14s rows %zu "
                   "gps %d bias %.4f | %s\n",
                   t, truth.x, truth.y, truth.yaw, e.pose.x(), e.pose.y(), e.pose.z(),
                   orchard_map::labelName(out.label), locs[0].supervisor().mode().c_str(),
                   rf.size(), last_quality, e.gyro_bias, al.c_str());
      for (const auto& f : rf) {
        const auto& row = map->rows()[f.row];
        const auto q = orchard_map::queryLine(row.start, row.end, {truth.x, truth.y}, truth.yaw);
        std::fprintf(
            stderr,
            "    row %zu n %zu/%zu/%zu meas off %.3f head %.4f var %.2e %.2e | truth off %.3f "
            "head %.4f | pred %.3f %.4f\n",
            f.row, f.inliers, f.points, f.trees, f.lateral_offset, f.heading, f.lateral_variance,
            f.heading_variance, q.lateral_offset, q.heading_error, f.predicted_lateral_offset,
            f.predicted_heading);
      }
    }
    if (opt.progress && t >= next_progress) {
      std::fprintf(stderr, "  %s: t = %.0f s, wall %.1f s\n", job.name.c_str(), t,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
      next_progress += 60.0;
    }
    res.sim_time = t;
  }
  res.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

os::Scenario baseScenario() {
  return os::loadScenario(kRepo + "/scenarios/fault_free.yaml", kRepo);
}

os::FaultSpec faultSpec(const std::string& sensor, const std::string& type, double start,
                        double duration, std::vector<double> magnitude) {
  os::FaultSpec f;
  f.sensor = sensor;
  f.type = type;
  f.start = start;
  f.duration = duration;
  f.magnitude = std::move(magnitude);
  return f;
}

Job faultJob(const std::string& name, const std::string& sensor, const std::string& type,
             double start, double duration, std::vector<double> magnitude, double run) {
  Job j;
  j.name = name;
  j.scenario = baseScenario();
  j.scenario.duration = run;
  j.scenario.faults = {faultSpec(sensor, type, start, duration, std::move(magnitude))};
  return j;
}

std::vector<Job> suite(const std::string& name) {
  std::vector<Job> jobs;
  const int seeds = name == "full" ? 6 : 1;
  for (int s = 1; s <= seeds; ++s) {
    Job j;
    j.name = "fault_free_seed" + std::to_string(s);
    j.scenario = baseScenario();
    j.scenario.seed = static_cast<std::uint64_t>(s);
    j.scenario.duration = name == "full" ? 600.0 : 120.0;
    jobs.push_back(j);
  }
  // Faults in the first dense lane d01|d02 (0-67 s on the default route), under the canopy.
  jobs.push_back(faultJob("gps_step_2m_across", "gps", "step", 30.0, 8.0, {2.0, 0.0}, 50.0));
  if (name == "full") {
    jobs.push_back(faultJob("gps_freeze", "gps", "freeze", 30.0, 6.0, {}, 50.0));
    jobs.push_back(faultJob("gps_dropout", "gps", "dropout", 30.0, 15.0, {}, 60.0));
    jobs.push_back(faultJob("gyro_bias", "gyro", "bias", 30.0, 30.0, {0.015}, 75.0));
    jobs.push_back(faultJob("encoder_scale", "encoder", "scale", 20.0, 60.0, {1.05}, 95.0));
    jobs.push_back(faultJob("steering_offset", "steering", "offset", 30.0, 20.0, {0.04}, 60.0));
    jobs.push_back(faultJob("laser_blackout", "laser", "blackout", 30.0, 3.0, {}, 45.0));
    // Faults a per-update Mahalanobis gate does not see: a slow drift and a small jump of the
    // GPS across the rows (issue 13).
    jobs.push_back(faultJob("gps_ramp_2cm_s_across", "gps", "ramp", 30.0, 25.0, {0.02, 0.0}, 65.0));
    jobs.push_back(faultJob("gps_step_0.3m_across", "gps", "step", 30.0, 8.0, {0.3, 0.0}, 50.0));
  }
  return jobs;
}

// --suite random: faults of random kind, size, direction and time on the default route
// (in the rows and in headland turns), summer or winter, every run with its own noise seed.
// Run i draws from seed * 1000 + i; the default seed (1000) was used to choose no parameter.
// Route timeline (scenarios/winter.yaml): lanes end at 67, 145, 223, 303, 381, 458, 531 s;
// the turns after them last 12-18 s.
std::vector<Job> randomSuite(long seed, int count) {
  const double kExits[] = {67.0, 145.0, 223.0, 303.0, 381.0, 458.0, 531.0};
  const char* kKinds[] = {"gps_ramp",        "gps_step",       "gps_multipath",
                          "gps_freeze",      "gyro_bias",      "encoder_scale",
                          "steering_offset", "laser_blackout", "double"};
  std::vector<Job> jobs;
  for (int i = 0; i < count; ++i) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed) * 1000u + static_cast<std::uint64_t>(i));
    auto U = [&rng](double a, double b) {
      return std::uniform_real_distribution<double>(a, b)(rng);
    };
    auto sign = [&U]() { return U(0.0, 1.0) < 0.5 ? -1.0 : 1.0; };
    auto across = [&U](double m) {
      const double a = U(-M_PI, M_PI);
      return std::vector<double>{m * std::cos(a), m * std::sin(a)};
    };
    Job j;
    j.scenario = baseScenario();
    j.scenario.seed = static_cast<std::uint64_t>(seed) * 1000u + static_cast<std::uint64_t>(i);
    const bool winter = U(0.0, 1.0) < 0.5;
    if (winter) j.scenario.season = os::Season::kWinter;
    const std::string kind = kKinds[i % 9];
    // A third of the odometry faults start in a headland turn.
    const bool turn = U(0.0, 1.0) < 1.0 / 3.0;
    const double exit = kExits[static_cast<int>(U(0.0, 6.999))];
    const double start = turn ? exit + U(0.0, 8.0) : U(20.0, 520.0);
    auto add = [&j](const std::string& label, const std::string& sensor, const std::string& type,
                    double t0, double dur, std::vector<double> mag) {
      j.scenario.faults.push_back(faultSpec(sensor, type, t0, dur, std::move(mag)));
      j.labels.push_back(label);
    };
    auto single = [&](const std::string& k, double t0) {
      if (k == "gps_ramp") add(k, "gps", "ramp", t0, U(15.0, 40.0), across(U(0.01, 0.05)));
      if (k == "gps_step") add(k, "gps", "step", t0, U(5.0, 20.0), across(U(0.2, 0.5)));
      if (k == "gps_freeze") add(k, "gps", "freeze", t0, U(3.0, 10.0), {});
      if (k == "gyro_bias") add(k, "gyro", "bias", t0, U(20.0, 40.0), {sign() * U(0.005, 0.03)});
      if (k == "encoder_scale")
        add(k, "encoder", "scale", t0, U(30.0, 60.0), {1.0 + sign() * U(0.02, 0.08)});
      if (k == "steering_offset")
        add(k, "steering", "offset", t0, U(15.0, 30.0), {sign() * U(0.02, 0.06)});
    };
    if (kind == "gps_multipath") {
      // A burst of short jumps leaving the canopy at a lane's end.
      double t = exit + U(-3.0, 1.0);
      const int n = 3 + static_cast<int>(U(0.0, 3.999));
      for (int k = 0; k < n; ++k) {
        const double d = U(0.2, 1.0);
        add(kind, "gps", "step", t, d, across(U(0.3, 1.5)));
        t += d + U(1.0, 4.0);
      }
    } else if (kind == "laser_blackout") {
      add(kind, "laser", "blackout", exit - U(10.0, 50.0), U(1.0, 5.0), {});
    } else if (kind == "double") {
      const char* odo[] = {"gyro_bias", "encoder_scale", "steering_offset"};
      const std::string a = U(0.0, 1.0) < 0.5 ? "gps_step" : odo[static_cast<int>(U(0.0, 2.999))];
      std::string b = odo[static_cast<int>(U(0.0, 2.999))];
      while (b == a) b = odo[static_cast<int>(U(0.0, 2.999))];
      single(a, start);
      single(b, start + U(2.0, 10.0));
      j.labels[0] = "double:" + a;
      j.labels[1] = "double:" + b;
    } else {
      single(kind, start);
    }
    double end = 0.0;
    for (const auto& f : j.scenario.faults) end = std::max(end, f.start + f.duration);
    j.scenario.duration = std::min(600.0, end + 25.0);
    char name[64];
    std::snprintf(name, sizeof name, "r%02d_%s%s%s", i, kind.c_str(), turn ? "_turn" : "",
                  winter ? "_w" : "");
    j.name = name;
    jobs.push_back(j);
  }
  return jobs;
}

std::string jsonNum(double x) {
  if (!std::isfinite(x)) return "null";
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

void usage() {
  std::cerr
      << "usage: evaluate_localisation [--scenario FILE]... | [--suite quick|full|random] "
         "[--count N] [--seed N] [--duration S] [--json OUT] [--progress] [--gps-artifacts] "
         "[--only NAME]\n"
         "  --only NAME: only the suite's runs whose name contains NAME\n"
         "  --suite random: N (--count, default 27) runs with one fault (or a double fault, a\n"
         "    multipath burst) of random kind, size, direction and time, summer or winter; --seed\n"
         "    picks the draw (default 1000)\n";
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--scenario")
        opt.scenarios.push_back(next());
      else if (a == "--suite")
        opt.suite = next();
      else if (a == "--seed")
        opt.seed = std::stol(next());
      else if (a == "--duration")
        opt.duration = std::stod(next());
      else if (a == "--json")
        opt.json = next();
      else if (a == "--progress")
        opt.progress = true;
      else if (a == "--gps-artifacts")
        opt.artifacts = true;
      else if (a == "--trace")
        opt.trace = true;
      else if (a == "--only")
        opt.only = next();
      else if (a == "--count")
        opt.count = std::stoi(next());
      else if (a == "--history")
        g_history = std::stod(next());
      else {
        usage();
        return 2;
      }
    } catch (const std::exception&) {
      std::cerr << "bad value for " << a << "\n";
      return 2;
    }
  }
  if (!opt.suite.empty() && opt.suite != "quick" && opt.suite != "full" && opt.suite != "random") {
    std::cerr << "--suite: unknown suite '" << opt.suite << "' (quick, full or random)\n";
    return 2;
  }
  if (opt.count < 1) {
    std::cerr << "--count: must be >= 1, got " << opt.count << "\n";
    return 2;
  }
  const bool random_suite = opt.suite == "random";
  std::vector<Job> jobs;
  try {
    for (const auto& f : opt.scenarios) {
      Job j;
      j.name = f;
      j.scenario = os::loadScenario(f, kRepo);
      jobs.push_back(j);
    }
    if (jobs.empty())
      jobs = random_suite ? randomSuite(opt.seed >= 0 ? opt.seed : 1000, opt.count)
                          : suite(opt.suite.empty() ? "quick" : opt.suite);
    if (!opt.only.empty()) {
      std::vector<Job> kept;
      for (auto& j : jobs)
        if (j.name.find(opt.only) != std::string::npos) kept.push_back(j);
      jobs = kept;
    }
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  for (auto& j : jobs) {
    if (opt.seed >= 0 && !random_suite) j.scenario.seed = static_cast<std::uint64_t>(opt.seed);
    if (opt.duration > 0) j.scenario.duration = opt.duration;
  }

  std::vector<RunResult> results;
  for (const auto& j : jobs) {
    if (opt.progress)
      std::fprintf(stderr, "running %s (%.0f s)\n", j.name.c_str(), j.scenario.duration);
    try {
      results.push_back(runJob(j, opt));
    } catch (const std::exception& e) {
      std::cerr << j.name << ": " << e.what() << "\n";
      return 1;
    }
  }

  for (const auto& [r, st] : g_stats) {
    const double n = st[0], m = st[1] / n;
    std::fprintf(stderr,
                 "canopy %.2f: n %.0f shortfall mean %.3f std %.3f heading rms %.4f | reported sd "
                 "%.3f %.4f\n",
                 r, n, m, std::sqrt(st[2] / n - m * m), std::sqrt(st[3] / n), std::sqrt(st[4] / n),
                 std::sqrt(st[5] / n));
  }
  for (const auto& [r, st] : g_tree_stats) {
    const double n = st[0];
    std::fprintf(stderr,
                 "trees canopy %.2f: n %.0f bearing err mean %.2f mrad rms %.2f mrad | z rms "
                 "%.2f, beyond 3 sd %.1f %% | along-row |err| mean %.3f m\n",
                 r, n, 1e3 * st[1] / n, 1e3 * std::sqrt(st[2] / n), std::sqrt(st[3] / n),
                 100.0 * st[4] / n, st[5] / n);
  }
  // Table.
  std::printf("%-22s %-12s %8s %8s %9s %8s %8s %9s %s\n", "scenario", "variant", "lat[cm]",
              "head[deg]", "worst[cm]", "det[s]", "isol", "FA(/h)", "excluded");
  double fault_free_time = 0.0;
  double agg_lat[kVariants] = {0, 0, 0}, agg_head[kVariants] = {0, 0, 0};
  long agg_lat_n[kVariants] = {0, 0, 0}, agg_head_n[kVariants] = {0, 0, 0};
  long agg_fa[kVariants] = {0, 0, 0};
  double agg_along[kVariants] = {0, 0, 0}, agg_nees[kVariants] = {0, 0, 0};
  long agg_nees_n[kVariants] = {0, 0, 0}, agg_nees_out[kVariants] = {0, 0, 0};
  double agg_out[kVariants] = {0, 0, 0}, cpu = 0.0, data_time = 0.0;
  long scans = 0;
  for (const auto& r : results) {
    bool fault_free = true;
    for (int i = 0; i < kVariants; ++i) fault_free = fault_free && r.v[i].faults.empty();
    if (fault_free) fault_free_time += r.sim_time;
    for (int i = 0; i < kVariants; ++i) {
      const VariantResult& v = r.v[i];
      agg_lat[i] += v.lat_sq;
      agg_along[i] += v.along_sq;
      agg_lat_n[i] += v.lat_n;
      agg_nees[i] += v.nees_sum;
      agg_nees_n[i] += v.nees_n;
      agg_nees_out[i] += v.nees_out;
      agg_head[i] += v.head_sq;
      agg_head_n[i] += v.head_n;
      agg_fa[i] += v.false_alarms;
      agg_out[i] += v.outside_time;
      cpu += v.cpu;
      scans += v.scans;
      data_time += r.sim_time;
      std::string worst = "-", det = "-", isol = "-", excl;
      if (!v.faults.empty()) {
        const FaultResult& f = v.faults[0];
        char b[32];
        std::snprintf(b, sizeof b, "%.1f", 100.0 * f.worst_lateral);
        worst = b;
        if (f.detection_delay >= 0) {
          std::snprintf(b, sizeof b, "%.2f", f.detection_delay);
          det = b;
        } else {
          det = "MISS";
        }
        if (i == 0) isol = f.excludedAlone() ? "yes" : "no";
        for (const auto& s : f.excluded) excl += (excl.empty() ? "" : ",") + s;
      }
      const double fa_h = v.outside_time > 0 ? v.false_alarms / (v.outside_time / 3600.0) : NAN;
      std::printf("%-22s %-12s %8.2f %8.3f %9s %8s %8s %9.2f %s\n", r.name.c_str(),
                  ol::toString(kVariantList[i]).c_str(), 100.0 * v.lat_rmse(),
                  v.head_rmse() * 180.0 / M_PI, worst.c_str(), det.c_str(), isol.c_str(), fa_h,
                  excl.c_str());
    }
  }
  std::printf("\nall runs, outside fault windows:\n");
  for (int i = 0; i < kVariants; ++i)
    std::printf("  %-12s lateral RMSE %.2f cm, heading RMSE %.3f deg, false alarms %ld in %.2f h\n",
                ol::toString(kVariantList[i]).c_str(),
                agg_lat_n[i] ? 100.0 * std::sqrt(agg_lat[i] / agg_lat_n[i]) : NAN,
                agg_head_n[i] ? std::sqrt(agg_head[i] / agg_head_n[i]) * 180.0 / M_PI : NAN,
                agg_fa[i], agg_out[i] / 3600.0);
  std::printf(
      "  position consistency (NEES of x, y; consistent: mean 2, 1 %% above 9.21), "
      "along-lane RMSE in rows:\n");
  for (int i = 0; i < kVariants; ++i)
    std::printf("  %-12s NEES mean %.2f, above 9.21 %.1f %%, along-lane RMSE %.1f cm\n",
                ol::toString(kVariantList[i]).c_str(),
                agg_nees_n[i] ? agg_nees[i] / agg_nees_n[i] : NAN,
                agg_nees_n[i] ? 100.0 * agg_nees_out[i] / agg_nees_n[i] : NAN,
                agg_lat_n[i] ? 100.0 * std::sqrt(agg_along[i] / agg_lat_n[i]) : NAN);
  std::printf(
      "fault-free simulated time %.0f s; localiser cost per variant %.3f ms per laser scan (all "
      "inputs included), %.2f ms per second of data\n",
      fault_free_time, scans ? 1e3 * cpu / scans : NAN,
      data_time > 0 ? 1e3 * cpu / data_time : NAN);

  // Per fault kind: detection, isolation (a single fault: exactly its sensor excluded; a
  // double fault or a burst: its sensor among the excluded), delays and the worst lateral
  // error in the fault windows against the unsupervised and the gated EKF's.
  struct KindStats {
    int n = 0, detected = 0, isolated = 0;
    double delay_sum = 0.0, delay_max = 0.0, worst[kVariants] = {0.0, 0.0, 0.0};
  };
  std::map<std::string, KindStats> kinds;
  auto labelOf = [&jobs](std::size_t run, std::size_t f, const FaultResult& fr) {
    const auto& l = jobs[run].labels;
    return f < l.size() && !l[f].empty() ? l[f] : fr.sensor + "_" + fr.type;
  };
  for (std::size_t k = 0; k < results.size(); ++k) {
    const auto& faults = results[k].v[0].faults;
    for (std::size_t f = 0; f < faults.size(); ++f) {
      const FaultResult& fr = faults[f];
      KindStats& ks = kinds[labelOf(k, f, fr)];
      ++ks.n;
      if (fr.detection_delay >= 0) {
        ++ks.detected;
        ks.delay_sum += fr.detection_delay;
        ks.delay_max = std::max(ks.delay_max, fr.detection_delay);
      }
      const std::string s = modelSensor(fr.sensor);
      if (faults.size() == 1 ? fr.excludedAlone() : fr.excluded.count(s) > 0) ++ks.isolated;
      for (int i = 0; i < kVariants; ++i)
        ks.worst[i] = std::max(ks.worst[i], results[k].v[i].faults[f].worst_lateral);
    }
  }
  if (!kinds.empty()) {
    std::printf(
        "\nper fault kind (supervised; worst lateral error in the fault windows, cm, and the "
        "gated EKF's over ours):\n%-24s %3s %4s %4s %7s %7s %7s %7s %7s %6s\n",
        "kind", "n", "det", "isol", "mean[s]", "max[s]", "ours", "unsup", "gated", "ratio");
    for (const auto& [name, ks] : kinds)
      std::printf("%-24s %3d %4d %4d %7.2f %7.2f %7.1f %7.1f %7.1f %6.1f\n", name.c_str(), ks.n,
                  ks.detected, ks.isolated, ks.detected ? ks.delay_sum / ks.detected : NAN,
                  ks.detected ? ks.delay_max : NAN, 100.0 * ks.worst[0], 100.0 * ks.worst[1],
                  100.0 * ks.worst[2], ks.worst[0] > 0 ? ks.worst[2] / ks.worst[0] : NAN);
  }

  if (!opt.json.empty()) {
    std::ofstream o(opt.json);
    o << "{\"runs\": [";
    for (std::size_t k = 0; k < results.size(); ++k) {
      const auto& r = results[k];
      o << (k ? ", " : "") << "{\"scenario\": \"" << r.name
        << "\", \"sim_time\": " << jsonNum(r.sim_time) << ", \"wall_time\": " << jsonNum(r.wall)
        << ", \"variants\": {";
      for (int i = 0; i < kVariants; ++i) {
        const auto& v = r.v[i];
        o << (i ? ", " : "") << "\"" << ol::toString(kVariantList[i]) << "\": {"
          << "\"lateral_rmse\": " << jsonNum(v.lat_rmse())
          << ", \"along_rmse\": " << jsonNum(v.along_rmse())
          << ", \"nees_mean\": " << jsonNum(v.nees_mean())
          << ", \"nees_outside_99\": " << jsonNum(v.nees_outside())
          << ", \"heading_rmse_deg\": " << jsonNum(v.head_rmse() * 180.0 / M_PI)
          << ", \"worst_lateral_rows\": " << jsonNum(v.worst_lateral_rows)
          << ", \"false_alarms\": " << v.false_alarms
          << ", \"false_exclusions\": " << v.false_exclusions
          << ", \"outside_fault_time\": " << jsonNum(v.outside_time)
          << ", \"false_alarms_per_hour\": "
          << jsonNum(v.outside_time > 0 ? v.false_alarms / (v.outside_time / 3600.0) : NAN)
          << ", \"false_alarms_by_residual\": {";
        bool first = true;
        for (const auto& [n, c] : v.false_by_residual) {
          o << (first ? "" : ", ") << "\"" << n << "\": " << c;
          first = false;
        }
        o << "}, \"invalid_fraction\": " << jsonNum(v.samples ? double(v.invalid) / v.samples : NAN)
          << ", \"cpu_s\": " << jsonNum(v.cpu) << ", \"scans\": " << v.scans
          << ", \"ms_per_scan\": " << jsonNum(v.scans ? 1e3 * v.cpu / v.scans : NAN)
          << ", \"faults\": [";
        for (std::size_t f = 0; f < v.faults.size(); ++f) {
          const auto& fr = v.faults[f];
          o << (f ? ", " : "") << "{\"label\": \"" << labelOf(k, f, fr) << "\", \"sensor\": \""
            << fr.sensor << "\", \"type\": \"" << fr.type << "\", \"start\": " << jsonNum(fr.start)
            << ", \"end\": " << jsonNum(fr.end)
            << ", \"worst_lateral\": " << jsonNum(fr.worst_lateral) << ", \"detection_delay\": "
            << jsonNum(fr.detection_delay >= 0 ? fr.detection_delay : NAN)
            << ", \"detected\": " << (fr.detection_delay >= 0 ? "true" : "false")
            << ", \"excluded\": [";
          bool fe = true;
          for (const auto& s : fr.excluded) {
            o << (fe ? "" : ", ") << "\"" << s << "\"";
            fe = false;
          }
          o << "], \"isolated\": " << (fr.excludedAlone() ? "true" : "false") << "}";
        }
        o << "]}";
      }
      o << "}}";
    }
    o << "]}\n";
  }
  return 0;
}
