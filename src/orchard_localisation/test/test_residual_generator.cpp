// The generic sequential residual generator: plans derived from constraint sets (matching,
// order, integral causality, loops, errors) and residuals against hand-derived ones, on a
// small model and on the tractor's (config/tractor_model.yaml, src/tractor_equations.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/constraint_model.hpp"
#include "orchard_localisation/residual_generator.hpp"
#include "orchard_localisation/residuals.hpp"

using namespace orchard_localisation;
using orchard_common::DataNode;

namespace {

const std::string kModel = std::string(ORCHARD_CONFIG_DIR) + "/tractor_model.yaml";

const ConstraintModel& tractor() {
  static const ConstraintModel m = ConstraintModel::loadFile(kModel);
  return m;
}

EquationContext vehicle() {
  EquationContext c;
  c.wheelbase = 1.9;
  c.track = 1.3;
  c.metres_per_count = 0.001;
  c.gps_lever_arm = Eigen::Vector2d(0.3, 0.0);
  return c;
}

Eigen::VectorXd v2(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

// A small dynamic model: x' = u (d1, integral), y1 = x (s1), y2 = u (s2), y3 = 2 x (s3).
constexpr const char* kSmall = R"(
unknowns: [x, u]
known: [y1, y2, y3, x0]
sensors: [s1, s2, s3]
constraints:
  - {name: d1, variables: [x, u, x0], differential: true, equation: small_integrate}
  - {name: e1, variables: [y1, x], sensor: s1, equation: small_y1}
  - {name: e2, variables: [y2, u], sensor: s2, equation: small_y2}
  - {name: e3, variables: [y3, x], sensor: s3, equation: small_y3}
  - {name: e4, variables: [y3, u], sensor: s3}
)";

EquationRegistry smallEquations() {
  EquationRegistry r;
  Equation d;
  d.rate = [](const Values& v, const EquationContext&) -> Value { return v("u"); };
  d.integrated = "x";
  d.initial_value = "x0";
  r.add("small_integrate", d);
  Equation y1;  // y1 = x
  y1.solve["x"] = [](const Values& v, const EquationContext&) -> Value { return v("y1"); };
  y1.predicted = [](const Values& v, const EquationContext&) -> Value { return v("x"); };
  y1.residual = [](const Values& v, const EquationContext&) -> Value { return v("y1") - v("x"); };
  r.add("small_y1", y1);
  Equation y2;  // y2 = u
  y2.solve["u"] = [](const Values& v, const EquationContext&) -> Value { return v("y2"); };
  y2.predicted = [](const Values& v, const EquationContext&) -> Value { return v("u"); };
  y2.residual = [](const Values& v, const EquationContext&) -> Value { return v("y2") - v("u"); };
  r.add("small_y2", y2);
  Equation y3;  // y3 = 2 x: only the residual form (not solved for x)
  y3.predicted = [](const Values& v, const EquationContext&) -> Value { return 2.0 * v("x"); };
  y3.residual = [](const Values& v, const EquationContext&) -> Value {
    return v("y3") - 2.0 * v("x");
  };
  r.add("small_y3", y3);
  return r;
}

ConstraintModel small() {
  return ConstraintModel::fromNode(DataNode::loadString(kSmall, "small.yaml"));
}

}  // namespace

