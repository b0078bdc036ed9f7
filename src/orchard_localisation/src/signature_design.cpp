// ResidualModel::deriveSignatures: the fault signature matrix from the residual generators
// themselves (residuals.hpp). Each residual's generator plan is run on a synthetic drive of
// constant speed and steering angle (the design drives of config/residuals.yaml), once
// fault-free and once with a sensor's design fault in its known variable; the change of
// the tested quantity, in units of the residual's noise, decides whether the sensor is in
// the signature. The drive is the vehicle's kinematics (steering model, rear wheels at
// +-track/2, the antenna on its lever arm), exact for a constant turn.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/residuals.hpp"

namespace orchard_localisation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Drive {
  double v, theta, rho;
  Eigen::Vector2d lever;
  double psi(double t) const { return rho * t; }
  Eigen::Vector2d base(double t) const {
    if (std::abs(rho) < 1e-12) return {v * t, 0.0};
    return {v / rho * std::sin(rho * t), v / rho * (1.0 - std::cos(rho * t))};
  }
  Eigen::Vector2d antenna(double t) const {
    const double c = std::cos(psi(t)), s = std::sin(psi(t));
    return base(t) + Eigen::Vector2d(c * lever.x() - s * lever.y(), s * lever.x() + c * lever.y());
  }
};

// The known variables of the drive at t (step knowns; R_gps and psi0 for evaluations).
Values knownsAt(const Drive& d, double t, double dt, const EquationContext& veh) {
  Values k;
  Eigen::VectorXd n(2);
  n << (d.v - 0.5 * d.rho * veh.track) * dt / veh.metres_per_count,
      (d.v + 0.5 * d.rho * veh.track) * dt / veh.metres_per_count;
  k.set("n_enc", n);
  k.set("theta_meas", d.theta);
  k.set("rho_gyro", d.rho);
  k.set("R_gps", Eigen::VectorXd(d.antenna(t)));
  k.set("psi0", d.psi(t));
  return k;
}

using Shape = SignatureDesign::Fault::Shape;

// The fault at time t of the window (a ramp starts at the window's start: what one window
// sees of a ramp is its growth over the window).
void applyFault(Values& k, const std::string& known, const SignatureDesign::Fault& f,
                const Eigen::Vector2d& direction, double t) {
  if (!k.has(known)) return;
  Eigen::VectorXd v = k(known);
  const double size = f.shape == Shape::kRamp ? f.size * t : f.size;
  if (f.shape == Shape::kScale) {
    v *= 1.0 + size;
  } else if (v.size() == 2) {
    v += size * Eigen::VectorXd(direction);
  } else {
    v.array() += size;
  }
  k.set(known, v);
}

// The tested quantity of one window of the drive; `fault_known` "" = fault-free. An offset
// of a dynamic plan's residual measurement (R_gps) appears at the window's end (a step); a
// ramp grows from the window's start; every other fault is present throughout.
std::optional<std::pair<Value, double>> runWindow(const ResidualSpec& r, const Drive& d,
                                                  const EquationContext& veh, double window,
                                                  const std::string& fault_known,
                                                  const SignatureDesign::Fault* fault,
                                                  const Eigen::Vector2d& direction,
                                                  double gps_sigma) {
  SequentialResidualGenerator g(*r.designPlan(), tractorEquations(), window);
  const int n = std::max(20, static_cast<int>(std::ceil(window / 0.01)));
  const double dt = window / n;
  EquationContext ctx = veh;
  ctx.speed = d.v;
  ctx.steering = d.theta;
  ctx.sigma_gps = gps_sigma;
  const bool dynamic = r.designPlan()->dynamic;
  auto faulty = [&](Values k, double t, bool end) {
    if (fault && !fault_known.empty() &&
        (!dynamic || !g.evaluatedOn(fault_known) || fault->shape != Shape::kOffset || end))
      applyFault(k, fault_known, *fault, direction, t);
    return k;
  };
  if (dynamic) {
    ctx.heading = d.psi(0.0);
    g.measurement(0.0, faulty(knownsAt(d, 0.0, dt, veh), 0.0, false), ctx);
  }
  std::optional<GeneratorSample> s;
  for (int i = 1; i <= n && !s; ++i) {
    const double t = i * dt;
    ctx.dt = dt;
    ctx.heading = d.psi(t);
    s = g.step(faulty(knownsAt(d, t, dt, veh), t, false), ctx);
  }
  if (dynamic) s = g.measurement(window, faulty(knownsAt(d, window, dt, veh), window, true), ctx);
  if (!s) return std::nullopt;
  const bool nis = r.test == TestKind::kChiSquare;
  if (nis) return std::make_pair(s->residual, 0.0);
  const auto [value, magnitude] = testedComponent(*s, r.component);
  const double sd = r.normalisation.stddev(magnitude, s->mean_abs_steering, s->sigma_gps);
  return std::make_pair(Value::Constant(1, value), sd);
}

double detectableResponse(const ResidualSpec& r) {
  switch (r.test) {
    case TestKind::kCusum:
      return 0.5 * r.change;
    case TestKind::kGlr:
      return 1.0;
    case TestKind::kChiSquare: {
      const double l = r.change, k = r.dof;
      return std::sqrt(std::max(k * std::log(l) / (1.0 - 1.0 / l) - k, 0.0));
    }
  }
  return 1.0;
}

}  // namespace

