// LocalisationEkf on mrpt::bayes::CKalmanFilterCapable (see the header for the models).
//
// MRPT runs prediction and update in one call (runOneKalmanIteration) with a fixed
// observation size, so the filter state (mean and covariance, kept here in Eigen) is handed
// to a 2-D-observation instance (GPS, row line, predictions) or a 1-D one (heading) for
// each call: a prediction is an iteration without observation, an update one whose
// transition model asks MRPT to skip the prediction.
#include "orchard_localisation/ekf.hpp"

#include <mrpt/bayes/CKalmanFilterCapable.h>

#include <Eigen/Cholesky>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "orchard_common/geometry.hpp"

// MRPT (libmrpt-math) instantiates MatrixVectorBase only for its own fixed sizes; the 1-D
// observation of the heading update needs A -= B on 1x1 matrices (used by the base class).
template <>
void mrpt::math::MatrixVectorBase<double, mrpt::math::CMatrixFixed<double, 1, 1>>::impl_op_selfsubs(
    const mrpt::math::CMatrixFixed<double, 1, 1>& m2) {
  mvbDerived()(0, 0) -= m2(0, 0);
}

namespace orchard_localisation {

namespace {

constexpr size_t kState = LocalisationEkf::kStateSize;
constexpr int kN = LocalisationEkf::kStateSize;
constexpr size_t kAction = 2;
using StateVector = LocalisationEkf::StateVector;
using StateMatrix = LocalisationEkf::StateMatrix;
constexpr int kPsi = LocalisationEkf::kPsi, kBg = LocalisationEkf::kGyroBias,
              kBe = LocalisationEkf::kGnssE, kBn = LocalisationEkf::kGnssN,
              kKs = LocalisationEkf::kScale;

/// Symmetric (to a relative 1e-9) and positive definite.
template <int N>
bool symmetricPositiveDefinite(const Eigen::Matrix<double, N, N>& m) {
  if (!m.allFinite()) return false;
  const double scale = std::max(m.cwiseAbs().maxCoeff(), 1e-300);
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(0.5 * (m + m.transpose()));
  return llt.info() == Eigen::Success;
}

/// sin(h)/h with h = d/2 and its derivative with respect to d (series near 0).
void chordFactor(double d, double& c, double& dc) {
  const double h = 0.5 * d;
  if (std::abs(h) < 1e-4) {
    c = 1.0 - h * h / 6.0;
    dc = 0.5 * (-h / 3.0);
  } else {
    c = std::sin(h) / h;
    dc = 0.5 * (h * std::cos(h) - std::sin(h)) / (h * h);
  }
}

enum class TurnInput { kGyro, kSteering, kRate };

template <size_t O>
class Kf : public mrpt::bayes::CKalmanFilterCapable<kState, O, 0, kAction, double> {
  using Base = mrpt::bayes::CKalmanFilterCapable<kState, O, 0, kAction, double>;

 public:
  using ObsVector = Eigen::Matrix<double, static_cast<int>(O), 1>;
  using ObsMatrix = Eigen::Matrix<double, static_cast<int>(O), static_cast<int>(O)>;
  using ObsJacobian = Eigen::Matrix<double, static_cast<int>(O), kN>;
  using Model = std::function<void(const StateVector&, ObsVector&, ObsJacobian&)>;

  Kf() {
    this->KF_options.method = mrpt::bayes::kfEKFNaive;
    this->KF_options.enable_profiler = false;
    this->KF_options.use_analytic_transition_jacobian = true;
    this->KF_options.use_analytic_observation_jacobian = true;
    // MRPT's debug_verify_analytic_jacobians cannot be used here: with FEAT_SIZE = 0 its
    // numeric Hy estimate asserts on the empty feature vector (the test checks F instead).
    this->KF_options.debug_verify_analytic_jacobians = false;
    this->setMinLoggingLevel(mrpt::system::LVL_ERROR);
  }

