// Odometry calibration against RTK-GPS: windows, straight detection and the three
// least-squares problems documented in odometry_calibration.hpp.
#include "orchard_drivers/odometry_calibration.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "orchard_common/geometry.hpp"

namespace orchard_drivers {

namespace {

using orchard_common::wrapAngle;

struct LsqSolution {
  Eigen::VectorXd x;
  Eigen::MatrixXd cov;  ///< sigma^2 (A^T A)^-1 with sigma^2 from the residuals
  long n = 0;
};

// Ordinary least squares A x = b with Eigen's column-pivoting QR; covariance from the
// residual variance (n - p degrees of freedom).
LsqSolution leastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  LsqSolution s;
  s.n = A.rows();
  const long p = A.cols();
  const auto qr = A.colPivHouseholderQr();
  if (qr.rank() < p) throw std::runtime_error("calibration: singular least-squares problem");
  s.x = qr.solve(b);
  const double rss = (b - A * s.x).squaredNorm();
  const double sigma2 = s.n > p ? rss / static_cast<double>(s.n - p) : 0.0;
  const Eigen::MatrixXd AtA = A.transpose() * A;
  s.cov = sigma2 * AtA.ldlt().solve(Eigen::MatrixXd::Identity(p, p));
  return s;
}

template <class T>
std::vector<T> sortedByTime(std::vector<T> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](const T& s) { return !std::isfinite(s.t); }),
          v.end());
  std::stable_sort(v.begin(), v.end(), [](const T& a, const T& b) { return a.t < b.t; });
  return v;
}

class Counts {
 public:
  Counts(const std::vector<EncoderSample>& e, double max_gap) : e_(e), max_gap_(max_gap) {}
  /// Interpolated cumulative (left, right) counts at t.
  std::optional<Eigen::Vector2d> at(double t) const {
    if (e_.empty() || t < e_.front().t || t > e_.back().t) return std::nullopt;
    auto it = std::lower_bound(e_.begin(), e_.end(), t,
                               [](const EncoderSample& s, double v) { return s.t < v; });
    if (it == e_.end()) return std::nullopt;
    if (it->t == t || it == e_.begin()) {
      return Eigen::Vector2d(static_cast<double>(it->left), static_cast<double>(it->right));
    }
    const EncoderSample& b = *it;
    const EncoderSample& a = *(it - 1);
    if (b.t - a.t > max_gap_) return std::nullopt;
    const double f = (t - a.t) / (b.t - a.t);
    return Eigen::Vector2d(
        static_cast<double>(a.left) + f * static_cast<double>(b.left - a.left),
        static_cast<double>(a.right) + f * static_cast<double>(b.right - a.right));
  }
  /// Mean of the two wheels' count change over [t0, t1].
  std::optional<double> meanDelta(double t0, double t1) const {
    const auto c0 = at(t0), c1 = at(t1);
    if (!c0 || !c1) return std::nullopt;
    return 0.5 * ((*c1)(0) - (*c0)(0) + (*c1)(1) - (*c0)(1));
  }
  std::optional<double> maxAbsDelta(double t0, double t1) const {
    const auto c0 = at(t0), c1 = at(t1);
    if (!c0 || !c1) return std::nullopt;
    return (*c1 - *c0).cwiseAbs().maxCoeff();
  }

 private:
  const std::vector<EncoderSample>& e_;
  double max_gap_;
};

// Mean of the samples with t in [t0, t1); nullopt when none.
std::optional<double> meanIn(const std::vector<ScalarSample>& s, double t0, double t1) {
  auto lo = std::lower_bound(s.begin(), s.end(), t0,
                             [](const ScalarSample& a, double v) { return a.t < v; });
  double sum = 0.0;
  long n = 0;
  for (auto it = lo; it != s.end() && it->t < t1; ++it, ++n) sum += it->value;
  if (n == 0) return std::nullopt;
  return sum / static_cast<double>(n);
}

