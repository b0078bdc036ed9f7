// Tests of LocalisationEkf: hand-computed Kalman update, row-line geometry, exact arcs,
// analytic Jacobians (checked by MRPT against numeric ones), consistency (NEES, NIS) and
// accuracy on drives simulated here with the noise of the orchard_sim sensor models, gyro
// bias convergence, rejection of non-finite input.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <vector>

#include "orchard_common/geometry.hpp"
#include "orchard_localisation/ekf.hpp"

using orchard_localisation::EkfParameters;
using orchard_localisation::EkfStatus;
using orchard_localisation::LocalisationEkf;

namespace {

using StateVector = LocalisationEkf::StateVector;
using StateMatrix = LocalisationEkf::StateMatrix;
constexpr int kN = LocalisationEkf::kStateSize;

bool isSpd(const StateMatrix& P) {
  if ((P - P.transpose()).cwiseAbs().maxCoeff() != 0.0) return false;  // exactly symmetric
  Eigen::LLT<StateMatrix> llt(P);
  return llt.info() == Eigen::Success;
}

/// Chi-square quantile, Wilson-Hilferty approximation (relative error < 1e-3 for the
/// degrees of freedom >= 100 used here).
double chi2Quantile(double p, double dof) {
  // Standard normal quantile (Acklam's rational approximation is overkill for 0.025/0.975).
  const double z = p > 0.5 ? 1.959963985 : -1.959963985;
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

// ---------------------------------------------------------------- simulated drive
// Truth: the rear-axle bicycle model (orchard_sim::Tractor kinematics, wheelbase 1.9 m),
// 2 m/s with a sinusoidal steering angle (S-curves, |alpha| <= 0.3 rad), integrated at
// 100 Hz. Sensors with the orchard_sim noise (sensors.hpp): gyro 100 Hz, 2 mrad/s white,
// bias (constant + 0.1 mrad/s/sqrt(s) walk); encoders 50 Hz with the odometry model's
// distance noise var = 0.02^2 |ds| and a scale error drawn from the filter's prior; GPS
// 10 Hz RTK fixed, antenna lever arm (0.3, 0), its error a Gauss-Markov process of 2 cm and
// the filter's time constant plus 1 cm of white noise: the filter's model, so that
// consistency is tested where it must hold (the localiser tests cover other error models).
struct DriveConfig {
  double duration = 60.0;
  double gps_sigma = 0.01;                                       ///< white, per axis
  double gps_bias_sigma = 0.02;                                  ///< Gauss-Markov, per axis
  double true_scale = std::numeric_limits<double>::quiet_NaN();  ///< NaN: from the prior
  double true_bias = std::numeric_limits<double>::quiet_NaN();   ///< NaN: drawn from the prior
  double bias_walk = 0.0001;
  bool random_initial_error = true;
};

struct DriveResult {
  std::vector<double> nees;     ///< at each whole second, after the GPS update
  std::vector<double> gps_nis;  ///< every GPS update
  std::vector<double> lateral;  ///< lateral error of base_link at every GPS update
  double final_nees = 0.0;
  double final_bias_error = 0.0, final_bias_sigma = 0.0;
  double final_scale_error = 0.0, final_scale_sigma = 0.0;
  bool covariance_spd = true;
};

constexpr double kWheelbase = 1.9;
constexpr double kGyroSigma = 0.002;
constexpr double kInitialPosSigma = 0.05, kInitialYawSigma = 0.02, kInitialBiasSigma = 0.002;

DriveResult simulateDrive(const DriveConfig& cfg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  EkfParameters params;  // defaults = the noise simulated below
  LocalisationEkf ekf(params);

  double x = 10.0, y = 5.0, yaw = 0.3;
  double bias = std::isnan(cfg.true_bias) ? kInitialBiasSigma * n01(rng) : cfg.true_bias;
  const double scale =
      std::isnan(cfg.true_scale) ? params.encoder_scale_sigma * n01(rng) : cfg.true_scale;
  Eigen::Vector2d gnss_error = cfg.gps_bias_sigma * Eigen::Vector2d(n01(rng), n01(rng));
  const Eigen::Vector2d lever(0.3, 0.0);

  Eigen::Matrix3d P0 =
      Eigen::Vector3d(kInitialPosSigma * kInitialPosSigma, kInitialPosSigma * kInitialPosSigma,
                      kInitialYawSigma * kInitialYawSigma)
          .asDiagonal();
  Eigen::Vector3d pose0(x, y, yaw);
  if (cfg.random_initial_error)
    pose0 += Eigen::Vector3d(kInitialPosSigma * n01(rng), kInitialPosSigma * n01(rng),
                             kInitialYawSigma * n01(rng));
  ekf.setGnssErrorModel(cfg.gps_bias_sigma, true);
  ekf.reset(pose0, P0, 0.0, kInitialBiasSigma);

  DriveResult out;
  const double v = 2.0, dt_truth = 0.01;
  const int steps = static_cast<int>(std::lround(cfg.duration / dt_truth));
  double gyro_sum = 0.0, ds_sum = 0.0;
  int gyro_n = 0;
  for (int k = 1; k <= steps; ++k) {
    const double t = k * dt_truth;
    const double alpha = 0.3 * std::sin(2.0 * M_PI * t / 20.0);
    const double rate = v * std::tan(alpha) / kWheelbase;
    // Truth: exact arc over the 10 ms step.
    const double dpsi = rate * dt_truth, ds = v * dt_truth;
    const double c = std::abs(dpsi) < 1e-9 ? 1.0 : std::sin(0.5 * dpsi) / (0.5 * dpsi);
    x += ds * c * std::cos(yaw + 0.5 * dpsi);
    y += ds * c * std::sin(yaw + 0.5 * dpsi);
    yaw = orchard_common::wrapAngle(yaw + dpsi);
    // Gyro sample for this 10 ms (white noise + current bias), bias walk.
    gyro_sum += rate + bias + kGyroSigma * n01(rng);
    ++gyro_n;
    bias += cfg.bias_walk * std::sqrt(dt_truth) * n01(rng);
    ds_sum += ds;
    if (k % 2 == 0) {  // 50 Hz encoders: predict with the mean gyro of the interval
      const double dt = 0.02;
      const double ds_meas =
          ds_sum / (1.0 + scale) + params.sigma_distance * std::sqrt(ds_sum) * n01(rng);
      EXPECT_EQ(ekf.predictWithGyro(dt, ds_meas / dt, gyro_sum / gyro_n), EkfStatus::Ok);
      gyro_sum = 0.0;
      gyro_n = 0;
      ds_sum = 0.0;
    }
    if (k % 10 == 0) {  // 10 Hz GPS
      const double phi = std::exp(-0.1 / params.gnss_bias_time_constant);
      gnss_error = phi * gnss_error + cfg.gps_bias_sigma * std::sqrt(1.0 - phi * phi) *
                                          Eigen::Vector2d(n01(rng), n01(rng));
      const Eigen::Vector2d antenna(x + std::cos(yaw) * lever[0], y + std::sin(yaw) * lever[0]);
      const Eigen::Vector2d z =
          antenna + gnss_error + cfg.gps_sigma * Eigen::Vector2d(n01(rng), n01(rng));
      const Eigen::Matrix2d R = cfg.gps_sigma * cfg.gps_sigma * Eigen::Matrix2d::Identity();
      const auto r = ekf.updateGps(z, R, lever);
      EXPECT_EQ(r.status, EkfStatus::Ok);
      out.gps_nis.push_back(r.nis);
      const StateVector s = ekf.state();
      StateVector e;
      e << s[0] - x, s[1] - y, orchard_common::wrapAngle(s[2] - yaw), s[3] - bias,
          s[4] - gnss_error.x(), s[5] - gnss_error.y(), s[6] - scale;
      const StateMatrix P = ekf.covariance();
      out.covariance_spd = out.covariance_spd && isSpd(P);
      out.lateral.push_back(-std::sin(yaw) * e[0] + std::cos(yaw) * e[1]);
      const double nees = e.dot(P.llt().solve(e));
      if (k % 100 == 0) out.nees.push_back(nees);
      out.final_nees = nees;
      out.final_bias_error = e[3];
      out.final_bias_sigma = std::sqrt(P(3, 3));
      out.final_scale_error = e[6];
      out.final_scale_sigma = std::sqrt(P(6, 6));
    }
  }
  return out;
}

struct MonteCarlo {
  double mean_nees = 0.0, mean_final_nees = 0.0, mean_nis = 0.0, lateral_rms = 0.0;
  std::size_t nees_samples = 0, nis_samples = 0, runs = 0;
  bool spd = true;
};

const MonteCarlo& monteCarlo() {
  static const MonteCarlo mc = [] {
    MonteCarlo m;
    const int runs = 20;
    double lat2 = 0.0;
    std::size_t nlat = 0;
    for (int i = 0; i < runs; ++i) {
      const DriveResult r = simulateDrive(DriveConfig(), 1000 + static_cast<std::uint64_t>(i));
      for (double v : r.nees) m.mean_nees += v;
      for (double v : r.gps_nis) m.mean_nis += v;
      for (double v : r.lateral) lat2 += v * v;
      m.nees_samples += r.nees.size();
      m.nis_samples += r.gps_nis.size();
      nlat += r.lateral.size();
      m.mean_final_nees += r.final_nees;
      m.spd = m.spd && r.covariance_spd;
    }
    m.runs = runs;
    m.mean_nees /= static_cast<double>(m.nees_samples);
    m.mean_nis /= static_cast<double>(m.nis_samples);
    m.mean_final_nees /= runs;
    m.lateral_rms = std::sqrt(lat2 / static_cast<double>(nlat));
    return m;
  }();
  return mc;
}

}  // namespace

// (1) Linear case (zero lever arm): the Kalman update worked out by hand, with the GNSS error
// state (sigma 0.1: h = p + b, so S = P_pp + P_bb + R).
TEST(LocalisationEkf, GpsUpdateMatchesHandComputedKalmanUpdate) {
  LocalisationEkf ekf;
  Eigen::Matrix3d P;
  P << 0.03, 0.0, 0.005,  //
      0.0, 0.06, 0.0,     //
      0.005, 0.0, 0.01;
  ekf.setGnssErrorModel(0.1, true);
  ekf.reset(Eigen::Vector3d(1.0, 2.0, 0.5), P, 0.0, 0.001);
  // R = diag(0.01, 0.03): S = diag(0.05, 0.10); K_x = [0.6, 0, 0.1, 0, 0.2, 0, 0]',
  // K_y = [0, 0.6, 0, 0, 0, 0.1, 0]'.
  const auto r = ekf.updateGps(Eigen::Vector2d(1.4, 1.7),
                               Eigen::Vector2d(0.01, 0.03).asDiagonal().toDenseMatrix(),
                               Eigen::Vector2d::Zero());
  ASSERT_EQ(r.status, EkfStatus::Ok);
  EXPECT_NEAR(r.innovation[0], 0.4, 1e-12);
  EXPECT_NEAR(r.innovation[1], -0.3, 1e-12);
  EXPECT_NEAR(r.S(0, 0), 0.05, 1e-12);
  EXPECT_NEAR(r.S(1, 1), 0.10, 1e-12);
  EXPECT_NEAR(r.S(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(r.nis, 0.16 / 0.05 + 0.09 / 0.10, 1e-9);  // 4.1
  const StateVector x = ekf.state();
  EXPECT_NEAR(x[0], 1.0 + 0.6 * 0.4, 1e-12);
  EXPECT_NEAR(x[1], 2.0 - 0.6 * 0.3, 1e-12);
  EXPECT_NEAR(x[2], 0.5 + 0.1 * 0.4, 1e-12);
  EXPECT_NEAR(x[3], 0.0, 1e-12);
  EXPECT_NEAR(x[4], 0.2 * 0.4, 1e-12);  // the GNSS error takes its share
  EXPECT_NEAR(x[5], -0.1 * 0.3, 1e-12);
  const StateMatrix Pp = ekf.covariance();
  EXPECT_NEAR(Pp(0, 0), 0.03 * 0.4, 1e-12);                   // (1 - K_x) P_xx
  EXPECT_NEAR(Pp(1, 1), 0.06 * 0.4, 1e-12);                   // (1 - K_y) P_yy
  EXPECT_NEAR(Pp(2, 2), 0.01 - 0.005 * 0.005 / 0.05, 1e-12);  // P_pp - P_xp^2 / S_x
  EXPECT_NEAR(Pp(0, 2), 0.005 * 0.4, 1e-12);
  EXPECT_NEAR(Pp(0, 4), -0.03 * 0.01 / 0.05, 1e-12);  // position and GNSS error now correlated
  EXPECT_NEAR(Pp(4, 4), 0.01 - 0.01 * 0.01 / 0.05, 1e-12);
  EXPECT_NEAR(Pp(3, 3), 1e-6, 1e-15);
  EXPECT_TRUE(isSpd(Pp));

  // Lever arm l = (0.3, 0): h = p + A(psi) l + b, dh/dpsi = 0.3 (-sin psi, cos psi), so
  // S = H P H' + R gains 0.09 P_psipsi (-s, c)(-s, c)' and the psi-x cross terms.
  LocalisationEkf lever;
  const double psi = 0.5, s = std::sin(psi), c = std::cos(psi);
  lever.setGnssErrorModel(0.1, true);
  lever.reset(Eigen::Vector3d(1.0, 2.0, psi), P, 0.0, 0.001);
  const Eigen::Vector2d antenna(1.0 + 0.3 * c, 2.0 + 0.3 * s);
  const auto rl =
      lever.updateGps(antenna, 0.01 * Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.3, 0.0));
  ASSERT_EQ(rl.status, EkfStatus::Ok);
  EXPECT_NEAR(rl.innovation.norm(), 0.0, 1e-12);
  const Eigen::Vector2d j(-0.3 * s, 0.3 * c);
  Eigen::Matrix<double, 2, 3> H;
  H << 1.0, 0.0, j[0], 0.0, 1.0, j[1];
  const Eigen::Matrix2d S_hand =
      H * P * H.transpose() + (0.01 + 0.01) * Eigen::Matrix2d::Identity();
  EXPECT_LT((rl.S - S_hand).cwiseAbs().maxCoeff(), 1e-12);
}

// (2) Geometry: a row line measures the offset across the row, not along it.
TEST(LocalisationEkf, RowLineReducesLateralNotAlongRowVariance) {
  for (double line_angle : {0.0, M_PI / 4.0, 2.0}) {
    LocalisationEkf ekf;
    const double var0 = 0.25;  // isotropic 0.5 m position prior, uncorrelated with psi
    ekf.reset(Eigen::Vector3d(3.0, 4.0, line_angle + 0.05),
              Eigen::Vector3d(var0, var0, 0.01).asDiagonal().toDenseMatrix());
    const Eigen::Vector2d d(std::cos(line_angle), std::sin(line_angle));
    const Eigen::Vector2d n(-d[1], d[0]);
    const Eigen::Vector2d p0 =
        Eigen::Vector2d(3.0, 4.0) - 1.2 * n + 7.0 * d;  // base_link 1.2 m left
    const double var_off = 0.0004;                      // 2 cm
    const auto r = ekf.updateRowLine(p0, 2.5 * d, 1.25, 0.04, var_off, 1e-4);
    ASSERT_EQ(r.status, EkfStatus::Ok) << line_angle;
    EXPECT_NEAR(r.innovation[0], 0.05, 1e-12);
    EXPECT_NEAR(r.innovation[1], -0.01, 1e-12);
    const Eigen::Matrix2d Pxy = ekf.covariance().topLeftCorner<2, 2>();
    // Across: scalar update var0 * var_off / (var0 + var_off); along: untouched.
    EXPECT_NEAR(n.dot(Pxy * n), var0 * var_off / (var0 + var_off), 1e-12) << line_angle;
    EXPECT_NEAR(d.dot(Pxy * d), var0, 1e-12) << line_angle;
    EXPECT_NEAR(ekf.covariance()(2, 2), 0.01 * 1e-4 / (0.01 + 1e-4), 1e-12);
    // The offset moves the estimate across the row only.
    const Eigen::Vector2d moved = ekf.pose().head<2>() - Eigen::Vector2d(3.0, 4.0);
    EXPECT_NEAR(d.dot(moved), 0.0, 1e-12);
    EXPECT_NEAR(n.dot(moved), 0.05 * var0 / (var0 + var_off), 1e-12);
  }
}

// A bearing to a mapped tree (m6) from the laser mounted ahead of base_link: the innovation is
// the measured minus the predicted bearing; it informs the position across the line of sight
// only (var0 sigma^2 r^2 / (var0 + sigma^2 r^2) there, var0 along it), and the heading by the
// derivative of h, checked against finite differences of the predicted bearing (dry runs).
TEST(LocalisationEkf, TreeBearingInformsAcrossTheLineOfSight) {
  const Eigen::Vector3d mount(1.9, 0.2, 0.1);
  const Eigen::Vector3d pose(3.0, 4.0, 0.3);
  const double c = std::cos(pose.z()), s = std::sin(pose.z());
  const Eigen::Vector2d laser(pose.x() + c * mount.x() - s * mount.y(),
                              pose.y() + s * mount.x() + c * mount.y());
  const Eigen::Vector2d tree = laser + 3.0 * Eigen::Vector2d(std::cos(1.4), std::sin(1.4));
  const double true_bearing = 1.4 - pose.z() - mount.z();
  const double var0 = 0.04, var_b = 1e-5, r = 3.0;
  {
    LocalisationEkf ekf;
    ekf.reset(pose, Eigen::Vector3d(var0, var0, 1e-14).asDiagonal().toDenseMatrix());
    const auto u = ekf.updateBearing(tree, mount, true_bearing + 0.01, var_b);
    ASSERT_EQ(u.status, EkfStatus::Ok);
    EXPECT_NEAR(u.innovation[0], 0.01, 1e-9);
    const Eigen::Vector2d los(std::cos(1.4), std::sin(1.4)), tangent(-los.y(), los.x());
    const Eigen::Matrix2d Pxy = ekf.covariance().topLeftCorner<2, 2>();
    EXPECT_NEAR(los.dot(Pxy * los), var0, 1e-9);
    EXPECT_NEAR(tangent.dot(Pxy * tangent), var0 * var_b * r * r / (var0 + var_b * r * r), 1e-9);
  }
  // Heading only uncertain: P_psi+ = p sigma^2 / (p H^2 + sigma^2), H = dh/dpsi.
  auto predicted = [&](double psi) {
    LocalisationEkf e;
    e.reset(Eigen::Vector3d(pose.x(), pose.y(), psi), Eigen::Matrix3d::Identity() * 1e-4);
    return true_bearing - e.updateBearing(tree, mount, true_bearing, var_b, -1.0).innovation[0];
  };
  const double H = (predicted(pose.z() + 1e-6) - predicted(pose.z() - 1e-6)) / 2e-6;
  LocalisationEkf ekf;
  const double p = 1e-3;
  ekf.reset(pose, Eigen::Vector3d(1e-14, 1e-14, p).asDiagonal().toDenseMatrix());
  ASSERT_TRUE(ekf.updateBearing(tree, mount, true_bearing, var_b).fused());
  EXPECT_NEAR(ekf.covariance()(2, 2), p * var_b / (p * H * H + var_b), 1e-9);
}

// (3) Constant speed and yaw rate: the exact-arc prediction stays on the analytic circle.
TEST(LocalisationEkf, CircularDriveMatchesAnalyticArc) {
  const double v = 2.0, radius = 10.0, dt = 0.02;
  const int steps = 500;  // 10 s, 20 m, 2 rad
  for (bool gyro : {true, false}) {
    LocalisationEkf ekf;
    ekf.reset(Eigen::Vector3d::Zero(), 1e-6 * Eigen::Matrix3d::Identity(), 0.0, 1e-4);
    double last_trace = ekf.covariance().trace();
    for (int k = 0; k < steps; ++k) {
      const EkfStatus s = gyro ? ekf.predictWithGyro(dt, v, v / radius)
                               : ekf.predictWithSteering(dt, v, std::atan(kWheelbase / radius));
      ASSERT_EQ(s, EkfStatus::Ok);
      const double tr = ekf.covariance().trace();
      EXPECT_GT(tr, last_trace);  // prediction only: uncertainty grows
      last_trace = tr;
    }
    const double psi = v * dt * steps / radius;
    // Exact integration: only rounding over 500 steps (1e-9 m is far below any physics).
    EXPECT_NEAR(ekf.pose()[0], radius * std::sin(psi), 1e-9) << gyro;
    EXPECT_NEAR(ekf.pose()[1], radius * (1.0 - std::cos(psi)), 1e-9) << gyro;
    EXPECT_NEAR(ekf.pose()[2], psi, 1e-12) << gyro;
    EXPECT_TRUE(isSpd(ekf.covariance()));
    // Distance noise alone: var(ds) = 0.02^2 * 20 m = 0.008 m^2 in total along the path;
    // the position variance is at least that (heading noise adds across).
    const Eigen::Matrix2d Pxy = ekf.covariance().topLeftCorner<2, 2>();
    EXPECT_GT(Pxy.trace(), 0.02 * 0.02 * 20.0);
  }
}

// Analytic transition Jacobian F (used for P' = F P F' + Q): with the process noise set
// to zero and P = eps^2 I, the predicted covariance must equal eps^2 F_num F_num', F_num
// from central differences of the predicted mean (public API only). Both input models,
// a turn and reversing, across the +-pi wrap.
TEST(LocalisationEkf, TransitionJacobianMatchesFiniteDifferences) {
  EkfParameters p;
  p.sigma_distance = 0.0;
  p.gyro_noise_density = 0.0;
  p.gyro_bias_walk = 0.0;
  p.sigma_steering = 0.0;
  p.sigma_heading_per_m = 0.0;
  p.encoder_scale_walk = 0.0;
  p.gnss_bias_time_constant = 1e12;  // no Gauss-Markov noise (its decay: GnssErrorIsGaussMarkov)
  // [x, y, psi, b_g, (b_e, b_n: start at 0 by the API), k_s]
  StateVector x0;
  x0 << 1.0, -2.0, 2.9, 0.003, 0.0, 0.0, 0.03;
  struct Input {
    bool gyro;
    double dt, v, u;
    bool encoder_speed;
  };
  for (const Input& in : {Input{true, 0.5, 2.5, 0.4, true}, Input{true, 0.2, -1.0, -0.1, true},
                          Input{false, 0.5, 2.0, 0.3, true}, Input{false, 0.3, -1.0, -0.35, true},
                          Input{true, 0.5, 2.5, 0.4, false}, Input{false, 0.5, 2.0, 0.3, false}}) {
    auto predicted = [&](const StateVector& x, double var) {
      LocalisationEkf ekf(p);
      ekf.reset(x.head<3>(), var * Eigen::Matrix3d::Identity(), x[3], std::sqrt(var), x[6],
                std::sqrt(var));
      ekf.setGnssErrorModel(std::sqrt(var), true);
      const EkfStatus s = in.gyro ? ekf.predictWithGyro(in.dt, in.v, in.u, in.encoder_speed)
                                  : ekf.predictWithSteering(in.dt, in.v, in.u, in.encoder_speed);
      EXPECT_EQ(s, EkfStatus::Ok);
      return ekf;
    };
    StateMatrix F = StateMatrix::Identity();  // b: identity (tau -> infinity), not perturbable
    const double h = 1e-6;
    for (int i : {0, 1, 2, 3, 6}) {
      const StateVector e = h * StateVector::Unit(i);
      StateVector d = predicted(x0 + e, 1.0).state() - predicted(x0 - e, 1.0).state();
      d[2] = orchard_common::wrapAngle(d[2]);
      F.col(i) = d / (2.0 * h);
    }
    const double var = 1e-4;
    const StateMatrix P = predicted(x0, var).covariance();
    // Central differences: error O(h^2) ~ 1e-12 relative; 1e-8 leaves room for rounding.
    EXPECT_LT((P / var - F * F.transpose()).cwiseAbs().maxCoeff(), 1e-8) << in.gyro << " " << in.v;
    EXPECT_NEAR(F(3, 3), 1.0, 1e-9);
    if (!in.gyro) EXPECT_NEAR(F.col(3).head<3>().norm(), 0.0, 1e-9);  // the bias does not enter
    if (in.gyro) EXPECT_NEAR(F(2, 3), -in.dt, 1e-9);                  // d psi / d b_g
    // The scale moves the pose by the distance it scales; not a speed from another source.
    if (in.encoder_speed)
      EXPECT_NEAR(F.col(6).head<2>().norm(), std::abs(in.v * in.dt), 0.02 * std::abs(in.v * in.dt));
    else
      EXPECT_NEAR(F.col(6).head<3>().norm(), 0.0, 1e-9);
  }
}

// The GNSS error state decays as its Gauss-Markov process (mean exp(-dt/tau), variance to
// sigma^2), a new process (fix quality change) restarts it uncorrelated, and a larger sigma
// adds its extra variance.
TEST(LocalisationEkf, GnssErrorIsGaussMarkov) {
  EkfParameters p;
  LocalisationEkf ekf(p);
  ekf.setGnssErrorModel(0.02, true);
  ekf.reset(Eigen::Vector3d::Zero(), 0.01 * Eigen::Matrix3d::Identity());
  EXPECT_NEAR(ekf.covariance()(4, 4), 0.0004, 1e-15);
  ASSERT_TRUE(ekf.updateGps(Eigen::Vector2d(0.5, 0.0), 1e-4 * Eigen::Matrix2d::Identity(),
                            Eigen::Vector2d::Zero())
                  .fused());
  const double b0 = ekf.gnssBias().x(), v0 = ekf.covariance()(4, 4);
  ASSERT_GT(b0, 0.01);
  EXPECT_NE(ekf.covariance()(0, 4), 0.0);
  const double dt = 5.0, phi = std::exp(-dt / p.gnss_bias_time_constant);
  ASSERT_EQ(ekf.predictWithGyro(dt, 0.0, 0.0), EkfStatus::Ok);
  EXPECT_NEAR(ekf.gnssBias().x(), phi * b0, 1e-12);
  EXPECT_NEAR(ekf.covariance()(4, 4), phi * phi * v0 + 0.0004 * (1.0 - phi * phi), 1e-12);
  ekf.setGnssErrorModel(0.05, false);  // same process, larger: the extra variance
  EXPECT_NEAR(ekf.covariance()(4, 4), phi * phi * v0 + 0.0004 * (1.0 - phi * phi) + 0.0021, 1e-12);
  const Eigen::Matrix3d pose_cov = ekf.poseCovariance();
  ekf.setGnssErrorModel(0.25, true);  // RTK float: a new process
  EXPECT_EQ(ekf.gnssBias(), Eigen::Vector2d::Zero());
  EXPECT_NEAR(ekf.covariance()(4, 4), 0.0625, 1e-15);
  EXPECT_EQ(ekf.covariance()(0, 4), 0.0);
  EXPECT_EQ(ekf.covariance()(4, 5), 0.0);
  EXPECT_EQ(ekf.poseCovariance(), pose_cov);  // the pose's own uncertainty is unchanged
  EXPECT_TRUE(isSpd(ekf.covariance()));
}

// A slow GPS offset across a row (0.3 m) while row lines (13 cm at 10 Hz) hold the lateral
// position. GPS (6 mm white) pins pose + b; the rows decide the split. The GNSS error is a
// Gauss-Markov process (q = 2 sigma^2 / tau = 2.7e-5 m^2/s): estimated from the rows (noise
// density r = 0.13^2 / 10 Hz) it follows the offset with the time constant T = sqrt(r / q) =
// 7.9 s, against the mean reversion over tau = 30 s, so in steady state b carries
// (1/T) / (1/T + 1/tau) = 79 % of the offset and the pose the rest. A filter taking GPS as
// white noise would sit on the GPS, 0.3 m off.
TEST(LocalisationEkf, RowLinesSeparateTheGnssErrorFromThePose) {
  const EkfParameters p;
  LocalisationEkf ekf(p);
  const double sigma_b = 0.02, var_row = 0.13 * 0.13;
  ekf.setGnssErrorModel(sigma_b, true);
  ekf.reset(Eigen::Vector3d(0.0, 0.0, 0.0), 0.0004 * Eigen::Matrix3d::Identity());
  const Eigen::Vector2d p0(0.0, 1.5), d(1.0, 0.0);  // row line 1.5 m left, along x
  for (int k = 1; k <= 1200; ++k) {                 // 120 s at 1 m/s, offset ramped in over 10 s
    const double offset = std::min(0.3, 0.03 * k * 0.1);
    ASSERT_EQ(ekf.predictWithGyro(0.1, 1.0, 0.0), EkfStatus::Ok);
    const double x = 0.1 * k;
    ASSERT_TRUE(
        ekf.updateRowLine(p0 + Eigen::Vector2d(x, 0.0), d, -1.5, 0.0, var_row, 0.002).fused());
    ekf.updateGps(Eigen::Vector2d(x + 0.3, offset), 3.6e-5 * Eigen::Matrix2d::Identity());
  }
  const double q = 2.0 * sigma_b * sigma_b / p.gnss_bias_time_constant;
  const double T = std::sqrt(var_row / 10.0 / q);
  const double share = (1.0 / T) / (1.0 / T + 1.0 / p.gnss_bias_time_constant);
  std::printf("GNSS error %.3f m (expected %.3f), pose %.3f m\n", ekf.gnssBias().y(), 0.3 * share,
              ekf.pose().y());
  EXPECT_NEAR(ekf.gnssBias().y(), 0.3 * share, 0.03);
  EXPECT_NEAR(ekf.pose().y() + ekf.gnssBias().y(), 0.3, 0.01);  // GPS pins the sum
  EXPECT_LT(std::abs(ekf.pose().y()), 0.1);
}

// A 5 % encoder scale error (2.5 sigma of the prior) is estimated from GPS along the track.
TEST(LocalisationEkf, EncoderScaleConverges) {
  DriveConfig cfg;
  cfg.true_scale = 0.05;
  for (std::uint64_t seed : {7u, 8u, 9u}) {
    const DriveResult r = simulateDrive(cfg, seed);
    std::printf("scale seed %lu: error %.5f, sigma %.5f\n", static_cast<unsigned long>(seed),
                r.final_scale_error, r.final_scale_sigma);
    EXPECT_LT(std::abs(r.final_scale_error), 3.0 * r.final_scale_sigma) << seed;
    EXPECT_LT(r.final_scale_sigma, 0.25 * EkfParameters().encoder_scale_sigma) << seed;
  }
}

// (4) Consistency and accuracy on simulated drives (20 runs x 60 s, seeds 1000..1019).
TEST(LocalisationEkf, ConsistentOnSimulatedDrive) {
  const MonteCarlo& mc = monteCarlo();
  const double n = kN;  // state dimension
  // Final-time NEES over independent runs: runs * NEES ~ chi2(7 runs) exactly (consistent
  // linearised filter, independent runs) -> two-sided 95 % bounds.
  const double runs = static_cast<double>(mc.runs);
  const double lo_f = chi2Quantile(0.025, n * runs) / runs,
               hi_f = chi2Quantile(0.975, n * runs) / runs;
  // Time-averaged NEES (every 1 s, all runs): the samples of one run are correlated (the bias
  // error especially), so only the runs are independent. Conservatively, a run counts as one
  // sample: chi2(7 runs)/runs bounds (the K-sample bound would be far too tight).
  const double lo = lo_f, hi = hi_f;
  RecordProperty("mean_nees", std::to_string(mc.mean_nees));
  RecordProperty("mean_final_nees", std::to_string(mc.mean_final_nees));
  RecordProperty("lateral_rms_m", std::to_string(mc.lateral_rms));
  std::printf(
      "NEES: time-average %.3f over %zu samples (95%% bounds [%.3f, %.3f]); final-time mean %.3f "
      "over %zu "
      "runs ([%.3f, %.3f]); lateral RMS %.4f m\n",
      mc.mean_nees, mc.nees_samples, lo, hi, mc.mean_final_nees, mc.runs, lo_f, hi_f,
      mc.lateral_rms);
  EXPECT_GT(mc.mean_final_nees, lo_f);
  EXPECT_LT(mc.mean_final_nees, hi_f);
  EXPECT_GT(mc.mean_nees, lo);
  EXPECT_LT(mc.mean_nees, hi);
  // RTK fixed (2 cm per axis): the lateral error stays below 3 cm RMS (brief), the filter
  // averages GPS and odometry so it is well below the raw 2 cm.
  EXPECT_LT(mc.lateral_rms, 0.03);
  EXPECT_TRUE(mc.spd);
}

// (7) GPS NIS ~ chi2(2): mean over K updates within chi2(2K)/K 95 % bounds (innovations of
// a consistent filter are white, so the bound holds).
TEST(LocalisationEkf, GpsNisIsChiSquareWithTwoDof) {
  const MonteCarlo& mc = monteCarlo();
  const double K = static_cast<double>(mc.nis_samples);
  const double lo = chi2Quantile(0.025, 2.0 * K) / K, hi = chi2Quantile(0.975, 2.0 * K) / K;
  std::printf("GPS NIS: mean %.4f over %zu updates (95%% bounds [%.4f, %.4f])\n", mc.mean_nis,
              mc.nis_samples, lo, hi);
  RecordProperty("mean_gps_nis", std::to_string(mc.mean_nis));
  EXPECT_GT(mc.mean_nis, lo);
  EXPECT_LT(mc.mean_nis, hi);
}

// (5) A constant 4 mrad/s gyro bias (2 sigma of the prior) is estimated within 3 sigma,
// and the sigma has shrunk well below the prior (otherwise the check would be empty).
TEST(LocalisationEkf, GyroBiasConverges) {
  DriveConfig cfg;
  cfg.true_bias = 0.004;
  cfg.bias_walk = 0.0;
  for (std::uint64_t seed : {7u, 8u, 9u}) {
    const DriveResult r = simulateDrive(cfg, seed);
    std::printf("bias seed %lu: error %.6f rad/s, sigma %.6f rad/s\n",
                static_cast<unsigned long>(seed), r.final_bias_error, r.final_bias_sigma);
    EXPECT_LT(std::abs(r.final_bias_error), 3.0 * r.final_bias_sigma) << seed;
    EXPECT_LT(r.final_bias_sigma, 0.25 * kInitialBiasSigma) << seed;
  }
}

// (6) Non-finite measurements, inputs and covariances are rejected and change nothing.
TEST(LocalisationEkf, RejectsNonFiniteInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  LocalisationEkf fresh;
  EXPECT_EQ(fresh.predictWithGyro(0.1, 1.0, 0.0), EkfStatus::NotInitialised);
  EXPECT_EQ(fresh.updateHeading(0.1, 0.01).status, EkfStatus::NotInitialised);

  LocalisationEkf ekf;
  ekf.reset(Eigen::Vector3d(1.0, 2.0, 3.0), 0.01 * Eigen::Matrix3d::Identity());
  const StateVector x0 = ekf.state();
  const StateMatrix P0 = ekf.covariance();
  const Eigen::Matrix2d R = 0.01 * Eigen::Matrix2d::Identity();
  EXPECT_EQ(ekf.updateGps(Eigen::Vector2d(nan, 2.0), R).status, EkfStatus::NonFinite);
  EXPECT_EQ(ekf.updateGps(Eigen::Vector2d(1.0, inf), R).status, EkfStatus::NonFinite);
  Eigen::Matrix2d Rbad = R;
  Rbad(0, 1) = nan;
  EXPECT_EQ(ekf.updateGps(Eigen::Vector2d(1.0, 2.0), Rbad).status, EkfStatus::NonFinite);
  EXPECT_EQ(ekf.updateGps(Eigen::Vector2d(1.0, 2.0), -R).status, EkfStatus::InvalidCovariance);
  EXPECT_EQ(ekf.updateGps(Eigen::Vector2d(1.0, 2.0), R, Eigen::Vector2d(nan, 0.0)).status,
            EkfStatus::NonFinite);
  EXPECT_EQ(
      ekf.updateRowLine(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), nan, 0.0, 0.01, 0.01).status,
      EkfStatus::NonFinite);
  EXPECT_EQ(
      ekf.updateRowLine(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), 0.1, 0.0, 0.01, nan).status,
      EkfStatus::NonFinite);
  EXPECT_EQ(
      ekf.updateRowLine(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), 0.1, 0.0, 0.01, 0.01).status,
      EkfStatus::InvalidCovariance);
  EXPECT_EQ(ekf.updateHeading(nan, 0.01).status, EkfStatus::NonFinite);
  EXPECT_EQ(ekf.updateHeading(0.1, inf).status, EkfStatus::NonFinite);
  EXPECT_EQ(ekf.updateHeading(0.1, 0.0).status, EkfStatus::InvalidCovariance);
  EXPECT_EQ(ekf.predictWithGyro(0.1, nan, 0.0), EkfStatus::NonFinite);
  EXPECT_EQ(ekf.predictWithGyro(nan, 1.0, 0.0), EkfStatus::NonFinite);
  EXPECT_EQ(ekf.predictWithSteering(0.1, 1.0, inf), EkfStatus::NonFinite);
  EXPECT_EQ(ekf.predictWithGyro(-0.1, 1.0, 0.0), EkfStatus::InvalidCovariance);
  EXPECT_EQ(ekf.state(), x0);
  EXPECT_EQ(ekf.covariance(), P0);
  EXPECT_THROW(ekf.reset(Eigen::Vector3d(nan, 0, 0), Eigen::Matrix3d::Identity()),
               std::invalid_argument);
  EXPECT_THROW(ekf.reset(Eigen::Vector3d::Zero(), -Eigen::Matrix3d::Identity()),
               std::invalid_argument);
}

// Heading wrap: a measurement across +-pi is a small innovation; a NIS gate rejects an
// outlier without fusing it but still reports it.
TEST(LocalisationEkf, WrapsAnglesAndGates) {
  LocalisationEkf ekf;
  ekf.reset(Eigen::Vector3d(0.0, 0.0, M_PI - 0.01), 0.01 * Eigen::Matrix3d::Identity());
  auto r = ekf.updateHeading(-M_PI + 0.01, 0.01);
  ASSERT_TRUE(r.fused());
  EXPECT_NEAR(r.innovation[0], 0.02, 1e-12);
  EXPECT_NEAR(std::abs(ekf.pose()[2]), M_PI, 1e-9);
  EXPECT_LE(std::abs(ekf.pose()[2]), M_PI);
  const StateVector x = ekf.state();
  r = ekf.updateGps(Eigen::Vector2d(3.0, 0.0), 0.0004 * Eigen::Matrix2d::Identity(),
                    Eigen::Vector2d::Zero(), 13.8);
  EXPECT_EQ(r.status, EkfStatus::Gated);
  EXPECT_GT(r.nis, 13.8);
  EXPECT_EQ(ekf.state(), x);
}