  // ---- the step to run
  bool predict = false;
  TurnInput turn = TurnInput::kGyro;
  bool encoder_speed = true;  ///< ds is the encoders' (true distance (1 + k_s) ds)
  double dt = 0.0;
  double ds = 0.0;          ///< measured distance of the step
  double dpsi_input = 0;    ///< gyro: omega dt (bias removed in the model); rate: dpsi
  double steer_gain = 0.0;  ///< steering: tan(alpha) / L (dpsi = true ds x gain)
  double gnss_phi = 1.0;    ///< Gauss-Markov decay of b over dt
  double var_ds = 0.0, var_dpsi = 0.0, var_bias = 0.0, var_gnss = 0.0, var_scale = 0.0;

  bool observe = false;
  ObsVector z = ObsVector::Zero();
  ObsMatrix R = ObsMatrix::Identity();
  std::array<bool, O> angle{};
  Model model;
  double gate = std::numeric_limits<double>::infinity();

  // ---- results of the update
  EkfUpdateResult result;

  void run(StateVector& x, StateMatrix& P) {
    this->m_xkk.resize(kState);
    this->m_pkk.setSize(kState, kState);
    for (size_t i = 0; i < kState; ++i) {
      this->m_xkk[i] = x[static_cast<int>(i)];
      for (size_t j = 0; j < kState; ++j)
        this->m_pkk(i, j) = P(static_cast<int>(i), static_cast<int>(j));
    }
    result = EkfUpdateResult();
    this->runOneKalmanIteration();
    for (size_t i = 0; i < kState; ++i) {
      x[static_cast<int>(i)] = this->m_xkk[i];
      for (size_t j = 0; j < kState; ++j)
        P(static_cast<int>(i), static_cast<int>(j)) = this->m_pkk(i, j);
    }
  }

 protected:
  StateVector current() const {
    StateVector x;
    for (size_t i = 0; i < kState; ++i) x[static_cast<int>(i)] = this->m_xkk[i];
    return x;
  }

  // The step at state x: true distance, heading change and its derivative by the distance.
  double trueDistance(const StateVector& x) const {
    return encoder_speed ? (1.0 + x[kKs]) * ds : ds;
  }
  double stepDpsi(const StateVector& x, double true_ds) const {
    switch (turn) {
      case TurnInput::kGyro:
        return dpsi_input - x[kBg] * dt;
      case TurnInput::kSteering:
        return true_ds * steer_gain;
      case TurnInput::kRate:
        break;
    }
    return dpsi_input;
  }

  // Input Jacobian G = d [x, y, psi]' / d [true ds, dpsi] and the chord geometry at x.
  static void stepJacobians(const StateVector& x, double true_ds, double dpsi,
                            Eigen::Matrix<double, 3, 2>& G, double& c, double& mid) {
    double dc = 0.0;
    chordFactor(dpsi, c, dc);
    mid = x[kPsi] + 0.5 * dpsi;
    G.setZero();
    G(0, 0) = c * std::cos(mid);
    G(1, 0) = c * std::sin(mid);
    G(0, 1) = true_ds * (dc * std::cos(mid) - 0.5 * c * std::sin(mid));
    G(1, 1) = true_ds * (dc * std::sin(mid) + 0.5 * c * std::cos(mid));
    G(2, 1) = 1.0;
  }

  void OnGetAction(typename Base::KFArray_ACT& out_u) const override {
    out_u[0] = ds;
    out_u[1] = dpsi_input;
  }

  void OnTransitionModel(const typename Base::KFArray_ACT& /*in_u*/,
                         typename Base::KFArray_VEH& inout_x, bool& out_skip) const override {
    if (!predict) {
      out_skip = true;
      return;
    }
    StateVector x;
    for (size_t i = 0; i < kState; ++i) x[static_cast<int>(i)] = inout_x[i];
    const double tds = trueDistance(x);
    const double dpsi = stepDpsi(x, tds);
    double c = 1.0, dc = 0.0;
    chordFactor(dpsi, c, dc);
    const double mid = x[kPsi] + 0.5 * dpsi;
    inout_x[0] += tds * c * std::cos(mid);
    inout_x[1] += tds * c * std::sin(mid);
    inout_x[2] += dpsi;
    inout_x[kBe] *= gnss_phi;
    inout_x[kBn] *= gnss_phi;
    out_skip = false;
  }