std::optional<double> nearest(const std::vector<ScalarSample>& s, double t, double max_dt) {
  auto it = std::lower_bound(s.begin(), s.end(), t,
                             [](const ScalarSample& a, double v) { return a.t < v; });
  std::optional<double> best;
  double best_dt = max_dt;
  for (auto c : {it, it == s.begin() ? s.end() : it - 1}) {
    if (c == s.end()) continue;
    const double d = std::abs(c->t - t);
    if (d <= best_dt) {
      best_dt = d;
      best = c->value;
    }
  }
  return best;
}

struct Window {
  int chain;
  double t0, t1;
  Eigen::Vector2d p0, p1;  ///< base_link
  double chord, heading;
  double d_enc;  ///< nominal encoder distance, m
  double gyro;   ///< mean gyro, rad/s
  bool moving;
  bool straight = false;
  double mid() const { return 0.5 * (t0 + t1); }
};

}  // namespace

CalibrationResult calibrateOdometry(const CalibrationInput& in_raw,
                                    const OdometryParameters& nominal,
                                    const CalibrationOptions& opt) {
  nominal.validate();
  OdometryParameters nom = nominal;
  nom.encoder_scale = 1.0;  // distances below are "indicated" ones (nominal radius)
  const double q = nom.metresPerCount();
  const auto enc = sortedByTime(in_raw.encoders);
  const auto gyro = sortedByTime(in_raw.gyro);
  const auto steer = sortedByTime(in_raw.steering);
  if (enc.size() < 2) throw std::runtime_error("calibration: no wheel encoder data");
  if (gyro.empty()) throw std::runtime_error("calibration: no gyro data");
  if (steer.empty()) throw std::runtime_error("calibration: no steering angle data");
  CalibrationResult r;
  r.duration = enc.back().t - enc.front().t;

  std::vector<GpsSample> rtk;
  for (const auto& g : sortedByTime(in_raw.gps)) {
    if (g.quality == 4 && std::isfinite(g.x) && std::isfinite(g.y)) {
      rtk.push_back(g);
    } else {
      ++r.other_fixes;
    }
  }
  r.rtk_fixes = static_cast<long>(rtk.size());
  if (rtk.size() < 20) {
    throw std::runtime_error("calibration: only " + std::to_string(rtk.size()) +
                             " RTK-fixed GPS fixes (quality 4); need a drive under open sky");
  }
  const Counts counts(enc, opt.max_encoder_gap);

  // Chains of RTK fixes without gaps.
  std::vector<int> chain(rtk.size(), 0);
  for (std::size_t i = 1; i < rtk.size(); ++i) {
    const double dt = rtk[i].t - rtk[i - 1].t;
    chain[i] = chain[i - 1] + ((dt <= 0.0 || dt > opt.max_gps_gap) ? 1 : 0);
  }

  // Antenna -> base_link, yaw from the track direction (+-5 fixes), two passes.
  std::vector<Eigen::Vector2d> pos(rtk.size());
  for (std::size_t i = 0; i < rtk.size(); ++i) pos[i] = {rtk[i].x, rtk[i].y};
  const Eigen::Vector2d lever = in_raw.lever_arm;
  for (int pass = 0; pass < 2 && lever.norm() > 0.0; ++pass) {
    std::vector<double> yaw(rtk.size(), std::nan(""));
    for (std::size_t i = 0; i < rtk.size(); ++i) {
      std::size_t a = i, b = i;
      for (int k = 0; k < 5 && a > 0 && chain[a - 1] == chain[i]; ++k) --a;
      for (int k = 0; k < 5 && b + 1 < rtk.size() && chain[b + 1] == chain[i]; ++k) ++b;
      const Eigen::Vector2d d = pos[b] - pos[a];
      if (d.norm() > 0.3) yaw[i] = std::atan2(d.y(), d.x());
    }
    // Standing still: the last (or the next) known yaw.
    double last = std::nan("");
    for (double& y : yaw) {
      if (std::isnan(y)) {
        y = last;
      } else {
        last = y;
      }
    }
    last = std::nan("");
    for (auto it = yaw.rbegin(); it != yaw.rend(); ++it) {
      if (std::isnan(*it)) {
        *it = last;
      } else {
        last = *it;
      }
    }
    for (std::size_t i = 0; i < rtk.size(); ++i) {
      const double y = std::isnan(yaw[i]) ? 0.0 : yaw[i];
      const Eigen::Vector2d off(std::cos(y) * lever.x() - std::sin(y) * lever.y(),
                                std::sin(y) * lever.x() + std::cos(y) * lever.y());
      pos[i] = Eigen::Vector2d(rtk[i].x, rtk[i].y) - off;
    }
  }

  // Contiguous windows within the chains.
  std::vector<Window> w;
  for (std::size_t a = 0; a < rtk.size();) {
    std::size_t b = a + 1;
    while (b < rtk.size() && chain[b] == chain[a] && rtk[b].t - rtk[a].t < 0.999 * opt.window) ++b;
    if (b >= rtk.size() || chain[b] != chain[a]) {
      a = b;
      continue;
    }
    Window x;
    x.chain = chain[a];
    x.t0 = rtk[a].t;
    x.t1 = rtk[b].t;
    x.p0 = pos[a];
    x.p1 = pos[b];
    const Eigen::Vector2d d = x.p1 - x.p0;
    x.chord = d.norm();
    x.heading = std::atan2(d.y(), d.x());
    const auto dn = counts.meanDelta(x.t0, x.t1);
    const auto g = meanIn(gyro, x.t0, x.t1);
    a = b;
    if (!dn || !g) continue;
    x.d_enc = *dn * q;
    x.gyro = *g;
    const double dt = x.t1 - x.t0;
    x.moving = x.chord / dt > opt.min_speed && x.d_enc / dt > 0.5 * opt.min_speed;
    w.push_back(x);
  }
  r.windows = static_cast<long>(w.size());

  // Pairs of consecutive moving windows: GPS yaw rate and the gyro over the same span.
  struct Pair {
    std::size_t k;
    double rate_gps, gyro, dt;
  };
  std::vector<Pair> pairs;
  std::vector<double> rate_before(w.size(), std::nan("")), rate_after(w.size(), std::nan(""));
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    const Window &a = w[k], &b = w[k + 1];
    if (a.chain != b.chain || a.t1 != b.t0 || !a.moving || !b.moving) continue;
    const double dt = b.mid() - a.mid();
    const auto g = meanIn(gyro, a.mid(), b.mid());
    if (!g) continue;
    const double rate = wrapAngle(b.heading - a.heading) / dt;
    pairs.push_back({k, rate, *g, dt});
    rate_after[k] = rate;
    rate_before[k + 1] = rate;
  }
  for (std::size_t k = 0; k < w.size(); ++k) {
    w[k].straight = w[k].moving && std::abs(rate_before[k]) < opt.straight_rate &&
                    std::abs(rate_after[k]) < opt.straight_rate;  // NaN compares false
    if (w[k].straight) ++r.straight_windows;
  }
  if (r.straight_windows < opt.min_windows) {
    std::ostringstream m;
    m << "calibration: only " << r.straight_windows << " straight windows of " << opt.window
      << " s with RTK-fixed GPS; need " << opt.min_windows << " (" << r.other_fixes << " of "
      << r.other_fixes + r.rtk_fixes
      << " fixes were not RTK fixed: drive straight stretches under open sky)";
    throw std::runtime_error(m.str());
  }

  // 3. Encoder scale: d_enc = k d_gps over the straight windows.
  {
    Eigen::MatrixXd A(r.straight_windows, 1);
    Eigen::VectorXd b(r.straight_windows);
    long i = 0;
    for (const auto& x : w) {
      if (!x.straight) continue;
      A(i, 0) = x.chord;
      b(i) = x.d_enc;
      ++i;
    }
    const auto s = leastSquares(A, b);
    r.encoder_scale = {s.x(0), std::sqrt(s.cov(0, 0)), s.n,
                       "encoder / RTK-GPS distance over straight windows"};
  }
  const double k_scale = r.encoder_scale.value;

  // 4. Gyro bias: standing still, else gyro - GPS yaw rate on straight stretches.
  {
    std::vector<double> still;
    double span = 0.0;
    for (std::size_t i = 0; i < gyro.size(); ++i) {
      const double t = gyro[i].t;
      const auto d = counts.maxAbsDelta(t - 0.5, t + 0.5);
      if (d && *d * q <= opt.stationary_speed) {
        still.push_back(gyro[i].value);
        if (i > 0) span += std::min(t - gyro[i - 1].t, 0.1);
      }
    }
    if (span >= opt.min_stationary_time && still.size() >= 10) {
      const Eigen::MatrixXd A = Eigen::MatrixXd::Ones(static_cast<long>(still.size()), 1);
      const Eigen::VectorXd b =
          Eigen::Map<const Eigen::VectorXd>(still.data(), static_cast<long>(still.size()));
      const auto s = leastSquares(A, b);
      r.gyro_bias = {s.x(0), std::sqrt(s.cov(0, 0)), s.n, "mean gyro while standing still"};
    } else {
      std::vector<const Pair*> sp;
      for (const auto& p : pairs) {
        if (w[p.k].straight || w[p.k + 1].straight) sp.push_back(&p);
      }
      if (sp.size() < static_cast<std::size_t>(opt.min_windows)) {
        throw std::runtime_error("calibration: never standing still and only " +
                                 std::to_string(sp.size()) +
                                 " straight window pairs: cannot estimate the gyro bias");
      }
      Eigen::MatrixXd A(static_cast<long>(sp.size()), 1);
      Eigen::VectorXd b(static_cast<long>(sp.size()));
      for (std::size_t i = 0; i < sp.size(); ++i) {
        // Weighted by the span (sqrt(dt) rows): the sum telescopes over a stretch.
        const double sw = std::sqrt(sp[i]->dt);
        A(static_cast<long>(i), 0) = sw;
        b(static_cast<long>(i)) = sw * (sp[i]->gyro - sp[i]->rate_gps);
      }
      const auto s = leastSquares(A, b);
      r.gyro_bias = {s.x(0), std::sqrt(s.cov(0, 0)), s.n,
                     "gyro - RTK-GPS yaw rate on straight stretches"};
    }
  }
  const double bias = r.gyro_bias.value;

  // 5. Steering offset from the gyro (bias removed) and the encoder speed.
  {
    std::vector<double> a_rows, b_rows;
    double sum_l_over_v = 0.0;
    for (const auto& g : gyro) {
      const auto th = nearest(steer, g.t, 0.05);
      const auto dn = counts.meanDelta(g.t - 0.1, g.t + 0.1);
      if (!th || !dn) continue;
      const double v = *dn * q / 0.2 / k_scale;
      if (v < opt.min_speed || std::abs(*th) > opt.max_steering) continue;
      const double tn = std::tan(*th);
      a_rows.push_back(1.0 + tn * tn);
      b_rows.push_back(tn - (g.value - bias) * nom.wheelbase / v);
      sum_l_over_v += nom.wheelbase / v;
    }
    if (a_rows.size() < 100) {
      throw std::runtime_error("calibration: only " + std::to_string(a_rows.size()) +
                               " gyro samples while moving with a small steering angle");
    }
    const long n = static_cast<long>(a_rows.size());
    const auto s = leastSquares(Eigen::Map<const Eigen::MatrixXd>(a_rows.data(), n, 1),
                                Eigen::Map<const Eigen::VectorXd>(b_rows.data(), n));
    // Each steering sample serves gyro_rate / steering_rate gyro rows (nearest neighbour):
    // the effective number of independent rows is smaller by that factor.
    const double rate_ratio =
        std::max(1.0, static_cast<double>(gyro.size()) / static_cast<double>(steer.size()));
    const double se_formal = std::sqrt(s.cov(0, 0) * rate_ratio);
    const double se_bias = r.gyro_bias.std_error * sum_l_over_v / static_cast<double>(n);
    std::ostringstream method;
    method << "rho = v tan(theta - offset) / L with the gyro, |theta| < " << opt.max_steering
           << " rad";
    r.steering_offset = {s.x(0), std::hypot(se_formal, se_bias), n, method.str()};
  }

  // Steering offset cross-check from the GPS yaw rate of the window pairs (moving, small
  // steering over the pair's span): sec^2(theta) o = tan(theta) - rate_gps L / v.
  {
    std::vector<double> a_rows, b_rows;
    for (const auto& pr : pairs) {
      const Window &a = w[pr.k], &b = w[pr.k + 1];
      const auto th = meanIn(steer, a.mid(), b.mid());
      const auto dn = counts.meanDelta(a.mid(), b.mid());
      if (!th || !dn || std::abs(*th) > opt.max_steering) continue;
      const double v = *dn * q / pr.dt / k_scale;
      if (v < opt.min_speed) continue;
      const double tn = std::tan(*th);
      a_rows.push_back(1.0 + tn * tn);
      b_rows.push_back(tn - pr.rate_gps * nom.wheelbase / v);
    }
    if (a_rows.size() >= static_cast<std::size_t>(opt.min_windows)) {
      const long n = static_cast<long>(a_rows.size());
      const auto s = leastSquares(Eigen::Map<const Eigen::MatrixXd>(a_rows.data(), n, 1),
                                  Eigen::Map<const Eigen::VectorXd>(b_rows.data(), n));
      r.steering_offset_gps = {s.x(0), std::sqrt(s.cov(0, 0)), n,
                               "rho from the RTK-GPS heading changes (cross-check, not used)"};
    }
  }

  // Whole run: encoder distance / GPS track length (chords corrected to arcs with the
  // heading change the gyro gives over the window).
  double enc_sum = 0.0, gps_sum = 0.0;
  for (const auto& x : w) {
    if (!x.moving) continue;
    const double half = 0.5 * std::abs((x.gyro - bias) * (x.t1 - x.t0));
    const double arc = half > 1e-6 ? x.chord * half / std::sin(half) : x.chord;
    enc_sum += x.d_enc;
    gps_sum += arc;
  }
  r.gps_track_length = gps_sum;
  r.scale_whole_run = gps_sum > 0.0 ? enc_sum / gps_sum : 0.0;

  r.params = nominal;
  r.params.encoder_scale = r.encoder_scale.value;
  r.params.steering_offset = r.steering_offset.value;
  r.params.gyro_bias = r.gyro_bias.value;
  try {
    r.params.validate();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("calibration: implausible result: ") + e.what());
  }
  return r;
}