TEST(ResidualGenerator, PlansFollowTheMatchingAndIntegralCausality) {
  const auto reg = smallEquations();
  // {d1, e1, e2}: u from e2, x integrated (d1), residual e1 (measurement first).
  const GeneratorPlan p = planResidual(small(), reg, {"d1", "e1", "e2"});
  EXPECT_EQ(p.residual_constraint, "e1");
  EXPECT_TRUE(p.dynamic);
  ASSERT_EQ(p.steps.size(), 2u);
  EXPECT_EQ(p.steps[0].unknown, "x");  // integrated states first
  EXPECT_TRUE(p.steps[0].integrate);
  EXPECT_EQ(p.steps[1].constraint, "e2");
  EXPECT_EQ(p.describe(), "x <-int- d1, u <- e2; residual e1");
  // e1 solved for x as residual e2 would need d1 solved for u: differentiation, refused.
  EXPECT_THROW(planResidual(small(), reg, {"d1", "e1", "e2"}, "e2"), PlanError);
  // Not minimal (redundancy 2): no single residual generator.
  EXPECT_THROW(planResidual(small(), reg, {"d1", "e1", "e2", "e3"}), PlanError);
  // e3 has no solved form for x; as the residual equation it works.
  EXPECT_EQ(planResidual(small(), reg, {"d1", "e2", "e3"}).residual_constraint, "e3");
  // e4 names no equation.
  try {
    planResidual(small(), reg, {"e2", "e4"}, "e4");
    FAIL();
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("e4 names no equation"), std::string::npos) << e.what();
  }
  EXPECT_THROW(planResidual(small(), reg, {"d1", "e9"}), PlanError);
  EXPECT_THROW(planResidual(small(), reg, {"d1", "e1", "e2"}, "e3"), PlanError);  // not in set
}

TEST(ResidualGenerator, SmallDynamicModelAgainstTheHandDerivedResidual) {
  // x' = u, y2 = u, y1 = x: over a window from t0, r = y1(t1) - y1(t0) - int y2 dt (x
  // initialised from the residual equation e1, x0 not needed). u = 0.5 m/s, dt = 0.01 s.
  const auto reg = smallEquations();
  SequentialResidualGenerator g(planResidual(small(), reg, {"d1", "e1", "e2"}), reg, 1.0);
  EquationContext ctx;
  ctx.dt = 0.01;
  const double u = 0.5, bias = 0.2;  // y1 has a constant offset: differenced out
  Values k;
  k.set("y1", 3.0 + bias);
  EXPECT_FALSE(g.measurement(0.0, k, ctx));
  double x = 3.0;
  std::optional<GeneratorSample> s;
  for (int i = 1; i <= 200 && !s; ++i) {
    Values st;
    st.set("y2", u);
    EXPECT_FALSE(g.step(st, ctx));
    x += u * ctx.dt;
    if (i % 10 == 0) {  // y1 at 10 Hz
      Values m;
      m.set("y1", x + bias + (i == 100 ? 0.05 : 0.0));  // a 5 cm fault at t = 1 s
      s = g.measurement(i * ctx.dt, m, ctx);
    }
  }
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->duration, 1.0, 1e-9);
  EXPECT_NEAR(s->residual(0), 0.05, 1e-9);  // exactly the fault
  EXPECT_NEAR(s->predicted(0), 0.5, 1e-9);  // the predicted change of y1
  // A gap of y2 (its sensor silent) ends the window: no sample across it.
  Values none;
  EXPECT_FALSE(g.step(none, ctx));
  Values m;
  m.set("y1", x);
  EXPECT_FALSE(g.measurement(2.1, m, ctx));  // restarts only
}