  void OnTransitionJacobian(typename Base::KFMatrix_VxV& F) const override {
    const StateVector x = current();
    const double tds = trueDistance(x);
    Eigen::Matrix<double, 3, 2> G;
    double c = 1.0, mid = 0.0;
    stepJacobians(x, tds, stepDpsi(x, tds), G, c, mid);
    F.setIdentity();
    F(0, 2) = -tds * c * std::sin(mid);
    F(1, 2) = tds * c * std::cos(mid);
    if (turn == TurnInput::kGyro)  // d dpsi / d b_g = -dt
      for (int r = 0; r < 3; ++r) F(r, kBg) = -dt * G(r, 1);
    if (encoder_speed) {  // d true ds / d k_s = ds (and the steering dpsi with it)
      const double ddpsi = turn == TurnInput::kSteering ? ds * steer_gain : 0.0;
      for (int r = 0; r < 3; ++r) F(r, kKs) = G(r, 0) * ds + G(r, 1) * ddpsi;
    }
    F(kBe, kBe) = gnss_phi;
    F(kBn, kBn) = gnss_phi;
  }

  void OnTransitionNoise(typename Base::KFMatrix_VxV& Q) const override {
    const StateVector x = current();
    const double tds = trueDistance(x);
    Eigen::Matrix<double, 3, 2> G;
    double c = 1.0, mid = 0.0;
    stepJacobians(x, tds, stepDpsi(x, tds), G, c, mid);
    const Eigen::Matrix2d M = Eigen::Vector2d(var_ds, var_dpsi).asDiagonal();
    StateMatrix q = StateMatrix::Zero();
    q.topLeftCorner<3, 3>() = G * M * G.transpose();
    q(kBg, kBg) += var_bias;
    q(kBe, kBe) += var_gnss;
    q(kBn, kBn) += var_gnss;
    q(kKs, kKs) += var_scale;
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j) Q(i, j) = 0.5 * (q(i, j) + q(j, i));
  }

  void OnGetObservationNoise(typename Base::KFMatrix_OxO& out_R) const override {
    for (size_t i = 0; i < O; ++i)
      for (size_t j = 0; j < O; ++j) out_R(i, j) = R(static_cast<int>(i), static_cast<int>(j));
  }

  void OnGetObservationsAndDataAssociation(
      typename Base::vector_KFArray_OBS& out_z, std::vector<int>& out_data_association,
      const typename Base::vector_KFArray_OBS& in_all_predictions,
      const typename Base::KFMatrix& in_S, const std::vector<size_t>& /*in_lm_indices_in_S*/,
      const typename Base::KFMatrix_OxO& /*in_R*/) override {
    out_z.clear();
    out_data_association.clear();
    if (!observe || in_all_predictions.empty()) return;
    Eigen::VectorXd nu(static_cast<int>(O));
    Eigen::MatrixXd S(static_cast<int>(O), static_cast<int>(O));
    for (size_t i = 0; i < O; ++i) {
      double d = z[static_cast<int>(i)] - in_all_predictions[0][i];
      if (angle[i]) d = orchard_common::wrapAngle(d);
      nu[static_cast<int>(i)] = d;
      for (size_t j = 0; j < O; ++j) S(static_cast<int>(i), static_cast<int>(j)) = in_S(i, j);
    }
    S = 0.5 * (S + S.transpose());
    result.innovation = nu;
    result.S = S;
    Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() != Eigen::Success || !S.allFinite()) {
      result.status = EkfStatus::InvalidCovariance;
      return;
    }
    result.nis = nu.dot(llt.solve(nu));
    if (!(result.nis <= gate)) {
      result.status = EkfStatus::Gated;
      return;
    }
    typename Base::KFArray_OBS zz;
    for (size_t i = 0; i < O; ++i) zz[i] = z[static_cast<int>(i)];
    out_z.push_back(zz);
    result.status = EkfStatus::Ok;
  }

