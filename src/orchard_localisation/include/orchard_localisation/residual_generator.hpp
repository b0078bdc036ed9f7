// Generic sequential residual generation (Blanke et al., Diagnosis and Fault-Tolerant
// Control, ch. 5; Svärd & Nyberg 2010): a residual is computed from the constraint
// equations of a structurally overdetermined set by solving all but one constraint along a
// complete matching, in the order the matching implies, and evaluating the remaining one
// (the residual equation). Dynamic constraints (`differential: true`, e.g. c4: R = int u_g dt
// + R0) are discretised (explicit Euler on the generator's clock) under integral causality:
// they are only ever solved for their integrated state. ROS-free.
//
// The equations themselves are C++ functions registered under the names the constraint model
// gives them (`equation:` in config/tractor_model.yaml); the generator only knows them by
// name. A plan (which constraint gives which unknown, in which order, which one is the
// residual) is derived from the model at load time; nothing of a residual is written by hand.
//
// Run time:
//  - algebraic plans (no integrated state) are evaluated at every step of the clock, with
//    the known variables at that instant (zero-order hold); a sample is the time average
//    over `window`;
//  - dynamic plans start a window when the measurement of their residual equation arrives:
//    each integrated state is initialised by solving the residual equation for it (R from
//    the GPS fix) or else from its differential constraint's known initial value (psi0);
//    the states are integrated at every step; at the first arrival after `window` the
//    residual equation is evaluated (a sample) and the next window starts there.
//  A known variable of the plan missing at a step (its sensor silent or excluded) ends the
//  window without a sample.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "orchard_localisation/constraint_model.hpp"

namespace orchard_localisation {

using Value = Eigen::VectorXd;

/// Vehicle parameters and estimator quantities the equations read besides their variables
/// (documented per equation in tractor_equations.cpp).
struct EquationContext {
  double dt = 0.0;                ///< s, the step of the generator's clock
  double wheelbase = 0.0;         ///< m
  double track = 0.0;             ///< m, rear wheel track
  double metres_per_count = 0.0;  ///< m per encoder count (gamma)
  Eigen::Vector2d gps_lever_arm = Eigen::Vector2d::Zero();  ///< antenna in base_link
  double heading = 0.0;    ///< rad, the estimator's (rotates the lever arm only)
  double gyro_bias = 0.0;  ///< rad/s, the estimator's gyro bias
  // Read by the generator for its samples' noise model only (not by the equations):
  double speed = 0.0;  ///< m/s, |speed| driven (the sample's distance)
  double steering = std::numeric_limits<double>::quiet_NaN();   ///< rad (NaN = unknown)
  double sigma_gps = std::numeric_limits<double>::quiet_NaN();  ///< m, of the fix (NaN: none)
};

/// Named variable values of one instant.
class Values {
 public:
  void set(const std::string& name, Value v) { values_[name] = std::move(v); }
  void set(const std::string& name, double v) { values_[name] = Value::Constant(1, v); }
  void erase(const std::string& name) { values_.erase(name); }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  /// Throws std::out_of_range naming the variable if absent.
  const Value& operator()(const std::string& name) const;
  double scalar(const std::string& name) const { return (*this)(name)(0); }
  void clear() { values_.clear(); }

 private:
  std::map<std::string, Value> values_;
};

/// The functions of one constraint equation.
struct Equation {
  using Fn = std::function<Value(const Values&, const EquationContext&)>;
  /// Solved forms: unknown -> its value from the constraint's other variables.
  std::map<std::string, Fn> solve;
  /// Residual form (0 when the constraint holds): measured - predicted side.
  Fn residual;
  /// The predicted side of the residual form (its magnitude normalises the residual).
  Fn predicted;
  /// Differential constraints: the time derivative of the integrated state.
  Fn rate;
  std::string integrated;     ///< the integrated state (differential constraints)
  std::string initial_value;  ///< its known initial value (e.g. R0)
};

/// Equation name -> functions. `tractorEquations()` holds the chapter's (Table 1) and the
/// wheel-difference kinematics.
class EquationRegistry {
 public:
  void add(const std::string& name, Equation e) { equations_[name] = std::move(e); }
  const Equation* find(const std::string& name) const;
  std::vector<std::string> names() const;