TEST(ResidualGenerator, TractorTurnRatesAgainstTheHandDerivedResiduals) {
  const auto& reg = tractorEquations();
  // {m1, m2, m4, c3}: r = (rho_gyro - b) - v tan(theta) / L.
  const GeneratorPlan ps = planResidual(tractor(), reg, {"m1", "m2", "m4", "c3"}, "m4");
  EXPECT_EQ(ps.describe(), "dL <- m1, theta <- m2, rho_b <- c3; residual m4");
  EXPECT_FALSE(ps.dynamic);
  // {m1, m4, c7}: r = (rho_gyro - b) - (dR - dL) / (track dt); theta is not read.
  // m1 (first in model order) cannot be the residual: c7 has no solved form for dL.
  EXPECT_THROW(planResidual(tractor(), reg, {"m1", "m4", "c7"}, "m1"), PlanError);
  const GeneratorPlan pw4 = planResidual(tractor(), reg, {"m1", "m4", "c7"});
  EXPECT_EQ(pw4.residual_constraint, "m4");
  EXPECT_EQ(std::find(pw4.knowns.begin(), pw4.knowns.end(), "theta_meas"), pw4.knowns.end());

  SequentialResidualGenerator gs(ps, reg, 0.1), gw(pw4, reg, 0.5);
  EquationContext ctx = vehicle();
  ctx.dt = 0.02;
  ctx.gyro_bias = 0.01;
  const double v = 1.5, theta = 0.2, w = v * std::tan(theta) / 1.9, gyro_fault = 0.004;
  // Wheels at radius R -+ track/2 of the turn R = v / w.
  const double radius = v / w;
  const double dl = (radius - 0.65) * w * ctx.dt, dr = (radius + 0.65) * w * ctx.dt;
  Values k;
  k.set("n_enc", v2(dl / 0.001, dr / 0.001));
  k.set("theta_meas", theta);
  k.set("rho_gyro", w + 0.01 + gyro_fault);
  std::optional<GeneratorSample> ss, sw;
  for (int i = 0; i < 25; ++i) {
    if (auto s = gs.step(k, ctx)) ss = s;
    if (auto s = gw.step(k, ctx)) sw = s;
  }
  ASSERT_TRUE(ss);
  ASSERT_TRUE(sw);
  EXPECT_NEAR(ss->duration, 0.1, 1e-9);
  EXPECT_NEAR(ss->residual(0), gyro_fault, 1e-9);
  EXPECT_NEAR(ss->predicted(0), w, 1e-9);
  EXPECT_NEAR(sw->duration, 0.5, 1e-9);
  EXPECT_NEAR(sw->residual(0), gyro_fault, 1e-9);
  // A steering offset moves the steering residual only.
  k.set("theta_meas", theta + 0.02);
  for (int i = 0; i < 25; ++i) {
    if (auto s = gs.step(k, ctx)) ss = s;
    if (auto s = gw.step(k, ctx)) sw = s;
  }
  EXPECT_NEAR(ss->residual(0), gyro_fault + w - v * std::tan(theta + 0.02) / 1.9, 1e-9);
  EXPECT_NEAR(sw->residual(0), gyro_fault, 1e-9);
  // The gyro silent: no sample.
  k.erase("rho_gyro");
  for (int i = 0; i < 25; ++i) EXPECT_FALSE(gs.step(k, ctx));
}

