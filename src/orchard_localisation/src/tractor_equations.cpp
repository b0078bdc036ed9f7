// The tractor's constraint equations (config/tractor_model.yaml `equation:`; SPEC.md
// section 3, Table 1 of the chapter, plus the rear wheels' differential kinematics), as the
// functions the sequential residual generator calls. Variables and units:
//   n_enc   [2] encoder count increments (left, right) over the clock step
//   dL      [2] distance driven by the left and right rear wheel over the step (m)
//   theta, theta_meas   steering angle (rad);  rho_b, rho_gyro   turn rate (rad/s)
//   u_b [2] body velocity (forward, left; m/s);  u_g [2] ground velocity (map frame)
//   R, R_gps, R0 [2] position (base_link; the GPS antenna's for R_gps);  psi, psi0 (rad)
// The context (EquationContext) supplies the vehicle's parameters (wheelbase, track, metres
// per count, the antenna lever arm, all from the localiser's configuration / tf) and the
// estimator's gyro bias and heading: the heading only rotates the 1 m lever arm of the
// antenna (m3), the bias is the gyro's calibration (m4).
#include <cmath>

#include "orchard_localisation/residual_generator.hpp"
#include "orchard_localisation/residuals.hpp"

namespace orchard_localisation {
namespace {

Eigen::Matrix2d rotation(double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  Eigen::Matrix2d a;
  a << c, -s, s, c;
  return a;
}

Value vec2(const Eigen::Vector2d& v) {
  Value out(2);
  out << v.x(), v.y();
  return out;
}

Value scalar(double x) { return Value::Constant(1, x); }

double forwardSpeed(const Values& v, const EquationContext& c) {
  return c.dt > 0.0 ? 0.5 * (v("dL")(0) + v("dL")(1)) / c.dt : 0.0;
}

// An explicit constraint `output = f(others)`: solved for its output by f, predicted side f,
// residual output - f.
Equation explicitForm(const std::string& output, Equation::Fn f) {
  Equation e;
  e.predicted = f;
  e.solve[output] = f;
  e.residual = [output, f](const Values& v, const EquationContext& c) -> Value {
    return v(output) - f(v, c);
  };
  return e;
}

// A differential constraint `state = int rate dt + initial`.
Equation integral(const std::string& state, const std::string& rate, const std::string& initial) {
  Equation e;
  e.rate = [rate](const Values& v, const EquationContext&) -> Value { return v(rate); };
  e.integrated = state;
  e.initial_value = initial;
  return e;
}

EquationRegistry build() {
  EquationRegistry r;
  {  // m1: n_enc = dL / gamma (per wheel)
    Equation e;
    e.solve["dL"] = [](const Values& v, const EquationContext& c) -> Value {
      return v("n_enc") * c.metres_per_count;
    };
    e.predicted = [](const Values& v, const EquationContext& c) -> Value {
      return v("dL") / c.metres_per_count;
    };
    e.residual = [p = e.predicted](const Values& v, const EquationContext& c) -> Value {
      return v("n_enc") - p(v, c);
    };
    r.add("encoder_counts", e);
  }
  {  // m2: theta_meas = theta
    Equation e;
    e.solve["theta"] = [](const Values& v, const EquationContext&) -> Value {
      return v("theta_meas");
    };
    e.predicted = [](const Values& v, const EquationContext&) -> Value { return v("theta"); };
    e.residual = [](const Values& v, const EquationContext&) -> Value {
      return v("theta_meas") - v("theta");
    };
    r.add("steering_sensor", e);
  }
  {  // m3: R_gps = R + A(psi) l (the antenna, lever arm l in base_link)
    Equation e;
    e.predicted = [](const Values& v, const EquationContext& c) -> Value {
      return v("R") + vec2(rotation(c.heading) * c.gps_lever_arm);
    };
    e.solve["R"] = [](const Values& v, const EquationContext& c) -> Value {
      return v("R_gps") - vec2(rotation(c.heading) * c.gps_lever_arm);
    };
    e.residual = [p = e.predicted](const Values& v, const EquationContext& c) -> Value {
      return v("R_gps") - p(v, c);
    };
    r.add("gnss_antenna", e);
  }
  {  // m4: rho_gyro = rho_b + b_g (b_g: the estimator's bias)
    Equation e;
    e.solve["rho_b"] = [](const Values& v, const EquationContext& c) -> Value {
      return scalar(v.scalar("rho_gyro") - c.gyro_bias);
    };
    e.predicted = [](const Values& v, const EquationContext&) -> Value { return v("rho_b"); };
    e.residual = [](const Values& v, const EquationContext& c) -> Value {
      return scalar(v.scalar("rho_gyro") - c.gyro_bias - v.scalar("rho_b"));
    };
    r.add("gyro_rate", e);
  }
  // c1: u_b = f_odo,tran(dL, theta): rear axle speed forward, no lateral motion.
  r.add("odometry_translation",
        explicitForm("u_b", [](const Values& v, const EquationContext& c) -> Value {
          return vec2({forwardSpeed(v, c), 0.0});
        }));
  {  // c2: u_g = A_gb(psi) u_b
    Equation e = explicitForm("u_g", [](const Values& v, const EquationContext&) -> Value {
      return rotation(v.scalar("psi")) * v("u_b");
    });
    e.solve["u_b"] = [](const Values& v, const EquationContext&) -> Value {
      return rotation(v.scalar("psi")).transpose() * v("u_g");
    };
    r.add("body_to_ground", e);
  }
  // c3: rho_b = f_odo,rot(dL, theta) = v tan(theta) / wheelbase (steering model).
  r.add("odometry_rotation_steering",
        explicitForm("rho_b", [](const Values& v, const EquationContext& c) -> Value {
          return scalar(steeringTurnRate(forwardSpeed(v, c), v.scalar("theta"), c.wheelbase));
        }));
  // c7: rho_b = (dL_right - dL_left) / (track dt) (rear wheels' differential kinematics).
  r.add("odometry_rotation_wheels",
        explicitForm("rho_b", [](const Values& v, const EquationContext& c) -> Value {
          return scalar(c.dt > 0.0 ? wheelTurnRate(v("dL")(0), v("dL")(1), c.track, c.dt) : 0.0);
        }));
  r.add("integrate_position", integral("R", "u_g", "R0"));       // c4: R = int u_g dt + R0
  r.add("integrate_heading", integral("psi", "rho_b", "psi0"));  // c5: psi = int rho_b dt + psi0
  return r;
}

}  // namespace

const EquationRegistry& tractorEquations() {
  static const EquationRegistry r = build();
  return r;
}

}  // namespace orchard_localisation