  void OnObservationModel(const std::vector<size_t>& /*idx*/,
                          typename Base::vector_KFArray_OBS& out_predictions) const override {
    out_predictions.resize(1);
    if (!model) {
      out_predictions[0].fill(0.0);
      return;
    }
    ObsVector h;
    ObsJacobian H;
    model(current(), h, H);
    for (size_t i = 0; i < O; ++i) out_predictions[0][i] = h[static_cast<int>(i)];
  }

  void OnObservationJacobians(size_t /*idx*/, typename Base::KFMatrix_OxV& Hx,
                              typename Base::KFMatrix_OxF& /*Hy*/) const override {
    ObsVector h;
    ObsJacobian H = ObsJacobian::Zero();
    if (model) model(current(), h, H);
    for (size_t i = 0; i < O; ++i)
      for (size_t j = 0; j < kState; ++j) Hx(i, j) = H(static_cast<int>(i), static_cast<int>(j));
  }

  void OnSubstractObservationVectors(typename Base::KFArray_OBS& A,
                                     const typename Base::KFArray_OBS& B) const override {
    for (size_t i = 0; i < O; ++i) {
      A[i] -= B[i];
      if (angle[i]) A[i] = orchard_common::wrapAngle(A[i]);
    }
  }

  void OnNormalizeStateVector() override {
    if (this->m_xkk.size() > 2) this->m_xkk[2] = orchard_common::wrapAngle(this->m_xkk[2]);
  }

  void OnPostIteration() override {
    // (I - K H) P loses symmetry to rounding: keep P exactly symmetric.
    for (size_t i = 0; i < kState; ++i)
      for (size_t j = i + 1; j < kState; ++j) {
        const double m = 0.5 * (this->m_pkk(i, j) + this->m_pkk(j, i));
        this->m_pkk(i, j) = m;
        this->m_pkk(j, i) = m;
      }
  }
};