namespace {

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

void writeEstimate(std::ostream& o, const char* name, const Estimate& e) {
  o << "  " << name << ": {value: " << e.value << ", std_error: " << e.std_error
    << ", samples: " << e.samples << ", method: " << quoted(e.method) << "}\n";
}

}  // namespace

std::string formatCalibration(const CalibrationResult& r, const std::string& source) {
  std::ostringstream o;
  o << formatOdometryParameters(
      r.params,
      "Odometry parameters calibrated against RTK-GPS by calibrate_odometry\n"
      "(orchard_drivers). Source: " +
          source);
  o << std::setprecision(8);
  o << "calibration:\n"
    << "  source: " << quoted(source) << "\n";
  writeEstimate(o, "encoder_scale", r.encoder_scale);
  writeEstimate(o, "steering_offset", r.steering_offset);
  writeEstimate(o, "gyro_bias", r.gyro_bias);
  if (r.steering_offset_gps.samples > 0) {
    writeEstimate(o, "steering_offset_gps", r.steering_offset_gps);
  }
  o << "  scale_whole_run: " << r.scale_whole_run << "\n"
    << "  gps_track_length: " << r.gps_track_length << "\n"
    << "  duration: " << r.duration << "\n"
    << "  rtk_fixes: " << r.rtk_fixes << "\n"
    << "  other_fixes: " << r.other_fixes << "\n"
    << "  windows: " << r.windows << "\n"
    << "  straight_windows: " << r.straight_windows << "\n";
  return o.str();
}

}  // namespace orchard_drivers