TEST(ResidualGenerator, TractorDisplacementOnAQuarterCircle) {
  // {m1, m2, m3, c1, c2, c3, c4, c5}, residual m3: the antenna displacement from GPS vs the
  // dead-reckoned one. A quarter circle of radius 2 (ds = pi, heading 0 -> pi/2) with the
  // antenna 0.3 m ahead: base_link goes from (0, 0) to (2, 2), the antenna from (0.3, 0) to
  // (2, 2.3): the predicted change is (1.7, 2.3) (explicit Euler: O(dt)).
  const auto& reg = tractorEquations();
  const GeneratorPlan p =
      planResidual(tractor(), reg, {"m1", "m2", "m3", "c1", "c2", "c3", "c4", "c5"}, "m3");
  EXPECT_TRUE(p.dynamic);
  EXPECT_EQ(p.initial_knowns, std::vector<std::string>{"psi0"});  // R from m3, psi from psi0
  SequentialResidualGenerator g(p, reg, 3.0);
  EquationContext ctx = vehicle();
  const double wb = 1.9, radius = 2.0, theta = std::atan(wb / radius);
  const double T = 4.0, v = 0.5 * M_PI * radius / T, dt = 0.001, scale_fault = 0.05;
  Eigen::Vector2d antenna(0.3, 0.0);
  Values m;
  m.set("R_gps", Eigen::VectorXd(antenna));
  m.set("psi0", 0.0);
  m.set("theta_meas", theta);
  ctx.heading = 0.0;
  ctx.sigma_gps = 0.02;
  EXPECT_FALSE(g.measurement(0.0, m, ctx));
  const int n = static_cast<int>(std::lround(T / dt));
  for (int i = 1; i <= n; ++i) {
    const double ds = v * dt * (1.0 + scale_fault);  // the encoders read 5 % long
    Values k;
    k.set("n_enc", v2(ds / 0.001, ds / 0.001));
    k.set("theta_meas", theta);
    ctx.dt = dt;
    ctx.speed = v;
    EXPECT_FALSE(g.step(k, ctx));
  }
  const Eigen::Vector2d end = Eigen::Vector2d(2.0, 2.0) + Eigen::Vector2d(0.0, 0.3);
  m.set("R_gps", Eigen::VectorXd(end));
  ctx.heading = 0.5 * M_PI;
  const auto s = g.measurement(T, m, ctx);
  ASSERT_TRUE(s);
  // Dead reckoning with the 5 % long encoders: base_link chord 2 sqrt(2) x 1.05 along the
  // diagonal (the heading integrates the steering model from the same long distance: it
  // turns 5 % too far, 4.5 deg), the lever arm rotated by the measured heading.
  const double psi_end = 0.5 * M_PI * 1.05;
  const Eigen::Vector2d base_end(radius * std::sin(psi_end), radius * (1.0 - std::cos(psi_end)));
  const Eigen::Vector2d predicted = base_end + Eigen::Vector2d(0.0, 0.3) - antenna;
  EXPECT_NEAR(s->predicted(0), predicted.x(), 5e-3);
  EXPECT_NEAR(s->predicted(1), predicted.y(), 5e-3);
  EXPECT_NEAR(s->residual(0), (end - antenna - predicted).x(), 5e-3);
  EXPECT_NEAR(s->residual(1), (end - antenna - predicted).y(), 5e-3);
  EXPECT_NEAR(s->distance, v * T, 1e-6);
  EXPECT_NEAR(s->sigma_gps, 0.02, 1e-12);
  // The tested component along the motion: the scale fault shortens the GPS displacement
  // against the dead-reckoned one by about 5 % of the chord.
  const auto [along, length] = testedComponent(*s, ResidualComponent::kAlongMotion);
  EXPECT_NEAR(length, s->predicted.norm(), 1e-12);
  EXPECT_LT(along, -0.8 * 0.05 * std::hypot(1.7, 2.3));
  EXPECT_GT(along, -1.2 * 0.05 * std::hypot(1.7, 2.3));
  // Fault-free: the same drive with the true encoder scale gives |r| at Euler's error.
  SequentialResidualGenerator h(p, reg, 3.0);
  m.set("R_gps", Eigen::VectorXd(antenna));
  ctx.heading = 0.0;
  h.measurement(0.0, m, ctx);
  for (int i = 1; i <= n; ++i) {
    Values k;
    k.set("n_enc", v2(v * dt / 0.001, v * dt / 0.001));
    k.set("theta_meas", theta);
    h.step(k, ctx);
  }
  m.set("R_gps", Eigen::VectorXd(end));
  ctx.heading = 0.5 * M_PI;
  const auto f = h.measurement(T, m, ctx);
  ASSERT_TRUE(f);
  EXPECT_LT(f->residual.norm(), 5e-3);
}

TEST(ResidualGenerator, EveryShippedSequentialResidualHasAPlan) {
  // The shipped residual file: its sequential residuals are planned at load, each from an
  // MSO set (one more constraint than unknowns, every constraint in M+).
  const ResidualModel m =
      ResidualModel::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/residuals.yaml", tractor(),
                              {"gps", "gyro", "encoder", "steering", "laser_rows"});
  int sequential = 0;
  for (const auto& r : m.residuals) {
    if (r.kind != ResidualKind::kSequential) continue;
    ++sequential;
    ASSERT_TRUE(r.plan) << r.name;
    EXPECT_EQ(r.plan->constraints.size(), r.plan->unknowns.size() + 1) << r.name;
  }
  EXPECT_EQ(sequential, 3);
}
