// RTK-GPS model: satellite visibility -> satellites, fix quality (with receiver-like
// hysteresis), a Gauss-Markov position error per quality, HDOP and GST sigmas, unscripted
// jump/freeze artifacts when leaving foliage shadow, and the scripted gps faults.
//
// Layers, each a pure function of the previous one plus its own random draws:
//   solution  = antenna truth + sigma(quality) * unit Gauss-Markov error
//   receiver  = solution + artifacts (decaying jump, or the previous output repeated)
//   published = receiver + scripted fault (step, ramp, freeze, dropout, noise)
// The random draws depend only on time and visibility, never on the scripted faults, so two
// models with the same seed and inputs differ exactly by the fault (the tests use this).
#include <algorithm>
#include <cmath>

#include "orchard_sim/sensors.hpp"

namespace orchard_sim {

namespace {

// Fix quality ranks, worst to best, and their GGA quality codes.
constexpr int kRankNone = 0, kRankSingle = 1, kRankDgps = 2, kRankFloat = 3, kRankFixed = 4;
constexpr int kGgaQuality[] = {0, 1, 2, 5, 4};

// Sky visibility needed for a quality (fraction of the sky above 15 deg that is open), and
// the satellites it needs. RTK fixed needs >= 6 satellites (SPEC: ~2 cm with 6 or more).
constexpr double kVisFixed = 0.75, kVisFloat = 0.5, kVisDgps = 0.4;
constexpr int kSatsFixed = 6, kSatsFloat = 5, kSatsAny = 4;
// A quality held is only lost when visibility falls this far below its threshold
// (threshold hysteresis: a visibility jittering around a threshold does not flicker).
constexpr double kHoldMargin = 0.05;
// Time the achievable better quality must persist before the receiver reports it, per rank
// reached (s). RTK fixed: ambiguity resolution, drawn uniformly in [5, 10] s.
constexpr double kDwell[] = {0.0, 1.0, 1.0, 2.0};
constexpr double kFixedDwellMin = 5.0, kFixedDwellMax = 10.0;
// Rate (1/s) at which the +-1 satellite jitter changes (a satellite rising/setting/slipping).
constexpr double kSatJitterRate = 0.2;
// Shadow exit detection for the artifacts: armed below kShadowArm, fires at kShadowExit.
constexpr double kShadowArm = 0.5, kShadowExit = 0.7;
// Jump artifact: offset decays with kJumpTau and ends after kJumpLength (< 1 % left).
constexpr double kJumpTau = 1.0, kJumpLength = 5.0;
constexpr double kNoFixHdop = 99.9;

double gauss(Rng& rng) { return std::normal_distribution<double>(0.0, 1.0)(rng); }
double uniform(Rng& rng, double a = 0.0, double b = 1.0) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}

/// Best quality rank the sky allows; `margin` lowers the visibility thresholds (to hold).
int achievableRank(double vis, int sats, double margin) {
  if (sats >= kSatsFixed && vis >= kVisFixed - margin) return kRankFixed;
  if (sats >= kSatsFloat && vis >= kVisFloat - margin) return kRankFloat;
  if (sats >= kSatsAny && vis >= kVisDgps - margin) return kRankDgps;
  if (sats >= kSatsAny) return kRankSingle;
  return kRankNone;
}

double sigmaOfRank(const GpsParams& p, int rank) {
  switch (rank) {
    case kRankFixed:
      return p.sigma_rtk_fixed;
    case kRankFloat:
      return p.sigma_rtk_float;
    case kRankDgps:
      return p.sigma_dgps;
    default:
      return p.sigma_single;
  }
}

/// HDOP from the satellite count: 0.5 at 14 satellites, growing as 1 / (n - 3) (4 is the
/// minimum for a 3D fix); one decimal as in GGA.
double hdopOf(int sats) {
  if (sats < kSatsAny) return kNoFixHdop;
  return std::round(10.0 * 0.5 * 11.0 / (sats - 3)) / 10.0;
}

double magnitudeAt(const FaultSpec& f, std::size_t i) {
  return i < f.magnitude.size() ? f.magnitude[i] : 0.0;
}

}  // namespace

GpsModel::GpsModel(const GpsParams& p, std::uint64_t seed) : p_(p), rng_(seed) {}