 private:
  std::map<std::string, Equation> equations_;
};
const EquationRegistry& tractorEquations();

/// One computation of a plan: constraint `constraint` solved for `unknown` (integrate: a
/// differential constraint, the unknown is its integrated state).
struct PlanStep {
  std::string constraint, equation, unknown;
  bool integrate = false;
};

struct GeneratorPlan {
  std::vector<std::string> constraints;  ///< the set
  std::string residual_constraint, residual_equation;
  std::vector<PlanStep> steps;               ///< in computation order (states first)
  std::vector<std::string> knowns;           ///< known variables read at every step
  std::vector<std::string> initial_knowns;   ///< initial values read when a window starts
  std::vector<std::string> residual_knowns;  ///< known variables of the residual equation
  std::vector<std::string> step_knowns;      ///< known variables of the other constraints
  std::vector<std::string> unknowns;         ///< var(set)
  bool dynamic = false;
  /// e.g. "dL <- m1, theta <- m2, rho_b <- c3; residual m4".
  std::string describe() const;
};

/// Why no plan exists (thrown by planResidual; the caller adds file and field).
class PlanError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The plan of the set `constraints` of `model`: a complete matching of all but the residual
/// constraint onto the unknowns of the set, each constraint solved only for an unknown its
/// equation has a solved form for (a differential one only for its integrated state), in a
/// loop-free order. `residual_constraint` "" = the first constraint of the set (model order)
/// for which a plan exists, measurement constraints first.
GeneratorPlan planResidual(const ConstraintModel& model, const EquationRegistry& registry,
                           const std::vector<std::string>& constraints,
                           const std::string& residual_constraint = "");

/// One residual sample.
struct GeneratorSample {
  Value residual;                ///< measured - predicted (averaged over the window if algebraic)
  Value predicted;               ///< predicted side (its change over the window if dynamic)
  double duration = 0;           ///< s
  double distance = 0;           ///< m driven (sum of |ctx.speed| dt)
  double mean_abs_steering = 0;  ///< rad, mean |ctx.steering| (unknown counted as 0)
  double sigma_gps = std::numeric_limits<double>::quiet_NaN();  ///< m, max over the window
};

class SequentialResidualGenerator {
 public:
  SequentialResidualGenerator(GeneratorPlan plan, const EquationRegistry& registry, double window);
  const GeneratorPlan& plan() const { return plan_; }
  /// A step of the clock: `knowns` at this instant, ctx.dt since the last step. Algebraic
  /// plans may return a sample.
  std::optional<GeneratorSample> step(const Values& knowns, const EquationContext& ctx);
  /// The residual equation's measurement arrived (dynamic plans; a no-op otherwise).
  std::optional<GeneratorSample> measurement(double t, const Values& knowns,
                                             const EquationContext& ctx);
  /// True if the residual equation reads `known` (a dynamic plan is evaluated on it).
  bool evaluatedOn(const std::string& known) const;
  void reset();
  /// The values of the last evaluation (unknowns and knowns), for tests and diagnostics.
  const Values& values() const { return values_; }

 private:
  bool haveKnowns(const Values& knowns, bool initial) const;
  void solveAlgebraic(const Values& knowns, const EquationContext& ctx);
  void start(double t, const Values& knowns, const EquationContext& ctx);
  void accumulate(const EquationContext& ctx);
  GeneratorSample sampleOf(Value residual, Value predicted, double sigma_gps) const;

  GeneratorPlan plan_;
  std::vector<const Equation*> eq_;  ///< per step
  const Equation* residual_eq_ = nullptr;
  double window_;
  Values values_;
  bool started_ = false;
  double t0_ = 0.0, elapsed_ = 0.0, distance_ = 0.0, steering_ = 0.0;
  double sigma0_ = std::numeric_limits<double>::quiet_NaN();
  Value sum_residual_, sum_predicted_, predicted0_;
};

}  // namespace orchard_localisation
