#include "orchard_localisation/residual_generator.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "names.hpp"
#include "orchard_localisation/structural_analysis.hpp"

namespace orchard_localisation {

namespace {

using names::contains;
using names::joined;

const Constraint& constraintOf(const ConstraintModel& model, const std::string& name) {
  for (const auto& c : model.constraints())
    if (c.name == name) return c;
  throw PlanError("constraint " + name + " is not in the constraint model " + model.source());
}

const Equation& equationOf(const Constraint& c, const EquationRegistry& registry) {
  if (c.equation.empty())
    throw PlanError("constraint " + c.name + " names no equation (field `equation`)");
  const Equation* e = registry.find(c.equation);
  if (!e)
    throw PlanError("constraint " + c.name + ": unknown equation " + c.equation +
                    " (registered: " + joined(registry.names()) + ")");
  return *e;
}

// The unknowns constraint c may be solved for in a plan.
std::vector<std::string> solvableUnknowns(const ConstraintModel& model, const Constraint& c,
                                          const Equation& e) {
  std::vector<std::string> out;
  if (c.differential) {
    // Integral causality: only the integrated state, and only with a rate function.
    if (e.rate && !e.integrated.empty() && contains(c.variables, e.integrated) &&
        (c.solvable_for.empty() || contains(c.solvable_for, e.integrated)))
      out.push_back(e.integrated);
    return out;
  }
  for (const auto& v : c.variables)
    if (model.isUnknown(v) && e.solve.count(v) &&
        (c.solvable_for.empty() || contains(c.solvable_for, v)))
      out.push_back(v);
  return out;
}

GeneratorPlan planWith(const ConstraintModel& model, const EquationRegistry& registry,
                       const std::vector<std::string>& set, const std::string& residual) {
  GeneratorPlan plan;
  plan.constraints = set;
  plan.residual_constraint = residual;
  const Constraint& rc = constraintOf(model, residual);
  const Equation& re = equationOf(rc, registry);
  if (!re.residual)
    throw PlanError("equation " + rc.equation + " of " + residual + " has no residual form");
  plan.residual_equation = rc.equation;
  for (const auto& v : rc.variables)
    if (!model.isUnknown(v)) plan.residual_knowns.push_back(v);

  // var(set), model order.
  for (const auto& u : model.unknowns())
    for (const auto& name : set)
      if (contains(constraintOf(model, name).variables, u)) {
        plan.unknowns.push_back(u);
        break;
      }
  std::vector<std::string> rest;
  for (const auto& name : set)
    if (name != residual) rest.push_back(name);
  if (rest.size() != plan.unknowns.size())
    throw PlanError("the set has " + std::to_string(set.size()) + " constraints in " +
                    std::to_string(plan.unknowns.size()) +
                    " unknowns: a residual generator needs a minimal set (one more constraint "
                    "than unknowns)");

  // Bipartite graph of the rest with the solvable edges only; a complete matching.
  BipartiteGraph g;
  g.unknowns = plan.unknowns;
  for (const auto& name : rest) {
    const Constraint& c = constraintOf(model, name);
    const Equation& e = equationOf(c, registry);
    g.constraints.push_back(name);
    std::vector<int> adj;
    for (const auto& u : solvableUnknowns(model, c, e))
      adj.push_back(static_cast<int>(std::find(plan.unknowns.begin(), plan.unknowns.end(), u) -
                                     plan.unknowns.begin()));
    std::sort(adj.begin(), adj.end());
    g.adjacency.push_back(adj);
  }
  std::vector<int> all(rest.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const Matching m = maximumMatching(g, all);
  if (m.size != static_cast<int>(plan.unknowns.size())) {
    std::vector<std::string> unmatched;
    for (std::size_t u = 0; u < plan.unknowns.size(); ++u)
      if (m.unknown_to_constraint[u] < 0) unmatched.push_back(plan.unknowns[u]);
    throw PlanError("with " + residual + " as the residual equation no constraint left gives " +
                    joined(unmatched) + " (no solved form, or integral causality)");
  }

  // Order: integrated states first (known from the previous step), then the algebraic
  // steps in dependency order (Kahn); a cycle is an algebraic loop.
  std::vector<PlanStep> algebraic;
  std::vector<std::vector<std::string>> needs;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const Constraint& c = constraintOf(model, rest[i]);
    PlanStep s{c.name, c.equation, plan.unknowns[m.constraint_to_unknown[i]], c.differential};
    if (s.integrate) {
      plan.steps.push_back(s);
      plan.dynamic = true;
      continue;
    }
    std::vector<std::string> n;
    for (const auto& v : c.variables)
      if (model.isUnknown(v) && v != s.unknown) n.push_back(v);
    algebraic.push_back(s);
    needs.push_back(n);
  }
  std::set<std::string> known_now;
  for (const auto& s : plan.steps) known_now.insert(s.unknown);
  std::vector<bool> done(algebraic.size(), false);
  for (std::size_t round = 0; round < algebraic.size(); ++round) {
    bool progress = false;
    for (std::size_t i = 0; i < algebraic.size(); ++i) {
      if (done[i]) continue;
      if (std::all_of(needs[i].begin(), needs[i].end(),
                      [&](const std::string& v) { return known_now.count(v) > 0; })) {
        done[i] = true;
        progress = true;
        known_now.insert(algebraic[i].unknown);
        plan.steps.push_back(algebraic[i]);
      }
    }
    if (!progress) break;
  }
  if (std::find(done.begin(), done.end(), false) != done.end()) {
    std::vector<std::string> loop;
    for (std::size_t i = 0; i < algebraic.size(); ++i)
      if (!done[i]) loop.push_back(algebraic[i].constraint);
    throw PlanError("algebraic loop among " + joined(loop) + " with " + residual +
                    " as the residual equation");
  }

  // Known variables: every step's and the residual equation's, except the initial values
  // of integrated states (read when a window starts, unless the residual equation gives
  // the state).
  std::vector<std::string> initial;
  for (const auto& s : plan.steps) {
    if (!s.integrate) continue;
    const Equation& e = *registry.find(s.equation);
    if (!e.initial_value.empty()) initial.push_back(e.initial_value);
    if (re.solve.count(s.unknown)) continue;  // initialised from the residual equation
    if (e.initial_value.empty())
      throw PlanError("integrated state " + s.unknown + " of " + s.constraint +
                      " has neither an initial value nor a solved form in " + residual);
    plan.initial_knowns.push_back(e.initial_value);
  }
  for (const auto& name : set)
    for (const auto& v : constraintOf(model, name).variables)
      if (!model.isUnknown(v) && !contains(initial, v)) {
        if (!contains(plan.knowns, v)) plan.knowns.push_back(v);
        if (name != residual && !contains(plan.step_knowns, v)) plan.step_knowns.push_back(v);
      }
  return plan;
}

}  // namespace

const Value& Values::operator()(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw std::out_of_range("no value for variable " + name);
  return it->second;
}

const Equation* EquationRegistry::find(const std::string& name) const {
  const auto it = equations_.find(name);
  return it == equations_.end() ? nullptr : &it->second;
}

std::vector<std::string> EquationRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& [name, e] : equations_) out.push_back(name);
  return out;
}