GpsFixData GpsModel::sample(const TractorState& truth, double sky_visibility,
                            const Scenario& scenario) {
  const double t = truth.t;
  const double vis = std::clamp(std::isfinite(sky_visibility) ? sky_visibility : 0.0, 0.0, 1.0);
  const bool first = rank_ < 0;
  const double dt = first ? 0.0 : t - last_t_;

  // Fixed number of draws per call, whatever the state (deterministic streams).
  const Eigen::Vector2d g(gauss(rng_), gauss(rng_));
  const double g_up = gauss(rng_);
  const double u_jitter = uniform(rng_);
  const double u_jitter_value = uniform(rng_);
  const Eigen::Vector2d fault_noise(gauss(rng_), gauss(rng_));

  // --- Gauss-Markov error, unit stationary variance: e' = phi e + sqrt(1 - phi^2) w.
  if (first) {
    error_ = g;  // start in the stationary distribution (no transient)
    error_up_ = g_up;
  } else if (dt > 0.0) {
    const double phi =
        p_.error_correlation_time > 0.0 ? std::exp(-dt / p_.error_correlation_time) : 0.0;
    const double w = std::sqrt(1.0 - phi * phi);
    error_ = phi * error_ + w * g;
    error_up_ = phi * error_up_ + w * g_up;
  }

  // --- satellites.
  if (!first && dt > 0.0 && u_jitter < kSatJitterRate * dt) {
    sat_jitter_ = static_cast<int>(std::floor(u_jitter_value * 3.0)) - 1;  // -1, 0, +1
  }
  const int in_view = std::max(0, p_.satellites_in_view);
  const int sats =
      std::clamp(static_cast<int>(std::lround(in_view * vis)) + sat_jitter_, 0, in_view);

  // --- fix quality with hysteresis: losses at once (below threshold - margin), gains one
  // rank at a time after the dwell of the rank gained.
  if (first) {
    rank_ = achievableRank(vis, sats, 0.0);  // the receiver has converged before t = 0
  } else {
    const int hold = achievableRank(vis, sats, kHoldMargin);
    const int best = achievableRank(vis, sats, 0.0);
    if (hold < rank_) {
      rank_ = hold;
      upgrade_since_ = -1.0;
    } else if (best > rank_) {
      if (upgrade_since_ < 0.0) {
        upgrade_since_ = t;
        if (rank_ + 1 == kRankFixed) fixed_dwell_ = uniform(rng_, kFixedDwellMin, kFixedDwellMax);
      }
      const double dwell = rank_ + 1 == kRankFixed ? fixed_dwell_ : kDwell[rank_ + 1];
      if (t - upgrade_since_ >= dwell - 1e-9) {
        ++rank_;
        upgrade_since_ = -1.0;
        if (rank_ < best) {  // keep climbing from now on
          upgrade_since_ = t;
          if (rank_ + 1 == kRankFixed) {
            fixed_dwell_ = uniform(rng_, kFixedDwellMin, kFixedDwellMax);
          }
        }
      }
    } else {
      upgrade_since_ = -1.0;
    }
  }

  // --- solution at the antenna (lever arm rotated by yaw; roll/pitch neglected).
  const double c = std::cos(truth.yaw), s = std::sin(truth.yaw);
  const Point2 antenna(truth.x + c * p_.mount.xyz.x() - s * p_.mount.xyz.y(),
                       truth.y + s * p_.mount.xyz.x() + c * p_.mount.xyz.y());
  GpsFixData fix;
  fix.stamp = t;
  fix.valid = true;
  fix.quality = kGgaQuality[rank_];
  fix.satellites = sats;
  if (first) held_position_ = antenna + p_.sigma_single * error_;
  if (rank_ > kRankNone) {
    const double sigma = sigmaOfRank(p_, rank_);
    fix.position = antenna + sigma * error_;
    fix.altitude = p_.altitude + 2.0 * sigma * error_up_;
    fix.hdop = hdopOf(sats);
    fix.sigma_east = fix.sigma_north = sigma;
    fix.sigma_up = 2.0 * sigma;
    held_position_ = fix.position;
  } else {
    fix.position = held_position_;
    fix.altitude = p_.altitude;
    fix.hdop = kNoFixHdop;
    fix.sigma_east = fix.sigma_north = fix.sigma_up = std::numeric_limits<double>::quiet_NaN();
  }

  // --- unscripted artifacts when leaving foliage shadow.
  if (vis < kShadowArm) in_shadow_ = true;
  if (in_shadow_ && vis >= kShadowExit) {
    in_shadow_ = false;
    const double u_happens = uniform(rng_), u_kind = uniform(rng_);
    const double angle = uniform(rng_, 0.0, 2.0 * M_PI), scale = uniform(rng_, 0.7, 1.3);
    if (u_happens < p_.artifact_rate_per_exit && t >= artifact_until_) {
      artifact_start_ = t;
      if (u_kind < 0.5) {
        freezing_ = false;
        jump_ = scale * p_.jump_magnitude * Eigen::Vector2d(std::cos(angle), std::sin(angle));
        artifact_until_ = t + kJumpLength;
      } else {
        freezing_ = !first;  // frozen_ holds the previous receiver output
        jump_.setZero();
        artifact_until_ = t + p_.freeze_duration;
      }
    }
  }
  if (t >= artifact_until_) {
    freezing_ = false;
    jump_.setZero();
  }
  GpsFixData receiver = fix;
  if (freezing_) {
    receiver = frozen_;
    receiver.stamp = t;
  } else {
    if (!jump_.isZero()) receiver.position += jump_ * std::exp(-(t - artifact_start_) / kJumpTau);
    frozen_ = receiver;
  }

  // --- scripted faults (times are truth.t).
  GpsFixData out = receiver;
  const FaultSpec* f = activeFault(scenario, "gps", t);
  if (f == nullptr || f->type != "freeze") {
    script_freeze_start_ = std::numeric_limits<double>::quiet_NaN();
  }
  if (f != nullptr) {
    if (f->type == "dropout") {
      out.valid = false;
    } else if (f->type == "freeze") {
      if (!(script_freeze_start_ == f->start)) {  // first fix of this freeze
        script_freeze_start_ = f->start;
        script_frozen_ = last_fix_.valid ? last_fix_ : receiver;
      }
      out = script_frozen_;
      out.stamp = t;
    } else if (f->type == "step") {
      out.position += Eigen::Vector2d(magnitudeAt(*f, 0), magnitudeAt(*f, 1));
    } else if (f->type == "ramp") {  // a drift growing from 0 at the start, gone at the end
      out.position += (t - f->start) * Eigen::Vector2d(magnitudeAt(*f, 0), magnitudeAt(*f, 1));
    } else if (f->type == "noise") {
      out.position += magnitudeAt(*f, 0) * fault_noise;
    }
  }

  if (out.valid) last_fix_ = out;
  last_t_ = t;
  last_visibility_ = vis;
  return out;
}

}  // namespace orchard_sim