void ResidualModel::deriveSignatures(const EquationContext& vehicle) {
  const auto fail = [this](const std::string& field, const std::string& value,
                           const std::string& reason) {
    throw orchard_common::DataFileError(source, 0, field, value, reason);
  };
  if (!(vehicle.wheelbase > 0.0) || !(vehicle.track > 0.0) || !(vehicle.metres_per_count > 0.0))
    throw std::invalid_argument("deriveSignatures: the vehicle needs wheelbase, track, counts");
  // Per sensor: its design faults (its modes, in the file's order).
  std::vector<std::vector<const SignatureDesign::Fault*>> sensor_faults(sensors.size());
  for (std::size_t f = 0; f < sensors.size(); ++f)
    for (const auto& fault : design.faults)
      if (fault.sensor == sensors[f]) sensor_faults[f].push_back(&fault);
  // in_mode[residual][sensor][mode * 2 + direction]: the mode moves the residual detectably.
  std::vector<std::vector<std::vector<bool>>> in_mode(residuals.size());
  for (std::size_t j = 0; j < residuals.size(); ++j) {
    auto& r = residuals[j];
    r.detectable_response = detectableResponse(r);
    r.response.clear();
    in_mode[j].resize(sensors.size());
    std::vector<std::string> signature;
    const bool nis = r.test == TestKind::kChiSquare;
    for (const auto& sensor : r.sensors) {
      const auto col = sensorIndex(sensor);
      std::string known;
      for (const auto& [s, k] : sensor_knowns)
        if (s == sensor) known = k;
      static const std::vector<const SignatureDesign::Fault*> kNone;
      const auto& faults = col ? sensor_faults[*col] : kNone;
      std::vector<bool> unused;
      auto& moved = col ? in_mode[j][*col] : unused;
      if (!r.designPlan() || known.empty() || faults.empty() ||
          (nis && !(r.normalisation.sigma > 0.0))) {
        r.response.emplace_back(sensor, kNaN);  // not computable: structural, every mode
        signature.push_back(sensor);
        moved.assign(std::max<std::size_t>(2 * faults.size(), 2), true);
        continue;
      }
      const double window = nis ? 1.0 / r.rate : r.window;
      double worst = 0.0;
      moved.assign(2 * faults.size(), false);
      for (const auto& p : design.points) {
        const double rho = p.speed * std::tan(p.steering) / vehicle.wheelbase;
        const Drive d{p.speed, p.steering, rho, vehicle.gps_lever_arm};
        const auto nominal = runWindow(r, d, vehicle, window, "", nullptr, Eigen::Vector2d::Zero(),
                                       design.gps_sigma);
        if (!nominal) continue;
        // Offsets of a position: along and across the motion at the window's end.
        const double pe = d.psi(window);
        const Eigen::Vector2d dirs[2] = {Eigen::Vector2d(std::cos(pe), std::sin(pe)),
                                         Eigen::Vector2d(-std::sin(pe), std::cos(pe))};
        for (std::size_t m = 0; m < faults.size(); ++m) {
          for (int k = 0; k < 2; ++k) {
            const auto faulty =
                runWindow(r, d, vehicle, window, known, faults[m], dirs[k], design.gps_sigma);
            if (!faulty) continue;
            const double change = (faulty->first - nominal->first).norm();
            const double sd = nis ? r.normalisation.sigma : nominal->second;
            if (!(sd > 0.0)) continue;
            worst = std::max(worst, change / sd);
            if (change / sd >= r.detectable_response) moved[2 * m + k] = true;
          }
        }
      }
      r.response.emplace_back(sensor, worst);
      if (worst >= r.detectable_response) signature.push_back(sensor);
    }
    if (signature.empty())
      fail(r.name + ".signature", "[]",
           "no design fault of its sensors moves the residual detectably at the design drives: "
           "it would detect nothing");
    r.signature = signature;
  }
  // The modes: per sensor and design fault, the residuals it moves -- along and across the
  // motion separately where the direction matters (a position); a sensor without design
  // faults has one structural mode.
  modes.clear();
  for (std::size_t f = 0; f < sensors.size(); ++f) {
    const auto& faults = sensor_faults[f];
    for (std::size_t m = 0; m < std::max<std::size_t>(faults.size(), 1); ++m) {
      std::vector<bool> dir[2];
      for (int k = 0; k < 2; ++k) {
        dir[k].assign(residuals.size(), false);
        for (std::size_t j = 0; j < residuals.size(); ++j) {
          const auto& moved = in_mode[j][f];
          const std::size_t at = 2 * m + static_cast<std::size_t>(k);
          dir[k][j] = at < moved.size() && moved[at];
        }
      }
      const std::string name = faults.empty() ? "structural" : faults[m]->name;
      const bool directional = dir[0] != dir[1];
      for (int k = 0; k < (directional ? 2 : 1); ++k) {
        if (std::find(dir[k].begin(), dir[k].end(), true) == dir[k].end()) continue;
        modes.push_back(
            {sensors[f], directional ? name + (k == 0 ? " along" : " across") : name, m, dir[k]});
      }
    }
  }
  // The matrix; single sensor faults must stay distinguishable where all residuals exist.
  rebuildMatrices();
  std::set<std::vector<bool>> columns;
  for (std::size_t f = 0; f < sensors.size(); ++f) {
    if (!columns.insert(signatures.column(f)).second)
      fail("signatures", sensors[f],
           "the derived signature of this sensor equals another's: single faults are not "
           "isolable with these residuals and design faults");
  }
}

}  // namespace orchard_localisation