std::string GeneratorPlan::describe() const {
  std::string out;
  for (const auto& s : steps)
    out +=
        (out.empty() ? "" : ", ") + s.unknown + (s.integrate ? " <-int- " : " <- ") + s.constraint;
  return out + "; residual " + residual_constraint;
}

GeneratorPlan planResidual(const ConstraintModel& model, const EquationRegistry& registry,
                           const std::vector<std::string>& constraints,
                           const std::string& residual_constraint) {
  if (constraints.empty()) throw PlanError("empty constraint set");
  for (const auto& c : constraints) {
    constraintOf(model, c);
    if (std::count(constraints.begin(), constraints.end(), c) > 1)
      throw PlanError("constraint " + c + " listed twice");
  }
  if (!residual_constraint.empty()) {
    if (!contains(constraints, residual_constraint))
      throw PlanError("residual equation " + residual_constraint + " is not in the set");
    return planWith(model, registry, constraints, residual_constraint);
  }
  // Measurement constraints first (a residual "measured - predicted"), model order.
  std::vector<std::string> order;
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& c : model.constraints())
      if (contains(constraints, c.name) && (c.sensor.empty() == (pass == 1)))
        order.push_back(c.name);
  std::string reasons;
  for (const auto& e : order) {
    try {
      return planWith(model, registry, constraints, e);
    } catch (const PlanError& err) {
      reasons += std::string(reasons.empty() ? "" : "; ") + err.what();
    }
  }
  throw PlanError("no residual equation of the set gives a plan: " + reasons);
}

// ------------------------------------------------------------------------ run time

SequentialResidualGenerator::SequentialResidualGenerator(GeneratorPlan plan,
                                                         const EquationRegistry& registry,
                                                         double window)
    : plan_(std::move(plan)), window_(window) {
  for (const auto& s : plan_.steps) {
    const Equation* e = registry.find(s.equation);
    if (!e) throw PlanError("unknown equation " + s.equation);
    eq_.push_back(e);
  }
  residual_eq_ = registry.find(plan_.residual_equation);
  if (!residual_eq_ || !residual_eq_->residual || !residual_eq_->predicted)
    throw PlanError("equation " + plan_.residual_equation + " has no residual form");
}

bool SequentialResidualGenerator::evaluatedOn(const std::string& known) const {
  return contains(plan_.residual_knowns, known);
}

bool SequentialResidualGenerator::haveKnowns(const Values& knowns, bool initial) const {
  // Steps: every known except, for a dynamic plan, those only its residual equation reads
  // (they come with the evaluations). Evaluations (initial): those plus the initial values.
  if (initial) {
    for (const auto& v : plan_.residual_knowns)
      if (!knowns.has(v)) return false;
    for (const auto& v : plan_.initial_knowns)
      if (!knowns.has(v)) return false;
    return true;
  }
  for (const auto& v : plan_.dynamic ? plan_.step_knowns : plan_.knowns)
    if (!knowns.has(v)) return false;
  return true;
}