void requirePositive(const char* name, double v, bool allow_zero) {
  if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0)) {
    std::ostringstream s;
    s << "EkfParameters: " << name << " = " << v << " must be " << (allow_zero ? ">= 0" : "> 0")
      << " and finite";
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

void EkfParameters::validate() const {
  requirePositive("wheelbase", wheelbase, false);
  requirePositive("sigma_distance", sigma_distance, true);
  requirePositive("gyro_noise_density", gyro_noise_density, true);
  requirePositive("gyro_bias_walk", gyro_bias_walk, true);
  requirePositive("sigma_steering", sigma_steering, true);
  requirePositive("sigma_heading_per_m", sigma_heading_per_m, true);
  requirePositive("gnss_bias_time_constant", gnss_bias_time_constant, false);
  requirePositive("encoder_scale_sigma", encoder_scale_sigma, false);
  requirePositive("encoder_scale_walk", encoder_scale_walk, true);
}

std::string toString(EkfStatus s) {
  switch (s) {
    case EkfStatus::Ok:
      return "ok";
    case EkfStatus::NotInitialised:
      return "not-initialised";
    case EkfStatus::NonFinite:
      return "non-finite";
    case EkfStatus::InvalidCovariance:
      return "invalid-covariance";
    case EkfStatus::Gated:
      return "gated";
  }
  return "unknown";
}

struct LocalisationEkf::Impl {
  explicit Impl(const EkfParameters& p) : params(p) {}
  // The MRPT filter objects only hold the step being run: a copy has none until it runs a
  // step (constructing them costs ~0.1 ms; the localiser's filter history copies often), and
  // an assignment keeps the target's.
  Impl(const Impl& o)
      : params(o.params), initialised(o.initialised), x(o.x), P(o.P), gnss_sigma(o.gnss_sigma) {}
  void assignState(const Impl& o) {
    params = o.params;
    initialised = o.initialised;
    x = o.x;
    P = o.P;
    gnss_sigma = o.gnss_sigma;
  }

  EkfParameters params;
  bool initialised = false;
  StateVector x = StateVector::Zero();
  StateMatrix P = StateMatrix::Identity();
  double gnss_sigma = 0.02;  ///< stationary sigma of b (setGnssErrorModel)
  std::unique_ptr<Kf<2>> kf2_;
  std::unique_ptr<Kf<1>> kf1_;
  Kf<2>& kf2() {
    if (!kf2_) kf2_ = std::make_unique<Kf<2>>();
    return *kf2_;
  }
  Kf<1>& kf1() {
    if (!kf1_) kf1_ = std::make_unique<Kf<1>>();
    return *kf1_;
  }

  // rate_or_angle: the gyro rate (kGyro: the bias state enters), the steering angle
  // (kSteering) or the yaw rate itself (kRate), with the variances var_v (m/s)^2 of the
  // speed and var_rate (rad/s)^2 of the rate per unit time (white: variance per step x dt).
  EkfStatus predict(double dt, double v, double rate_or_angle, TurnInput turn, bool encoder_speed,
                    double var_v = 0.0, double var_rate = 0.0) {
    if (!initialised) return EkfStatus::NotInitialised;
    if (!std::isfinite(dt) || !std::isfinite(v) || !std::isfinite(rate_or_angle) ||
        !std::isfinite(var_v) || !std::isfinite(var_rate))
      return EkfStatus::NonFinite;
    if (var_v < 0.0 || var_rate < 0.0) return EkfStatus::InvalidCovariance;
    if (dt < 0.0) return EkfStatus::InvalidCovariance;
    if (dt == 0.0) return EkfStatus::Ok;
    Kf<2>& kf = kf2();
    kf.predict = true;
    kf.observe = false;
    kf.model = nullptr;
    kf.turn = turn;
    kf.encoder_speed = encoder_speed;
    kf.dt = dt;
    kf.ds = v * dt;
    kf.steer_gain = 0.0;
    const double ads = std::abs(kf.ds);
    kf.var_ds = params.sigma_distance * params.sigma_distance * ads;
    switch (turn) {
      case TurnInput::kRate:
        kf.var_ds += var_v * dt;
        kf.dpsi_input = rate_or_angle * dt;
        kf.var_dpsi = var_rate * dt;
        break;
      case TurnInput::kGyro:
        kf.dpsi_input = rate_or_angle * dt;
        kf.var_dpsi = params.gyro_noise_density * params.gyro_noise_density * dt;
        break;
      case TurnInput::kSteering: {
        const double c = std::cos(rate_or_angle);
        kf.steer_gain = std::tan(rate_or_angle) / params.wheelbase;
        kf.dpsi_input = kf.ds * kf.steer_gain;
        const double s = params.sigma_steering * ads / (c * c * params.wheelbase);
        kf.var_dpsi = s * s + params.sigma_heading_per_m * params.sigma_heading_per_m * ads;
        break;
      }
    }
    kf.var_bias = params.gyro_bias_walk * params.gyro_bias_walk * dt;
    kf.gnss_phi = std::exp(-dt / params.gnss_bias_time_constant);
    kf.var_gnss = gnss_sigma * gnss_sigma * (1.0 - kf.gnss_phi * kf.gnss_phi);
    kf.var_scale = params.encoder_scale_walk * params.encoder_scale_walk * dt;
    StateVector xn = x;
    StateMatrix Pn = P;
    kf.run(xn, Pn);
    if (!xn.allFinite() || !Pn.allFinite()) return EkfStatus::NonFinite;
    x = xn;
    P = Pn;
    return EkfStatus::Ok;
  }

  template <size_t O>
  EkfUpdateResult update(Kf<O>& kf, const typename Kf<O>::ObsVector& z,
                         const typename Kf<O>::ObsMatrix& R, const std::array<bool, O>& angle,
                         typename Kf<O>::Model model, double gate) {
    EkfUpdateResult r;
    if (!initialised) return r;
    if (!z.allFinite() || !R.allFinite() || std::isnan(gate)) {
      r.status = EkfStatus::NonFinite;
      return r;
    }
    if (!symmetricPositiveDefinite<static_cast<int>(O)>(R)) {
      r.status = EkfStatus::InvalidCovariance;
      return r;
    }
    kf.predict = false;
    kf.observe = true;
    kf.z = z;
    kf.R = 0.5 * (R + R.transpose());
    kf.angle = angle;
    kf.model = std::move(model);
    kf.gate = gate;
    StateVector xn = x;
    StateMatrix Pn = P;
    kf.run(xn, Pn);
    kf.model = nullptr;
    r = kf.result;
    if (r.status == EkfStatus::Ok) {
      if (!xn.allFinite() || !symmetricPositiveDefinite<kN>(Pn)) {
        r.status = EkfStatus::InvalidCovariance;
        return r;
      }
      x = xn;
      P = Pn;
    }
    return r;
  }
};

LocalisationEkf::LocalisationEkf(const EkfParameters& params) {
  params.validate();
  impl_ = std::make_unique<Impl>(params);
}
LocalisationEkf::~LocalisationEkf() = default;
LocalisationEkf::LocalisationEkf(const LocalisationEkf& other)
    : impl_(std::make_unique<Impl>(*other.impl_)) {}
LocalisationEkf& LocalisationEkf::operator=(const LocalisationEkf& other) {
  if (this == &other) return *this;
  if (impl_)
    impl_->assignState(*other.impl_);
  else
    impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
LocalisationEkf::LocalisationEkf(LocalisationEkf&&) noexcept = default;
LocalisationEkf& LocalisationEkf::operator=(LocalisationEkf&&) noexcept = default;

namespace {
void checkPose(const char* what, const Eigen::Vector3d& pose, const Eigen::Matrix3d& covariance) {
  if (!pose.allFinite()) {
    std::ostringstream s;
    s << "LocalisationEkf::" << what << ": non-finite pose (" << pose.transpose() << ")";
    throw std::invalid_argument(s.str());
  }
  if (!symmetricPositiveDefinite<3>(covariance)) {
    std::ostringstream s;
    s << "LocalisationEkf::" << what << ": covariance is not symmetric positive definite:\n"
      << covariance;
    throw std::invalid_argument(s.str());
  }
}
}  // namespace

void LocalisationEkf::reset(const Eigen::Vector3d& pose, const Eigen::Matrix3d& covariance,
                            double gyro_bias, double gyro_bias_sigma, double encoder_scale,
                            double encoder_scale_sigma) {
  checkPose("reset", pose, covariance);
  if (!std::isfinite(gyro_bias) || !std::isfinite(encoder_scale)) {
    std::ostringstream s;
    s << "LocalisationEkf::reset: non-finite gyro_bias " << gyro_bias << " or encoder_scale "
      << encoder_scale;
    throw std::invalid_argument(s.str());
  }
  if (!std::isfinite(gyro_bias_sigma) || gyro_bias_sigma <= 0.0) {
    std::ostringstream s;
    s << "LocalisationEkf::reset: gyro_bias_sigma = " << gyro_bias_sigma << " must be > 0";
    throw std::invalid_argument(s.str());
  }
  const double ks = encoder_scale_sigma > 0.0 && std::isfinite(encoder_scale_sigma)
                        ? encoder_scale_sigma
                        : impl_->params.encoder_scale_sigma;
  impl_->x.setZero();
  impl_->x.head<3>() << pose[0], pose[1], orchard_common::wrapAngle(pose[2]);
  impl_->x[kGyroBias] = gyro_bias;
  impl_->x[kScale] = encoder_scale;
  impl_->P.setZero();
  impl_->P.topLeftCorner<3, 3>() = 0.5 * (covariance + covariance.transpose());
  impl_->P(kGyroBias, kGyroBias) = gyro_bias_sigma * gyro_bias_sigma;
  impl_->P(kGnssE, kGnssE) = impl_->P(kGnssN, kGnssN) = impl_->gnss_sigma * impl_->gnss_sigma;
  impl_->P(kScale, kScale) = ks * ks;
  impl_->initialised = true;
}

void LocalisationEkf::setGnssErrorModel(double sigma, bool new_process) {
  if (!std::isfinite(sigma) || sigma <= 0.0) return;
  Impl& m = *impl_;
  if (m.initialised) {
    if (new_process) {
      for (int i : {kGnssE, kGnssN}) {
        m.x[i] = 0.0;
        m.P.row(i).setZero();
        m.P.col(i).setZero();
        m.P(i, i) = sigma * sigma;
      }
    } else if (sigma > m.gnss_sigma) {
      const double extra = sigma * sigma - m.gnss_sigma * m.gnss_sigma;
      m.P(kGnssE, kGnssE) += extra;
      m.P(kGnssN, kGnssN) += extra;
    }
  }
  m.gnss_sigma = sigma;
}

EkfStatus LocalisationEkf::predictWithGyro(double dt, double v, double gyro_yaw_rate,
                                           bool encoder_speed) {
  return impl_->predict(dt, v, gyro_yaw_rate, TurnInput::kGyro, encoder_speed);
}

EkfStatus LocalisationEkf::predictWithRates(double dt, double v, double var_v, double yaw_rate,
                                            double var_rate, bool encoder_speed) {
  return impl_->predict(dt, v, yaw_rate, TurnInput::kRate, encoder_speed, var_v, var_rate);
}

EkfStatus LocalisationEkf::predictWithSteering(double dt, double v, double steering_angle,
                                               bool encoder_speed) {
  if (std::isfinite(steering_angle) && std::abs(steering_angle) >= 0.5 * M_PI - 1e-6)
    return EkfStatus::InvalidCovariance;
  return impl_->predict(dt, v, steering_angle, TurnInput::kSteering, encoder_speed);
}

EkfUpdateResult LocalisationEkf::updateGps(const Eigen::Vector2d& antenna_position,
                                           const Eigen::Matrix2d& covariance,
                                           const Eigen::Vector2d& lever_arm, double nis_gate) {
  if (!lever_arm.allFinite()) {
    EkfUpdateResult r;
    r.status = impl_->initialised ? EkfStatus::NonFinite : EkfStatus::NotInitialised;
    return r;
  }
  const Eigen::Vector2d l = lever_arm;
  auto model = [l](const StateVector& x, Kf<2>::ObsVector& h, Kf<2>::ObsJacobian& H) {
    const double c = std::cos(x[2]), s = std::sin(x[2]);
    h << x[0] + c * l[0] - s * l[1] + x[kBe], x[1] + s * l[0] + c * l[1] + x[kBn];
    H.setZero();
    H(0, 0) = 1.0;
    H(1, 1) = 1.0;
    H(0, kBe) = 1.0;
    H(1, kBn) = 1.0;
    H(0, 2) = -s * l[0] - c * l[1];
    H(1, 2) = c * l[0] - s * l[1];
  };
  return impl_->update<2>(impl_->kf2(), antenna_position, covariance, {false, false}, model,
                          nis_gate);
}

EkfUpdateResult LocalisationEkf::updateRowLine(const Eigen::Vector2d& line_point,
                                               const Eigen::Vector2d& line_direction,
                                               double lateral_offset, double relative_heading,
                                               double var_offset, double var_heading,
                                               double nis_gate) {
  EkfUpdateResult r;
  if (!impl_->initialised) return r;
  if (!line_point.allFinite() || !line_direction.allFinite()) {
    r.status = EkfStatus::NonFinite;
    return r;
  }
  const double norm = line_direction.norm();
  if (!(norm > 1e-9)) {
    r.status = EkfStatus::InvalidCovariance;  // degenerate line
    return r;
  }
  const Eigen::Vector2d d = line_direction / norm;
  const Eigen::Vector2d n(-d[1], d[0]);
  const double phi = std::atan2(d[1], d[0]);
  const Eigen::Vector2d p0 = line_point;
  auto model = [d, n, phi, p0](const StateVector& x, Kf<2>::ObsVector& h, Kf<2>::ObsJacobian& H) {
    h << n.dot(x.head<2>() - p0), orchard_common::wrapAngle(x[2] - phi);
    H.setZero();
    H(0, 0) = n[0];
    H(0, 1) = n[1];
    H(1, 2) = 1.0;
  };
  const Kf<2>::ObsVector z(lateral_offset, relative_heading);
  Kf<2>::ObsMatrix R = Kf<2>::ObsMatrix::Zero();
  R(0, 0) = var_offset;
  R(1, 1) = var_heading;
  return impl_->update<2>(impl_->kf2(), z, R, {false, true}, model, nis_gate);
}

EkfUpdateResult LocalisationEkf::updateBearing(const Eigen::Vector2d& landmark,
                                               const Eigen::Vector3d& mount, double bearing,
                                               double variance, double nis_gate) {
  EkfUpdateResult r;
  if (!impl_->initialised) return r;
  if (!landmark.allFinite() || !mount.allFinite()) {
    r.status = EkfStatus::NonFinite;
    return r;
  }
  auto model = [landmark, mount](const StateVector& x, Kf<1>::ObsVector& h, Kf<1>::ObsJacobian& H) {
    const double c = std::cos(x[2]), s = std::sin(x[2]);
    // The sensor in the map frame and its derivative by psi.
    const Eigen::Vector2d sensor(x[0] + c * mount.x() - s * mount.y(),
                                 x[1] + s * mount.x() + c * mount.y());
    const Eigen::Vector2d dsensor(-s * mount.x() - c * mount.y(), c * mount.x() - s * mount.y());
    const Eigen::Vector2d d = landmark - sensor;
    const double q = std::max(d.squaredNorm(), 1e-12);
    h[0] = orchard_common::wrapAngle(std::atan2(d.y(), d.x()) - x[2] - mount.z());
    H.setZero();
    H(0, 0) = d.y() / q;  // d/dx atan2(ly - sy, lx - sx)
    H(0, 1) = -d.x() / q;
    H(0, 2) = (d.y() * dsensor.x() - d.x() * dsensor.y()) / q - 1.0;
  };
  Kf<1>::ObsVector z;
  z[0] = bearing;
  Kf<1>::ObsMatrix R;
  R(0, 0) = variance;
  return impl_->update<1>(impl_->kf1(), z, R, {true}, model, nis_gate);
}

EkfUpdateResult LocalisationEkf::updateHeading(double psi, double variance, double nis_gate) {
  auto model = [](const StateVector& x, Kf<1>::ObsVector& h, Kf<1>::ObsJacobian& H) {
    h[0] = orchard_common::wrapAngle(x[2]);
    H.setZero();
    H(0, 2) = 1.0;
  };
  Kf<1>::ObsVector z;
  z[0] = psi;
  Kf<1>::ObsMatrix R;
  R(0, 0) = variance;
  return impl_->update<1>(impl_->kf1(), z, R, {true}, model, nis_gate);
}

bool LocalisationEkf::initialised() const { return impl_->initialised; }
LocalisationEkf::StateVector LocalisationEkf::state() const { return impl_->x; }
LocalisationEkf::StateMatrix LocalisationEkf::covariance() const { return impl_->P; }
Eigen::Vector3d LocalisationEkf::pose() const { return impl_->x.head<3>(); }
Eigen::Matrix3d LocalisationEkf::poseCovariance() const { return impl_->P.topLeftCorner<3, 3>(); }
double LocalisationEkf::gyroBias() const { return impl_->x[kGyroBias]; }
Eigen::Vector2d LocalisationEkf::gnssBias() const { return {impl_->x[kGnssE], impl_->x[kGnssN]}; }
double LocalisationEkf::encoderScale() const { return impl_->x[kScale]; }
const EkfParameters& LocalisationEkf::params() const { return impl_->params; }

}  // namespace orchard_localisation
