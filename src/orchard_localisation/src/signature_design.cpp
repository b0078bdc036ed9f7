// ResidualModel::deriveSignatures: the fault signature matrix from the residual generators
// themselves (residuals.hpp). Each residual's generator plan is run on a synthetic drive of
// constant speed and steering angle (the design drives of config/residuals.yaml), once
// fault-free and once with a sensor's design fault in its known variable; the change of
// the tested quantity, in units of the residual's noise, decides whether the sensor is in
// the signature. The drive is the vehicle's kinematics (steering model, rear wheels at
// +-track/2, the antenna on its lever arm), exact for a constant turn.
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

void applyFault(Values& k, const std::string& known, const SignatureDesign::Fault& f,
                const Eigen::Vector2d& direction) {
  if (!k.has(known)) return;
  Eigen::VectorXd v = k(known);
  if (f.scale) {
    v *= 1.0 + f.size;
  } else if (v.size() == 2) {
    v += f.size * Eigen::VectorXd(direction);
  } else {
    v.array() += f.size;
  }
  k.set(known, v);
}

// The tested quantity of one window of the drive; `fault_known` "" = fault-free. An offset
// of a dynamic plan's residual measurement (R_gps) appears at the window's end (a step);
// every other fault is present throughout.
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
  auto faulty = [&](Values k, bool end) {
    if (fault && !fault_known.empty() &&
        (!dynamic || !g.evaluatedOn(fault_known) || fault->scale || end))
      applyFault(k, fault_known, *fault, direction);
    return k;
  };
  if (dynamic) {
    ctx.heading = d.psi(0.0);
    g.measurement(0.0, faulty(knownsAt(d, 0.0, dt, veh), false), ctx);
  }
  std::optional<GeneratorSample> s;
  for (int i = 1; i <= n && !s; ++i) {
    const double t = i * dt;
    ctx.dt = dt;
    ctx.heading = d.psi(t);
    s = g.step(faulty(knownsAt(d, t, dt, veh), false), ctx);
  }
  if (dynamic) s = g.measurement(window, faulty(knownsAt(d, window, dt, veh), true), ctx);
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
  for (auto& r : residuals) {
    r.detectable_response = detectableResponse(r);
    r.response.clear();
    std::vector<std::string> signature;
    const bool nis = r.test == TestKind::kChiSquare;
    for (const auto& sensor : r.sensors) {
      std::string known;
      for (const auto& [s, k] : sensor_knowns)
        if (s == sensor) known = k;
      const SignatureDesign::Fault* fault = nullptr;
      for (const auto& f : design.faults)
        if (f.sensor == sensor) fault = &f;
      if (!r.designPlan() || known.empty() || !fault || (nis && !(r.normalisation.sigma > 0.0))) {
        r.response.emplace_back(sensor, kNaN);  // not computable: structural
        signature.push_back(sensor);
        continue;
      }
      const double window = nis ? 1.0 / r.rate : r.window;
      double worst = 0.0;
      for (const auto& p : design.points) {
        const double rho = p.speed * std::tan(p.steering) / vehicle.wheelbase;
        const Drive d{p.speed, p.steering, rho, vehicle.gps_lever_arm};
        const auto nominal = runWindow(r, d, vehicle, window, "", nullptr, Eigen::Vector2d::Zero(),
                                       design.gps_sigma);
        if (!nominal) continue;
        // Offsets of a position: along and across the motion at the window's end.
        const double pe = d.psi(window);
        for (const Eigen::Vector2d& dir : {Eigen::Vector2d(std::cos(pe), std::sin(pe)),
                                           Eigen::Vector2d(-std::sin(pe), std::cos(pe))}) {
          const auto faulty = runWindow(r, d, vehicle, window, known, fault, dir, design.gps_sigma);
          if (!faulty) continue;
          const double change = (faulty->first - nominal->first).norm();
          const double sd = nis ? r.normalisation.sigma : nominal->second;
          if (sd > 0.0) worst = std::max(worst, change / sd);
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