void SequentialResidualGenerator::solveAlgebraic(const Values& knowns, const EquationContext& ctx) {
  for (const auto& v : plan_.knowns)
    if (knowns.has(v)) values_.set(v, knowns(v));
  for (std::size_t i = 0; i < plan_.steps.size(); ++i)
    if (!plan_.steps[i].integrate)
      values_.set(plan_.steps[i].unknown, eq_[i]->solve.at(plan_.steps[i].unknown)(values_, ctx));
}

void SequentialResidualGenerator::reset() {
  started_ = false;
  elapsed_ = distance_ = steering_ = 0.0;
  sum_residual_.resize(0);
  sum_predicted_.resize(0);
}

void SequentialResidualGenerator::start(double t, const Values& knowns,
                                        const EquationContext& ctx) {
  // The states: from the residual equation's measurement where it can be solved for them
  // (R from R_gps), else from their known initial values (psi0). The algebraic unknowns
  // follow at the next step.
  for (const auto& v : plan_.residual_knowns) values_.set(v, knowns(v));
  for (std::size_t i = 0; i < plan_.steps.size(); ++i) {
    const PlanStep& s = plan_.steps[i];
    if (!s.integrate) continue;
    values_.set(s.unknown, residual_eq_->solve.count(s.unknown)
                               ? residual_eq_->solve.at(s.unknown)(values_, ctx)
                               : knowns(eq_[i]->initial_value));
  }
  try {
    predicted0_ = residual_eq_->predicted(values_, ctx);
  } catch (const std::out_of_range&) {
    reset();  // the residual equation reads an algebraic unknown not computed yet
    return;
  }
  started_ = true;
  t0_ = t;
  elapsed_ = distance_ = steering_ = 0.0;
  sigma0_ = ctx.sigma_gps;
}

void SequentialResidualGenerator::accumulate(const EquationContext& ctx) {
  elapsed_ += ctx.dt;
  distance_ += std::abs(ctx.speed) * ctx.dt;
  if (std::isfinite(ctx.steering)) steering_ += std::abs(ctx.steering) * ctx.dt;
}

GeneratorSample SequentialResidualGenerator::sampleOf(Value residual, Value predicted,
                                                      double sigma_gps) const {
  GeneratorSample s;
  s.residual = std::move(residual);
  s.predicted = std::move(predicted);
  s.duration = elapsed_;
  s.distance = distance_;
  s.mean_abs_steering = elapsed_ > 0.0 ? steering_ / elapsed_ : 0.0;
  s.sigma_gps = sigma_gps;
  return s;
}

std::optional<GeneratorSample> SequentialResidualGenerator::step(const Values& knowns,
                                                                 const EquationContext& ctx) {
  if (!haveKnowns(knowns, false) || !(ctx.dt > 0.0)) {
    reset();
    return std::nullopt;
  }
  if (!plan_.dynamic) {
    solveAlgebraic(knowns, ctx);
    const Value r = residual_eq_->residual(values_, ctx);
    const Value p = residual_eq_->predicted(values_, ctx);
    if (sum_residual_.size() != r.size()) sum_residual_ = Value::Zero(r.size());
    if (sum_predicted_.size() != p.size()) sum_predicted_ = Value::Zero(p.size());
    sum_residual_ += r * ctx.dt;
    sum_predicted_ += p * ctx.dt;
    accumulate(ctx);
    if (elapsed_ < window_ - 1e-6) return std::nullopt;
    GeneratorSample s =
        sampleOf(sum_residual_ / elapsed_, sum_predicted_ / elapsed_, ctx.sigma_gps);
    reset();
    return s;
  }
  if (!started_) return std::nullopt;
  // States at this step's start, the algebraic unknowns, then explicit Euler.
  solveAlgebraic(knowns, ctx);
  for (std::size_t i = 0; i < plan_.steps.size(); ++i)
    if (plan_.steps[i].integrate) {
      const std::string& x = plan_.steps[i].unknown;
      values_.set(x, values_(x) + eq_[i]->rate(values_, ctx) * ctx.dt);
    }
  accumulate(ctx);
  return std::nullopt;
}

std::optional<GeneratorSample> SequentialResidualGenerator::measurement(
    double t, const Values& knowns, const EquationContext& ctx) {
  if (!plan_.dynamic) return std::nullopt;
  if (!haveKnowns(knowns, true)) {
    reset();
    return std::nullopt;
  }
  std::optional<GeneratorSample> out;
  const bool gap = started_ && t - t0_ > 1.5 * window_;
  if (started_ && !gap) {
    if (elapsed_ < window_ - 1e-6) return std::nullopt;
    // The states and algebraic unknowns of the last step, this measurement.
    for (const auto& v : plan_.residual_knowns) values_.set(v, knowns(v));
    const double sg = std::isnan(sigma0_)         ? ctx.sigma_gps
                      : std::isnan(ctx.sigma_gps) ? sigma0_
                                                  : std::max(sigma0_, ctx.sigma_gps);
    out = sampleOf(residual_eq_->residual(values_, ctx),
                   residual_eq_->predicted(values_, ctx) - predicted0_, sg);
  }
  start(t, knowns, ctx);
  return out;
}

}  // namespace orchard_localisation
