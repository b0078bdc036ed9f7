#include "orchard_localisation/localiser.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <queue>
#include <set>
#include <sstream>
#include <stdexcept>

#include "orchard_common/data_file.hpp"
#include "orchard_common/geometry.hpp"
#include "orchard_localisation/constraint_model.hpp"
#include "orchard_localisation/residuals.hpp"

namespace orchard_localisation {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require(bool ok, const std::string& name, double value, const std::string& why) {
  if (!ok)
    throw std::invalid_argument("LocaliserConfig: " + name + " = " + std::to_string(value) + ": " +
                                why);
}

// Processing order of inputs with equal stamps: rates and inputs first, then updates.
enum Kind { kGyro = 0, kSteering = 1, kEncoder = 2, kSemantic = 3, kGps = 4, kScan = 5 };

struct Input {
  double t = 0.0;
  int kind = 0;
  long seq = 0;
  std::int64_t left = 0, right = 0;
  double value = 0.0;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();
  int quality = 0;
  bool trusted = true;
  std::string state;
  std::shared_ptr<const LaserScan2D> scan;
};

struct Later {
  bool operator()(const Input& a, const Input& b) const {
    if (a.t != b.t) return a.t > b.t;
    if (a.kind != b.kind) return a.kind > b.kind;
    return a.seq > b.seq;
  }
};

struct GpsFix {
  double t = 0.0;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double sigma = 0.0;
  double odo = 0.0;
};

}  // namespace

std::string toString(FusionVariant v) {
  switch (v) {
    case FusionVariant::kSupervised:
      return "supervised";
    case FusionVariant::kUnsupervised:
      return "unsupervised";
    case FusionVariant::kGated:
      return "gated";
  }
  return "unknown";
}

FusionVariant fusionVariantFromString(const std::string& s) {
  if (s == "supervised") return FusionVariant::kSupervised;
  if (s == "unsupervised") return FusionVariant::kUnsupervised;
  if (s == "gated") return FusionVariant::kGated;
  throw std::invalid_argument("unknown fusion variant '" + s +
                              "' (expected supervised, unsupervised or gated)");
}

void LocaliserConfig::validate() const {
  ekf.validate();
  require(std::isfinite(wheel_radius) && wheel_radius > 0, "wheel_radius", wheel_radius, "> 0");
  require(std::isfinite(track_width) && track_width > 0, "track_width", track_width, "> 0");
  require(counts_per_rev > 0, "counts_per_rev", counts_per_rev, "> 0");
  require(std::isfinite(encoder_scale) && encoder_scale > 0, "encoder_scale", encoder_scale, "> 0");
  require(std::isfinite(steering_offset) && std::abs(steering_offset) < 0.5, "steering_offset",
          steering_offset, "finite, |.| < 0.5 rad");
  require(std::isfinite(gyro_bias) && std::abs(gyro_bias) < 0.5, "gyro_bias", gyro_bias,
          "finite, |.| < 0.5 rad/s");
  require(std::isfinite(unknown_speed_sigma) && unknown_speed_sigma > 0, "unknown_speed_sigma",
          unknown_speed_sigma, "> 0 m/s");
  require(std::isfinite(unknown_turn_rate_sigma) && unknown_turn_rate_sigma > 0,
          "unknown_turn_rate_sigma", unknown_turn_rate_sigma, "> 0 rad/s");
  require(std::isfinite(reorder_delay) && reorder_delay >= 0, "reorder_delay", reorder_delay,
          ">= 0");
  require(std::isfinite(max_reorder_delay) && max_reorder_delay >= 0 && max_reorder_delay <= 2.0,
          "max_reorder_delay", max_reorder_delay, "0..2 s");
  require(std::isfinite(lateness_margin) && lateness_margin >= 1.0, "lateness_margin",
          lateness_margin, ">= 1");
  require(std::isfinite(lateness_memory) && lateness_memory > 0, "lateness_memory", lateness_memory,
          "> 0 s");
  require(std::isfinite(max_replay) && max_replay >= 0, "max_replay", max_replay, ">= 0 s");
  require(std::isfinite(max_wait) && max_wait >= 0 && max_wait <= 10.0, "max_wait", max_wait,
          "0..10 s");
  require(std::isfinite(history_length) && history_length >= 0 && history_length <= 30.0,
          "history_length", history_length, "0..30 s");
  require(std::isfinite(history_interval) && history_interval > 0 && history_interval <= 1.0,
          "history_interval", history_interval, "(0, 1] s");
  require(std::isfinite(time_jump_reset) && time_jump_reset > 0, "time_jump_reset", time_jump_reset,
          "> 0");
  require(time_jump_inputs >= 1 && time_jump_inputs <= 10000, "time_jump_inputs",
          static_cast<double>(time_jump_inputs), "1..10000");
  require(std::isfinite(input_timeout) && input_timeout > 0, "input_timeout", input_timeout, "> 0");
  require(min_init_quality >= 1 && min_init_quality <= 5, "min_init_quality", min_init_quality,
          "1..5");
  require(std::isfinite(init_distance) && init_distance > 0.2, "init_distance", init_distance,
          "> 0.2 m");
  require(gate_nis > 0, "gate_nis", gate_nis, "> 0");
  require(std::isfinite(tree_position_sigma) && tree_position_sigma >= 0, "tree_position_sigma",
          tree_position_sigma, ">= 0 m");
  require(std::isfinite(row_lateral_sigma_floor) && row_lateral_sigma_floor > 0,
          "row_lateral_sigma_floor", row_lateral_sigma_floor, "> 0");
  require(std::isfinite(row_heading_sigma_floor) && row_heading_sigma_floor > 0,
          "row_heading_sigma_floor", row_heading_sigma_floor, "> 0");
  require(std::isfinite(row_noise_adapt_time) && row_noise_adapt_time >= 0, "row_noise_adapt_time",
          row_noise_adapt_time, ">= 0 s");
  require(std::isfinite(gps_sigma_floor) && gps_sigma_floor > 0, "gps_sigma_floor", gps_sigma_floor,
          "> 0");
  require(std::isfinite(gps_bias_share) && gps_bias_share >= 0 && gps_bias_share <= 0.99,
          "gps_bias_share", gps_bias_share, "0..0.99");
  require(std::isfinite(gps_white_adapt_fixes) && gps_white_adapt_fixes >= 0,
          "gps_white_adapt_fixes", gps_white_adapt_fixes, ">= 0");
  require(std::isfinite(gps_white_sigma_floor) && gps_white_sigma_floor > 0,
          "gps_white_sigma_floor", gps_white_sigma_floor, "> 0 m");
  require(!constraint_model_file.empty(), "constraint_model_file", 0, "empty");
  require(!supervisor_file.empty(), "supervisor_file", 0, "empty");
  require(!residuals_file.empty(), "residuals_file", 0, "empty");
}

double LocaliserConfig::metresPerCount() const {
  return 2.0 * M_PI * wheel_radius / (counts_per_rev * encoder_scale);
}

EquationContext vehicleContext(const LocaliserConfig& cfg) {
  EquationContext c;
  c.wheelbase = cfg.ekf.wheelbase;
  c.track = cfg.track_width;
  c.metres_per_count = cfg.metresPerCount();
  c.gps_lever_arm = cfg.gps_lever_arm;
  return c;
}

namespace {

// Everything the filter, the tests and the supervisor know after processing the inputs up
// to some stamp: copied as a snapshot into the filter history and restored to re-filter from
// a late input's stamp (LocaliserConfig::history_length). Reset on a time jump.
struct FilterState {
  std::optional<Supervisor> sup;
  LocalisationEkf ekf;
  // The GPS-free companion: the same predictions and laser updates as `ekf`, never a fix.
  // Its heading is where the sequential residuals that compare GPS displacements with the
  // dead-reckoned ones start their windows (psi0): a GPS fault the filter follows turns the
  // filter's own heading with it (a ramp across the motion tilts the track), so a residual
  // starting from that heading would not see it.
  LocalisationEkf gps_free;
  bool initialised = false;
  double t_pred = 0.0;
  std::string semantic = "open_field";
  bool rows_trusted = true;
  std::vector<ResidualTest> tests;
  std::vector<ResidualReport> reports;
  std::vector<double> alarm_since;  // per residual: start of the current alarm pattern
  Diagnosis diagnosis;
  std::optional<std::size_t> pending;  // best-explaining sensor of an ambiguous pattern
  double pending_since = 0.0;
  std::vector<bool> pending_pattern;
  std::vector<RowFeature> row_features;
  std::vector<TreeBearing> tree_bearings;  ///< of the last scan (row_features_t)
  double row_features_t = -kInf;
  std::map<std::string, InputCounters> counters;  // what processing did (fused, gated, ...)

  // Sensor state.
  double gyro_t = -kInf, gyro_rate = 0.0;
  double steer_t = -kInf, steer_angle = 0.0;
  double enc_t = -kInf, enc_v = 0.0;
  bool have_counts = false;
  std::int64_t last_left = 0, last_right = 0;
  double odo = 0.0;  // cumulative encoder distance (calibrated)
  double gps_t = -kInf, returns_t = -kInf, scan_t = -kInf;
  double first_t = kNaN;
  int last_quality = -1;
  std::deque<GpsFix> gps_hist;
  // White share of the GNSS noise per fix quality (LocaliserConfig::gps_white_adapt_fixes):
  // the variance per axis measured from consecutive fixes (NaN: none yet), the last fix
  // with the filter heading then.
  std::array<double, 10> gps_white_var{};
  std::array<int, 10> gps_white_n{};  // samples in it (the prior counts as one)
  std::optional<GpsFix> prev_fix;
  double prev_fix_psi = 0.0;
  int prev_fix_quality = -1;
  // Per residual: the generic generator of a sequential residual (residual_generator.hpp).
  std::vector<std::optional<SequentialResidualGenerator>> gens;
  double v_used = 0.0, rate_used = 0.0, var_v = 0.0, var_rate = 0.0;
  double enc_rate = 0.0;              // wheel-difference turn rate of the last encoder step
  std::string motion_model = "none";  // of the last prediction
  double speed_missing_since = kNaN, turn_missing_since = kNaN;  // no source since
  std::vector<bool> data_fault;                                  // per residual-model sensor
  // Initialisation from GPS.
  std::optional<GpsFix> init_first;
  double init_turn = 0.0;
  // Current row_canopy_depth_factor per row class (adapted), with the stamp of its last
  // adaptation.
  std::vector<double> canopy_depth, canopy_depth_t;
  // Row-line measurement noise per row class (LocaliserConfig::row_noise_adapt_time):
  // variance of the offset (m^2) and of the heading (rad^2), stamp of the last sample.
  struct RowNoise {
    double off = 0.0, head = 0.0, t = -kInf;
  };
  std::vector<RowNoise> row_noise;

  explicit FilterState(const EkfParameters& p) : ekf(p) {}
};

// Arrival bookkeeping per input kind, kept through re-filtering (a restored snapshot must
// not forget that an input was received or came late).
struct ArrivalCounters {
  long received = 0, stale = 0, non_finite = 0, late = 0;
  double max_lateness = 0.0;  // s behind the newest stamp at arrival, worst
  double sum_lateness = 0.0;  // of the late ones
};

// Processing order of inputs (the queue's, reversed): stamp, kind, arrival.
struct Key {
  double t;
  int kind;
  long seq;
};
Key keyOf(const Input& in) { return {in.t, in.kind, in.seq}; }
bool before(const Key& a, const Key& b) {
  if (a.t != b.t) return a.t < b.t;
  if (a.kind != b.kind) return a.kind < b.kind;
  return a.seq < b.seq;
}

struct Snapshot {
  Key next;  // the input processed next from this state
  FilterState state;
};

}  // namespace

struct Localiser::Impl : FilterState {
  std::shared_ptr<const orchard_map::OrchardMap> map;
  LocaliserConfig cfg;
  ConstraintModel cmodel;
  SupervisorModel smodel;
  ResidualModel rmodel;

  // Time machinery (reset on a time jump).
  std::priority_queue<Input, std::vector<Input>, Later> queue;
  long seq = 0;
  double newest = -kInf, last_processed = -kInf;
  std::deque<Snapshot> snapshots;  // filter history, oldest first
  std::deque<Input> processed;     // inputs processed since the oldest snapshot, in order
  std::map<std::string, ArrivalCounters> arrivals;
  long refilterings = 0;
  double lateness_env = 0.0, lateness_t = kNaN;  // envelope of the inputs' lateness
  mutable LocalisationEkf ahead;                 // the estimate extrapolated (estimate())
  std::vector<std::size_t> row_class;            // per map row: its class
  std::size_t row_classes = 0;
  std::array<double, 3> stream_newest{-kInf, -kInf, -kInf};  // gyro, steering, encoder
  // Inputs far behind the newest, with their counter: a time jump, or stragglers.
  std::vector<std::pair<Input, const char*>> behind;
  long resets = 0;  // time jumps back
  // Per (usable sensors, semantic state): the residual set against the structure.
  mutable std::map<std::pair<std::vector<std::string>, std::string>, VariantIsolability>
      variant_cache;

  Impl(std::shared_ptr<const orchard_map::OrchardMap> m, const LocaliserConfig& c)
      : FilterState(c.ekf),
        map(std::move(m)),
        cfg(c),
        cmodel(ConstraintModel::loadFile(c.constraint_model_file)),
        smodel(SupervisorModel::loadFile(c.supervisor_file)),
        rmodel(ResidualModel::loadFile(c.residuals_file, cmodel, smodel.sensors())),
        ahead(c.ekf) {
    if (!map) throw std::invalid_argument("Localiser: no map");
    // The signatures of this vehicle's residuals (wheelbase, track, encoder, lever arm).
    rmodel.deriveSignatures(equationContext(0.0));
    validateAcrossFiles();
    // Row classes: rows planted alike (tree spacing, trunk and canopy) share their noise.
    for (std::size_t r = 0; r < map->rows().size(); ++r) {
      const auto& a = map->rows()[r];
      std::size_t k = r;
      for (std::size_t q = 0; q < r && k == r; ++q) {
        const auto& b = map->rows()[q];
        if (a.tree_spacing == b.tree_spacing && a.trunk_radius == b.trunk_radius &&
            a.canopy_radius == b.canopy_radius && a.canopy_bottom == b.canopy_bottom &&
            a.canopy_top == b.canopy_top)
          k = row_class[q];
      }
      if (k == r) k = row_classes++;
      row_class.push_back(k);
    }
    for (const char* k : {"encoder", "steering", "gyro", "gps", "laser", "semantic"}) {
      counters[k] = InputCounters();
      arrivals[k] = ArrivalCounters();
    }
    resetState();
  }

  void resetState() {
    queue = decltype(queue)();
    newest = last_processed = -kInf;
    snapshots.clear();
    processed.clear();
    lateness_env = 0.0;
    lateness_t = kNaN;
    stream_newest.fill(-kInf);
    sup.emplace(smodel, "open_field", 0.0);
    ekf = LocalisationEkf(cfg.ekf);
    gps_free = LocalisationEkf(cfg.ekf);
    initialised = false;
    semantic = "open_field";
    rows_trusted = true;
    tests.clear();
    reports.clear();
    for (const auto& r : rmodel.residuals) {
      tests.emplace_back(r);
      ResidualReport rep;
      rep.name = r.name;
      rep.threshold =
          r.test == TestKind::kChiSquare && r.single_sample ? r.single_threshold : r.threshold;
      reports.push_back(rep);
    }
    for (const auto& [s, timeout] : rmodel.data_timeouts) {
      ResidualReport rep;
      rep.name = s + "_data";
      rep.threshold = timeout;
      reports.push_back(rep);
    }
    diagnosis = Diagnosis();
    pending.reset();
    row_features.clear();
    row_features_t = -kInf;
    gyro_t = steer_t = enc_t = gps_t = returns_t = scan_t = -kInf;
    gyro_rate = steer_angle = enc_v = 0.0;
    have_counts = false;
    odo = 0.0;
    first_t = kNaN;
    last_quality = -1;
    gps_hist.clear();
    gps_white_var.fill(kNaN);
    gps_white_n.fill(0);
    prev_fix.reset();
    prev_fix_quality = -1;
    gens.clear();
    for (const auto& r : rmodel.residuals) {
      gens.emplace_back();
      if (r.plan) gens.back().emplace(*r.plan, tractorEquations(), r.window);
    }
    v_used = rate_used = var_v = var_rate = enc_rate = 0.0;
    motion_model = "none";
    speed_missing_since = turn_missing_since = kNaN;
    data_fault.assign(rmodel.sensors.size(), false);
    init_first.reset();
    init_turn = 0.0;
    canopy_depth.assign(row_classes, cfg.row_canopy_depth_factor);
    canopy_depth_t.assign(row_classes, -kInf);
    const double prior = cfg.row_noise_prior_factor * cfg.row_noise_prior_factor;
    row_noise.assign(row_classes,
                     RowNoise{prior * std::pow(cfg.row_lateral_sigma_floor, 2),
                              prior * std::pow(cfg.row_heading_sigma_floor, 2), -kInf});
  }

  // ---------------------------------------------------------------- queue
  // Inputs wait in `queue` until they are reorder_delay older than the newest stamp, then are
  // processed in stamp order. One that comes later than that (a loaded machine delivers some
  // topics late) is not dropped: the state is restored from the filter history to just before
  // its stamp and everything since is processed again with it (robot_localization's
  // smooth_lagged_data). Only an input older than the history is stale.
  void add(Input in, const char* counter) {
    ArrivalCounters& a = arrivals[counter];
    ++a.received;
    if (!std::isfinite(in.t)) {
      ++a.non_finite;
      return;
    }
    if (in.t < newest - cfg.time_jump_reset) {
      // Far behind the newest stamp: the clock jumped back (bag loop, simulator restart) --
      // or a straggler from before a stall of the machine, delivered after newer inputs. Only
      // time_jump_inputs of them in a row, with nothing current in between, are a jump.
      in.seq = seq++;
      behind.emplace_back(std::move(in), counter);
      if (behind.size() < cfg.time_jump_inputs) return;
      std::vector<std::pair<Input, const char*>> replay;
      replay.swap(behind);
      resetState();  // start again, from the inputs of the new time line
      ++resets;
      for (auto& b : replay) {
        newest = std::max(newest, b.first.t);
        queue.push(std::move(b.first));
      }
      process(horizon());
      return;
    }
    if (!behind.empty()) {  // stragglers, not a jump: older than the history
      for (const auto& b : behind) ++arrivals[b.second].stale;
      behind.clear();
    }
    in.seq = seq++;
    const double lateness = std::isfinite(newest) ? newest - in.t : 0.0;
    if (lateness > 0.0) a.max_lateness = std::max(a.max_lateness, lateness);
    trackLateness(in.t, lateness);
    if (in.t < last_processed) {
      if (last_processed - in.t > cfg.max_replay || !refilterFrom(in)) {
        ++a.stale;
        return;
      }
      ++a.late;
      a.sum_lateness += lateness;
    }
    newest = std::max(newest, in.t);
    if (in.kind == kGyro || in.kind == kSteering || in.kind == kEncoder)
      stream_newest[in.kind] = std::max(stream_newest[in.kind], in.t);
    queue.push(std::move(in));
    process(horizon());
  }

  // How far to process: processingDelay() behind the newest input, and not past the newest
  // stamp of an odometry stream (gyro, steering, encoder: 50-100 Hz) that is merely behind
  // -- one that delivered within max_wait of the newest stamp. A stream that stalls on a
  // loaded machine then holds the processing instead of being taken for silent (its data
  // check would exclude the sensor); one that stays away longer is silent, and its data
  // check decides, max_wait late.
  double horizon() const {
    double upto = newest - processingDelay();
    for (double t : stream_newest)
      if (std::isfinite(t) && t >= newest - cfg.max_wait) upto = std::min(upto, t);
    return upto;
  }

  // The processing delay follows the measured lateness of the inputs (a loaded machine
  // delivers some topics 0.1-0.3 s behind the others): the envelope of the lateness, decaying
  // over lateness_memory of stamp time, times lateness_margin, between reorder_delay and
  // max_reorder_delay. Inputs within it are merely reordered; the rarer later ones re-filtered.
  void trackLateness(double t, double lateness) {
    if (std::isfinite(lateness_t) && t > lateness_t)
      lateness_env *= std::exp(-(t - lateness_t) / cfg.lateness_memory);
    if (!std::isfinite(lateness_t) || t > lateness_t) lateness_t = t;
    lateness_env = std::max(lateness_env, lateness);
  }
  double processingDelay() const {
    return std::clamp(cfg.lateness_margin * lateness_env, cfg.reorder_delay,
                      std::max(cfg.reorder_delay, cfg.max_reorder_delay));
  }

  // Restores the latest snapshot from before `late` and queues every input processed since
  // (the late one is queued by the caller). False when the history does not reach back.
  bool refilterFrom(const Input& late) {
    const Key key = keyOf(late);
    if (cfg.history_length <= 0.0 || snapshots.empty() || !before(snapshots.front().next, key))
      return false;
    auto it = snapshots.end() - 1;
    while (!before(it->next, key)) --it;  // the front one is before: stops there at the latest
    replay_horizon = last_processed;
    // The state, counters of what processing did included, goes back; the inputs since are
    // processed (and counted) again.
    static_cast<FilterState&>(*this) = it->state;
    while (!processed.empty() && !before(keyOf(processed.back()), it->next)) {
      queue.push(std::move(processed.back()));
      processed.pop_back();
    }
    last_processed = it->next.t;
    snapshots.erase(it, snapshots.end());
    ++refilterings;
    return true;
  }
  double replay_horizon = -kInf;  // a re-filtering processes at least up to here again

  void process(double upto) {
    upto = std::max(upto, replay_horizon);
    replay_horizon = -kInf;
    while (!queue.empty() && queue.top().t <= upto) {
      Input in = queue.top();
      queue.pop();
      if (cfg.history_length > 0.0) keepHistory(in);
      last_processed = std::max(last_processed, in.t);
      handle(in);
    }
  }

  // A snapshot before `in` when the last one is snapshot_interval old; inputs and snapshots
  // older than history_length behind it are forgotten (one snapshot always stays).
  void keepHistory(const Input& in) {
    if (snapshots.empty() || in.t - snapshots.back().next.t >= cfg.history_interval)
      snapshots.push_back({keyOf(in), static_cast<const FilterState&>(*this)});
    processed.push_back(in);
    while (snapshots.size() > 1 && snapshots[1].next.t < in.t - cfg.history_length)
      snapshots.pop_front();
    while (!processed.empty() && before(keyOf(processed.front()), snapshots.front().next))
      processed.pop_front();
  }

  // Cross-file validation at start-up (orchard_common::DataFileError naming file, field and
  // value): every sensor of the automaton is an input of the localiser, and something can
  // find it faulty -- a residual whose signature has it, or a data check -- or it would be
  // trusted for ever. (The residual model's sensors are checked to be the automaton's when
  // it loads; the residual sets against the constraint model likewise.)
  void validateAcrossFiles() const {
    // The semantic states are the semantic level's (orchard_msgs/SemanticState names): the
    // automaton and the constraint model must each know all of them and no other, or a state
    // the observer publishes would be ignored here.
    // `keyed`: the file's semantic_states is a map (an unknown state is its own field).
    const auto requireTheSemanticStates = [](const std::string& file,
                                             const std::vector<std::string>& names, bool keyed) {
      for (int i = 1; i <= orchard_map::kNumLabels; ++i) {
        const std::string name = orchard_map::labelName(static_cast<orchard_map::Label>(i));
        if (std::find(names.begin(), names.end(), name) == names.end())
          throw orchard_common::DataFileError(
              file, 0, "semantic_states", name,
              "missing: a state the semantic level publishes (orchard_msgs/SemanticState)");
      }
      for (const auto& name : names)
        if (!orchard_map::labelFromName(name))
          throw orchard_common::DataFileError(
              file, 0, keyed ? "semantic_states." + name : "semantic_states", name,
              "not a state of the semantic level (open_field, headland, dense_trees, "
              "sparse_trees, end_of_row)");
    };
    std::vector<std::string> automaton_states;
    for (const auto& st : smodel.semanticStates()) automaton_states.push_back(st.name);
    requireTheSemanticStates(cfg.supervisor_file, automaton_states, true);
    if (!cmodel.semanticStates().empty())
      requireTheSemanticStates(cfg.constraint_model_file, cmodel.semanticStates(), false);
    static const char* const kInputs[] = {"gps", "gyro", "encoder", "steering", "laser_rows"};
    for (const std::string& s : smodel.sensors()) {
      const std::string field = "sensors." + s;
      if (std::find(std::begin(kInputs), std::end(kInputs), s) == std::end(kInputs))
        throw orchard_common::DataFileError(
            cfg.supervisor_file, 0, field, s,
            "not an input of the localiser (gps, gyro, encoder, steering, laser_rows)");
      const auto col = rmodel.sensorIndex(s);
      bool detectable = false;
      if (col) {
        for (const auto& row : rmodel.signatures.incidence) detectable = detectable || row[*col];
        for (const auto& [d, timeout] : rmodel.data_timeouts) detectable = detectable || d == s;
      }
      if (!detectable)
        throw orchard_common::DataFileError(
            cfg.supervisor_file, 0, field, s,
            "no residual or data check of " + rmodel.source +
                " can find this sensor faulty: it could never be excluded");
    }
  }

  // ---------------------------------------------------------------- helpers
  std::size_t sensorCol(const std::string& s) const { return *rmodel.sensorIndex(s); }
  bool superviseOn() const { return cfg.variant == FusionVariant::kSupervised; }

  bool fused(const std::string& s) const {
    if (!superviseOn()) {
      if (s == "laser_rows") return rowsUsable();
      return true;
    }
    const auto f = sup->fusedSensors();
    if (std::find(f.begin(), f.end(), s) == f.end()) return false;
    if (s == "laser_rows" && !rows_trusted) return false;
    return true;
  }

  // The automaton's semantic_states decide where the laser can see rows (not a list in C++).
  bool rowsAvailable(const std::string& state) const {
    const auto st = smodel.semanticIndex(state);
    const auto rows = smodel.sensorIndex("laser_rows");
    return st && (!rows || !smodel.semanticStates()[*st].unavailable[*rows]);
  }
  // Rows to see in the current semantic state, and trusted by the semantic supervisor.
  bool rowsUsable() const { return rowsAvailable(semantic) && rows_trusted; }

  bool fresh(double t_sensor, double now) const { return now - t_sensor <= cfg.input_timeout; }

  // GNSS velocity along the estimated heading over the last second of fixes (NaN: too few).
  double gpsSpeed() const {
    if (gps_hist.size() < 2) return kNaN;
    const GpsFix& a = gps_hist.front();
    const GpsFix& b = gps_hist.back();
    if (b.t - a.t < 0.5) return kNaN;
    const Eigen::Vector3d x = ekf.pose();
    const Eigen::Vector2d dir(std::cos(x.z()), std::sin(x.z()));
    return (b.p - a.p).dot(dir) / (b.t - a.t);
  }

  // A sensor can be a source of the prediction at t: fused in the current mode (supervised;
  // every sensor in the other variants) and its data fresh.
  bool sourceReady(const std::string& sensor, double t) const {
    if (sensor == "encoder") return fresh(enc_t, t) && have_counts;
    if (sensor == "gyro") return fresh(gyro_t, t);
    if (sensor == "steering") return fresh(steer_t, t);
    if (sensor == "gps") return fresh(gps_t, t) && std::isfinite(gpsSpeed());
    return false;
  }

  // The motion model at t: the first of the automaton's list whose sensors are all fused and
  // fresh. Supervised, that is the supervisor's (Supervisor::motionModel) unless one of its
  // sensors fell silent since the last decision; the prediction reads nothing else.
  const MotionModel& motionModelAt(double t) const {
    const auto& names = smodel.sensors();
    std::vector<bool> ready =  // the mode's fused sensors (what fused() asks, once)
        superviseOn() ? sup->fusedMask() : std::vector<bool>(names.size(), true);
    for (std::size_t i = 0; i < names.size(); ++i) ready[i] = ready[i] && sourceReady(names[i], t);
    return smodel.motionModels()[smodel.motionModelFor(ready)];
  }

  // Prediction up to t with the motion model's sources only.
  void predictTo(double t) {
    if (!initialised || t <= t_pred) return;
    const double dt = t - t_pred;
    const MotionModel& mm = motionModelAt(t);
    motion_model = mm.name;
    const bool speed_known = mm.speed != "none";
    double v = 0.0, var_v_psd = 0.0;  // speed and, for no source, the PSD of what it could be
    const bool encoder_speed = mm.speed == "encoder";  // scaled by the EKF's 1 + k_s
    if (encoder_speed) {
      v = enc_v;
    } else if (mm.speed == "gps") {
      v = gpsSpeed();
    } else {
      // Unknown speed, constant over the gap (any value within unknown_speed_sigma): the
      // distance variance (sigma_v tau)^2 after a gap tau, added in steps of
      // sigma_v^2 (2 tau dt + dt^2): the same total whatever the step size.
      if (std::isnan(speed_missing_since)) speed_missing_since = t_pred;
      const double tau = t_pred - speed_missing_since;
      var_v_psd = std::pow(cfg.unknown_speed_sigma, 2) * (2.0 * tau + dt);
    }
    if (speed_known) speed_missing_since = kNaN;
    double rate = 0.0;
    if (mm.turn == "gyro" && speed_known) {
      ekf.predictWithGyro(dt, v, gyro_rate, encoder_speed);
      gps_free.predictWithGyro(dt, v, gyro_rate, encoder_speed);
      rate = gyro_rate - ekf.gyroBias();
      var_rate = std::pow(cfg.ekf.gyro_noise_density, 2) / std::max(dt, 1e-3);
    } else if (mm.turn == "steering" && speed_known) {
      ekf.predictWithSteering(dt, v, steer_angle, encoder_speed);
      gps_free.predictWithSteering(dt, v, steer_angle, encoder_speed);
      rate = steeringTurnRate(v, steer_angle, cfg.ekf.wheelbase);
      var_rate = std::pow(v * cfg.ekf.sigma_steering / cfg.ekf.wheelbase, 2);
    } else {
      // Rate inputs: the wheel difference, the gyro without a speed, or no source at all
      // (unknown rate, constant over the gap: as the unknown speed above).
      if (mm.turn == "none" && std::isnan(turn_missing_since)) turn_missing_since = t_pred;
      const double tau = mm.turn == "none" ? t_pred - turn_missing_since : 0.0;
      double psd = std::pow(cfg.unknown_turn_rate_sigma, 2) * (2.0 * tau + dt);
      if (mm.turn == "encoder") {
        rate = enc_rate;
        const double ads = std::abs(v) * dt;  // var(d psi) of the step from the wheel counts
        psd = (2.0 * std::pow(cfg.ekf.sigma_distance / cfg.track_width, 2) +
               std::pow(cfg.ekf.sigma_heading_per_m, 2)) *
              ads / dt;
      } else if (mm.turn == "gyro") {
        rate = gyro_rate - ekf.gyroBias();
        psd = std::pow(cfg.ekf.gyro_noise_density, 2);
      }
      ekf.predictWithRates(dt, v, var_v_psd, rate, psd, encoder_speed);
      // The gyro's rate with the companion's own bias estimate.
      const double own = mm.turn == "gyro" ? gyro_rate - gps_free.gyroBias() : rate;
      gps_free.predictWithRates(dt, v, var_v_psd, own, psd, encoder_speed);
      var_rate = psd / std::max(dt, 1e-3);
    }
    if (mm.turn != "none") turn_missing_since = kNaN;
    v_used = encoder_speed ? v * (1.0 + ekf.encoderScale()) : v;  // the true speed
    rate_used = rate;
    var_v = std::pow(cfg.ekf.sigma_distance, 2) * std::abs(v) / std::max(dt, 1e-3) + var_v_psd;
    t_pred = t;
  }

  // ---------------------------------------------------------------- tests and decisions
  void sample(std::size_t j, double value, double test_input) {
    ResidualReport& r = reports[j];
    r.value = value;
    const TestDecision d = tests[j].update(test_input);
    r.statistic = d.statistic;
    r.alarm = d.decision == Hypothesis::kH1;
  }

  std::vector<std::string> presentSensors(double now) const {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < rmodel.sensors.size(); ++i) {
      const std::string& s = rmodel.sensors[i];
      if (data_fault[i]) continue;
      if (s == "laser_rows" && !rowsUsable()) continue;
      (void)now;
      out.push_back(s);
    }
    return out;
  }

  void decide(double now) {
    // Data checks.
    std::vector<SensorDecision> events;
    const std::size_t nres = rmodel.residuals.size();
    for (std::size_t k = 0; k < rmodel.data_timeouts.size(); ++k) {
      const auto& [s, timeout] = rmodel.data_timeouts[k];
      double last = -kInf;
      bool applies = true;
      if (s == "gps") last = gps_t;
      if (s == "gyro") last = gyro_t;
      if (s == "encoder") last = enc_t;
      if (s == "steering") last = steer_t;
      if (s == "laser_rows") {
        last = returns_t;
        applies = rowsUsable();
      }
      if (!std::isfinite(last)) last = first_t;  // nothing yet: counted from the start
      const double age = std::isfinite(last) ? now - last : 0.0;
      const bool fault = applies && age > timeout;
      const std::size_t col = sensorCol(s);
      data_fault[col] = fault;
      ResidualReport& r = reports[nres + k];
      r.value = age;
      r.statistic = age;
      r.alarm = fault;
      r.active = applies;
    }
    // Residual existence.
    const auto present = presentSensors(now);
    std::vector<bool> alarms(nres), active(nres);
    for (std::size_t j = 0; j < nres; ++j) {
      active[j] = rmodel.exists(j, semantic, present);
      reports[j].active = active[j];
      alarms[j] = active[j] && reports[j].alarm;
    }
    std::vector<bool> excluded(rmodel.sensors.size(), false);
    const auto& validity = sup->validity();
    for (std::size_t i = 0; i < rmodel.sensors.size(); ++i) {
      const auto si = smodel.sensorIndex(rmodel.sensors[i]);
      excluded[i] = (si && !validity[*si]) || data_fault[i];
    }
    const CoverDiagnosis cd =
        isolateByCover(rmodel.signatures, alarms, active, excluded, &rmodel.reads,
                       rmodel.modes.empty() ? nullptr : &rmodel.modes);
    diagnosis = cd.diagnosis;
    bool any_alarm = false;
    for (bool a : cd.effective_alarms) any_alarm = any_alarm || a;
    std::set<std::size_t> h1;
    for (std::size_t i = 0; i < data_fault.size(); ++i)
      if (data_fault[i]) {
        events.push_back({rmodel.sensors[i], Hypothesis::kH1, true});
        h1.insert(i);
      }
    if (any_alarm) {
      if (cd.best && cd.diagnosis.candidates.size() == 1) {
        events.push_back({rmodel.sensors[*cd.best], Hypothesis::kH1, true});
        h1.insert(*cd.best);
        pending.reset();
      } else {
        if (!pending || pending_pattern != cd.effective_alarms || pending != cd.best) {
          pending = cd.best;
          pending_pattern = cd.effective_alarms;
          pending_since = now;
        }
        if (cd.best && now - pending_since >= rmodel.confirm_time) {
          events.push_back({rmodel.sensors[*cd.best], Hypothesis::kH1, true});
          h1.insert(*cd.best);
        } else {
          for (const auto& c : cd.diagnosis.candidates) {
            events.push_back({rmodel.sensors[c[0]], Hypothesis::kH1, false});
            h1.insert(c[0]);
          }
        }
      }
    } else {
      pending.reset();
    }
    // H0: every active residual of the sensor's signature in H0 and its data present. A
    // residual that also reads another excluded sensor says nothing of this one -- its alarm
    // is explained by that sensor, as in the isolation (a GPS excluded on the innovation a
    // gyro bias made comes back once the gyro is out and the GPS's other residuals agree) --
    // unless such residuals are all the evidence there is.
    for (std::size_t i = 0; i < rmodel.sensors.size(); ++i) {
      if (h1.count(i)) continue;
      bool all_quiet = true, independent_quiet = true, any_independent = false;
      for (std::size_t j = 0; j < nres; ++j) {
        if (!active[j] || !rmodel.signatures.incidence[j][i]) continue;
        const bool alarm = reports[j].alarm;
        all_quiet = all_quiet && !alarm;
        if (readsAnExcludedSensor(rmodel.reads, j, excluded, i)) continue;
        any_independent = true;
        independent_quiet = independent_quiet && !alarm;
      }
      if (any_independent ? independent_quiet : all_quiet)
        events.push_back({rmodel.sensors[i], Hypothesis::kH0, true});
    }
    if (superviseOn())
      sup->update(now, semantic, events);
    else
      sup->update(now, semantic, {});
  }

  // ---------------------------------------------------------------- input handlers
  void handle(const Input& in) {
    if (std::isnan(first_t)) first_t = in.t;
    predictTo(in.t);
    switch (in.kind) {
      case kGyro:
        onGyro(in);
        break;
      case kSteering:
        steer_t = in.t;
        steer_angle = in.value - cfg.steering_offset;
        ++counters["steering"].fused;
        break;
      case kEncoder:
        onEncoder(in);
        break;
      case kSemantic:
        onSemantic(in);
        break;
      case kGps:
        onGps(in);
        break;
      case kScan:
        onScan(in);
        break;
    }
    decide(in.t);
  }

  void onGyro(const Input& in) {
    gyro_t = in.t;
    gyro_rate = in.value;
    ++counters["gyro"].fused;
  }

  void onSemantic(const Input& in) {
    if (!smodel.semanticIndex(in.state)) {
      ++counters["semantic"].non_finite;  // unknown state name: ignored
      return;
    }
    if (in.state != semantic) returns_t = std::max(returns_t, in.t);  // the check restarts
    semantic = in.state;
    rows_trusted = in.trusted;
    ++counters["semantic"].fused;
  }

  void onEncoder(const Input& in) {
    InputCounters& c = counters["encoder"];
    if (!have_counts) {
      have_counts = true;
      last_left = in.left;
      last_right = in.right;
      enc_t = in.t;
      return;
    }
    const double dt = in.t - enc_t;
    if (dt <= 0.0) return;
    const double k = cfg.metresPerCount();
    Eigen::VectorXd counts(2);  // the encoder counts of this step (n_enc of m1)
    counts << static_cast<double>(in.left - last_left), static_cast<double>(in.right - last_right);
    const double dl = counts(0) * k;
    const double dr = counts(1) * k;
    last_left = in.left;
    last_right = in.right;
    const double ds = 0.5 * (dl + dr);
    odo += ds;
    enc_v = ds / dt;
    enc_rate = wheelTurnRate(dl, dr, cfg.track_width, dt);
    enc_t = in.t;
    ++c.fused;
    if (!initialised) {
      init_turn += (fresh(gyro_t, in.t) ? gyro_rate - cfg.gyro_bias : 0.0) * dt;
      return;
    }
    // Sequential residuals on the odometry clock: the knowns of this instant.
    Values knowns = sensorKnowns(in.t);
    knowns.set("n_enc", counts);
    EquationContext ctx = equationContext(in.t);
    ctx.dt = dt;
    ctx.speed = ds / dt;
    for (std::size_t j = 0; j < rmodel.residuals.size(); ++j) {
      if (!gens[j]) continue;
      if (auto s = gens[j]->step(knowns, ctx)) sequentialSample(j, *s);
    }
  }

  // The known variables of the sensors at `t` (a silent sensor's are absent).
  Values sensorKnowns(double t) const {
    Values v;
    if (fresh(steer_t, t)) v.set("theta_meas", steer_angle);
    if (fresh(gyro_t, t)) v.set("rho_gyro", gyro_rate);
    if (gps_free.initialised()) v.set("psi0", gps_free.pose().z());
    return v;
  }

  EquationContext equationContext(double t) const {
    EquationContext c = vehicleContext(cfg);
    c.heading = ekf.initialised() ? ekf.pose().z() : 0.0;  // (vehicle only before)
    c.gyro_bias = ekf.gyroBias();
    c.steering = fresh(steer_t, t) ? steer_angle : kNaN;
    return c;
  }

  // A sample of a sequential residual: the tested component, normalised.
  void sequentialSample(std::size_t j, const GeneratorSample& s) {
    const ResidualSpec& r = rmodel.residuals[j];
    if (!(s.duration > 0.0) || s.distance / s.duration < r.min_speed) return;
    const auto [res, magnitude] = testedComponent(s, r.component);
    if (!std::isfinite(res)) return;
    const double sd = r.normalisation.stddev(magnitude, s.mean_abs_steering, s.sigma_gps);
    sample(j, res, res / sd);
  }

  void onGps(const Input& in) {
    InputCounters& c = counters["gps"];
    const bool finite = in.p.allFinite() && in.cov.allFinite();
    if (!finite) {
      ++c.non_finite;
      return;
    }
    if (in.quality <= 0) return;  // no fix: the position is meaningless
    Eigen::Matrix2d cov = 0.5 * (in.cov + in.cov.transpose());
    const double floor2 = cfg.gps_sigma_floor * cfg.gps_sigma_floor;
    cov(0, 0) = std::max(cov(0, 0), floor2);
    cov(1, 1) = std::max(cov(1, 1), floor2);
    const double sigma = std::sqrt(0.5 * cov.trace());
    gps_t = in.t;
    GpsFix fix{in.t, in.p, sigma, odo};
    gps_hist.push_back(fix);
    while (!gps_hist.empty() && in.t - gps_hist.front().t > 1.0 + 1e-6)
      gps_hist.pop_front();  // GPS speed over 1 s

    // The fix's error: the slow part as the EKF's Gauss-Markov state (a new process when
    // the fix quality changes), the white part measured from consecutive fixes.
    const double var = sigma * sigma;
    const double white_var = std::min(whiteVariance(in, fix, var), var);
    ekf.setGnssErrorModel(std::sqrt(std::max(var - white_var, 1e-3 * var)),
                          in.quality != last_quality);
    const Eigen::Matrix2d white = cov * (white_var / var);
    if (!initialised) {
      tryInitialise(in, cov);
      last_quality = in.quality;
      return;
    }
    last_quality = in.quality;

    // Residuals: GPS innovation (dry run: gate -inf never fuses), speed, lateral.
    const EkfUpdateResult dry = ekf.updateGps(in.p, white, cfg.gps_lever_arm, -kInf);
    for (std::size_t j = 0; j < rmodel.residuals.size(); ++j) {
      const ResidualSpec& r = rmodel.residuals[j];
      if (r.kind == ResidualKind::kGpsInnovation && std::isfinite(dry.nis)) {
        sample(j, dry.nis, dry.nis);
      } else if (gens[j] && gens[j]->evaluatedOn("R_gps") && !fused("gps")) {
        // An excluded sensor's data starts and ends no window (and the statistic that
        // carried its fault restarts): after the fault the first window starts afresh.
        gens[j]->reset();
        tests[j].reset();
        reports[j].alarm = false;
        reports[j].statistic = 0.0;
      } else if (gens[j] && gens[j]->evaluatedOn("R_gps")) {
        Values knowns = sensorKnowns(in.t);
        knowns.set("R_gps", Eigen::VectorXd(in.p));
        EquationContext ctx = equationContext(in.t);
        ctx.sigma_gps = sigma;
        if (auto s = gens[j]->measurement(in.t, knowns, ctx)) sequentialSample(j, *s);
      } else if (r.kind == ResidualKind::kLateralGpsLaser) {
        lateralResidual(j, r, fix, cov);
      } else if (r.kind == ResidualKind::kAlongGpsLaser) {
        alongResidual(j, r, fix);
      }
    }
    decide(in.t);
    if (!fused("gps")) {
      ++c.excluded;
      return;
    }
    const double gate = cfg.variant == FusionVariant::kGated ? cfg.gate_nis : kInf;
    const EkfUpdateResult u = ekf.updateGps(in.p, white, cfg.gps_lever_arm, gate);
    if (u.fused()) {
      ++c.fused;
    } else if (u.status == EkfStatus::Gated) {
      ++c.gated;
    }
  }

  // The white variance per axis of this fix (LocaliserConfig::gps_white_adapt_fixes): the
  // difference of consecutive fixes of one quality minus the antenna displacement the
  // odometry gives, d, has E|d|^2 = 4 r + 4 s^2 (1 - phi) + sigma_distance^2 |ds| (r the white
  // variance per axis, s the slow error's sigma, phi its decay over dt). Averaged over the
  // fixes (the mean of the first ones, the prior counting as one), a sample outside the
  // chi-square(2) 99.9 % gate of the current figure skipped (a jump is a fault, not noise);
  // the prior is (1 - gps_bias_share) of the reported variance.
  double whiteVariance(const Input& in, const GpsFix& fix, double var) {
    const std::size_t q =
        std::min<std::size_t>(static_cast<std::size_t>(std::max(in.quality, 0)), 9);
    double& r = gps_white_var[q];
    const double prior = (1.0 - cfg.gps_bias_share) * var;
    int& n = gps_white_n[q];
    if (std::isnan(r)) {
      r = prior;
      n = 1;
    }
    const double psi = ekf.initialised() ? ekf.pose().z() : 0.0;
    // The odometry's displacement: only from encoders that are fused (an excluded sensor is
    // no input of the estimate, this one included).
    const bool odometry = fused("encoder") && fresh(enc_t, fix.t);
    if (cfg.gps_white_adapt_fixes > 0 && initialised && odometry && prev_fix &&
        prev_fix_quality == in.quality && fix.t - prev_fix->t > 0.0 &&
        fix.t - prev_fix->t <= 0.25) {
      const double dt = fix.t - prev_fix->t;
      const double ds = (fix.odo - prev_fix->odo) * (1.0 + ekf.encoderScale());
      const double mid = 0.5 * (psi + prev_fix_psi);
      const Eigen::Vector2d moved = ds * Eigen::Vector2d(std::cos(mid), std::sin(mid)) +
                                    leverInMap(psi) - leverInMap(prev_fix_psi);
      const Eigen::Vector2d d = (fix.p - prev_fix->p) - moved;
      const double phi = std::exp(-dt / cfg.ekf.gnss_bias_time_constant);
      const double slow = std::max(var - r, 0.0);
      const double odo_var = std::pow(cfg.ekf.sigma_distance, 2) * std::abs(ds);
      const double expected_axis = 2.0 * r + 2.0 * slow * (1.0 - phi) + 0.5 * odo_var;
      if (d.squaredNorm() / expected_axis < 13.8) {
        const double sample = 0.25 * (d.squaredNorm() - 4.0 * slow * (1.0 - phi) - odo_var);
        n = std::min(n + 1, static_cast<int>(std::ceil(cfg.gps_white_adapt_fixes)));
        r += (std::max(sample, 0.0) - r) / n;  // the mean, then an average over the last ones
      }
    }
    prev_fix = fix;
    prev_fix_psi = psi;
    prev_fix_quality = in.quality;
    return std::max(r, std::pow(cfg.gps_white_sigma_floor, 2));
  }

  // The GPS antenna's offset from base_link in the map frame at heading psi.
  Eigen::Vector2d leverInMap(double psi) const {
    const double c = std::cos(psi), s = std::sin(psi);
    return {c * cfg.gps_lever_arm.x() - s * cfg.gps_lever_arm.y(),
            s * cfg.gps_lever_arm.x() + c * cfg.gps_lever_arm.y()};
  }

  void lateralResidual(std::size_t j, const ResidualSpec& r, const GpsFix& fix,
                       const Eigen::Matrix2d& cov) {
    if (row_features.empty() || fix.t - row_features_t > 0.1) return;
    if (!rowsUsable()) return;
    const Eigen::Vector2d lever = leverInMap(ekf.pose().z());
    double sum = 0.0, var = 0.0;
    int n = 0;
    for (const RowFeature& f : row_features) {
      const auto& row = map->rows()[f.row];
      const Eigen::Vector2d d = row.end - row.start;
      const Eigen::Vector2d nrm = Eigen::Vector2d(-d.y(), d.x()).normalized();
      const double gps_off = lineOffset(fix.p - lever, row.start, d);
      sum += gps_off - f.lateral_offset;
      var += std::max(f.lateral_variance, row_noise[row_class[f.row]].off);
      (void)cov;
      (void)nrm;
      ++n;
    }
    if (n == 0) return;
    const double res = sum / n;
    const double sd0 = r.normalisation.stddev(0.0, 0.0, fix.sigma);
    const double sd = std::sqrt(sd0 * sd0 + var / (n * n));
    sample(j, res, res / sd);
  }

  // The variance of the along-row error a tree's bearing implies: the bearing's (edge
  // quantisation, and the tree's position across the line of sight) projected on the row.
  double treeAlongVariance(const TreeBearing& b) const {
    return std::pow(b.reach / b.sin_row, 2) * treeBearingVariance(b, cfg.tree_position_sigma);
  }

  // GPS along-row position of base_link (lever arm removed) vs the trees seen whole, same
  // mapped row: (GPS - estimate) - (trees - estimate), the trees' part as the inverse-variance
  // mean of their along-row errors of the estimate (the estimate's along-row error changes
  // little over the <= 0.1 s between scan and fix).
  void alongResidual(std::size_t j, const ResidualSpec& r, const GpsFix& fix) {
    if (tree_bearings.empty() || fix.t - row_features_t > 0.1) return;
    if (!rowsUsable()) return;
    const Eigen::Vector3d x = ekf.pose();
    const Eigen::Vector2d base = fix.p - leverInMap(x.z());
    double info = 0.0, weighted = 0.0;
    for (const TreeBearing& b : tree_bearings) {
      const auto& row = map->rows()[b.row];
      const Eigen::Vector2d u = (row.end - row.start).normalized();
      const double gps_err = (base - x.head<2>()).dot(u);  // GPS along-row minus the estimate
      const double w = 1.0 / treeAlongVariance(b);
      weighted += w * (gps_err + b.along_error);
      info += w;
    }
    if (!(info > 0.0)) return;
    const double res = weighted / info;
    const double sd0 = r.normalisation.stddev(0.0, 0.0, fix.sigma);
    const double sd = std::sqrt(sd0 * sd0 + 1.0 / info);
    sample(j, res, res / sd);
  }

  void onScan(const Input& in) {
    InputCounters& c = counters["laser"];
    const LaserScan2D& scan = *in.scan;
    scan_t = in.t;
    // The features of this scan only: none when it is not processed (headland, untrusted rows).
    row_features.clear();
    tree_bearings.clear();
    std::size_t valid = 0;
    for (double rr : scan.ranges)
      if (std::isfinite(rr) && rr >= scan.range_min && rr < scan.range_max) ++valid;
    const Eigen::Vector3d x = ekf.pose();
    // Blackout evidence only where the map says trees are in the fan: past the last trees
    // of a row the laser legitimately sees nothing.
    if (valid > 0 || !initialised || !treesInView(x, scan)) returns_t = in.t;
    if (!initialised || !rowsUsable()) return;
    RowFeatures rf;
    try {
      RowFeatureParams params = cfg.rows;
      params.scan_height = cfg.laser_height;
      rf = extractRowFeatures(scan, cfg.laser_mount, Pose2D{x.x(), x.y(), x.z()}, *map, params);
    } catch (const std::invalid_argument&) {
      ++c.non_finite;
      return;
    }
    {
      const double c = std::cos(x.z()), sn = std::sin(x.z());
      const Eigen::Vector2d laser(x.x() + c * cfg.laser_mount.x - sn * cfg.laser_mount.y,
                                  x.y() + sn * cfg.laser_mount.x + c * cfg.laser_mount.y);
      std::vector<RowFeature> kept;
      for (const RowFeature& f : rf.rows) {
        const auto& row = map->rows()[f.row];
        const auto q = orchard_map::queryLine(row.start, row.end, laser, x.z());
        const double ahead = q.forward ? row.length() - q.along : q.along;
        if (ahead >= cfg.row_end_margin) kept.push_back(f);
      }
      rf.rows = std::move(kept);
      // Trees of the kept rows, where the estimate knows its along-row position well enough
      // to tell the planting positions apart (3 sigma within a quarter of the spacing: with
      // the trunk's own quarter, no neighbour can be taken for it).
      std::vector<TreeBearing> seen;
      const Eigen::Matrix2d Pxy = ekf.poseCovariance().topLeftCorner<2, 2>();
      if (cfg.tree_bearings)
        for (const TreeBearing& b : rf.trees) {
          if (std::none_of(rf.rows.begin(), rf.rows.end(),
                           [&b](const RowFeature& f) { return f.row == b.row; }))
            continue;
          const auto& row = map->rows()[b.row];
          const Eigen::Vector2d u = (row.end - row.start).normalized();
          if (3.0 * std::sqrt(u.dot(Pxy * u)) > 0.25 * row.tree_spacing) continue;
          seen.push_back(b);
        }
      rf.trees = std::move(seen);
    }
    adaptCanopyDepth(rf.rows, in.t);
    for (RowFeature& f : rf.rows) {
      const auto& row = map->rows()[f.row];
      const double depth = canopy_depth[row_class[f.row]];
      if (depth > 0.0 && cfg.laser_height >= row.canopy_bottom &&
          cfg.laser_height <= row.canopy_top) {
        const double corr =
            depth * row.canopy_radius - cfg.rows.surface_offset_factor * row.trunk_radius;
        f.lateral_offset += f.lateral_offset >= 0.0 ? corr : -corr;
        f.lateral_innovation = f.lateral_offset - f.predicted_lateral_offset;
      }
    }
    row_features = rf.rows;
    tree_bearings = rf.trees;
    row_features_t = in.t;
    if (rf.rows.empty()) return;
    // Row innovation of the best-supported row (dry run), then the tests and the decision.
    struct Prepared {
      Eigen::Vector2d p0, d;
      double off, head, voff, vhead;
      std::size_t inliers;
    };
    std::vector<Prepared> prep;
    for (const RowFeature& f : rf.rows) {
      const auto& row = map->rows()[f.row];
      Eigen::Vector2d d = row.end - row.start;
      double off = f.lateral_offset;
      if (std::cos(x.z() - std::atan2(d.y(), d.x())) < 0.0) {  // driving against start->end
        d = -d;
        off = -off;
      }
      const RowNoise& rn = row_noise[row_class[f.row]];
      prep.push_back({row.start, d, off, f.heading, std::max(f.lateral_variance, rn.off),
                      std::max(f.heading_variance, rn.head), f.inliers});
    }
    adaptRowNoise(rf.rows, in.t);
    const auto best = std::max_element(prep.begin(), prep.end(), [](const auto& a, const auto& b) {
      return a.inliers < b.inliers;
    });
    const EkfUpdateResult dry =
        ekf.updateRowLine(best->p0, best->d, best->off, best->head, best->voff, best->vhead, -kInf);
    for (std::size_t j = 0; j < rmodel.residuals.size(); ++j)
      if (rmodel.residuals[j].kind == ResidualKind::kRowInnovation && std::isfinite(dry.nis))
        sample(j, dry.nis, dry.nis);
    decide(in.t);
    if (!fused("laser_rows")) {
      ++c.excluded;
      return;
    }
    const double gate = cfg.variant == FusionVariant::kGated ? cfg.gate_nis : kInf;
    for (const Prepared& p : prep) {
      const EkfUpdateResult u = ekf.updateRowLine(p.p0, p.d, p.off, p.head, p.voff, p.vhead, gate);
      gps_free.updateRowLine(p.p0, p.d, p.off, p.head, p.voff, p.vhead, gate);
      if (u.fused())
        ++c.fused;
      else if (u.status == EkfStatus::Gated)
        ++c.gated;
    }
    const Eigen::Vector3d mount(cfg.laser_mount.x, cfg.laser_mount.y, cfg.laser_mount.yaw);
    for (const TreeBearing& b : rf.trees) {
      const double var = treeBearingVariance(b, cfg.tree_position_sigma);
      ekf.updateBearing(b.position, mount, b.bearing, var, gate);
      gps_free.updateBearing(b.position, mount, b.bearing, var, gate);
    }
  }

  // Innovation-based estimate of the row-line measurement noise per row class (Mehra's
  // covariance matching): the innovation of the offset / heading against the pose estimate,
  // squared, minus what the pose uncertainty explains (n' P n, P_psi), averaged over
  // row_noise_adapt_time of stamp time, never below the noise floors. Canopies the floors
  // were not measured on (other trees, seasons, row angles) get their own noise, so that their
  // scatter is neither fused as information nor tested as a fault. The estimate uses the
  // innovations before this scan is fused.
  void adaptRowNoise(const std::vector<RowFeature>& rows, double t) {
    if (cfg.row_noise_adapt_time <= 0.0) return;
    const Eigen::Matrix3d P = ekf.poseCovariance();
    for (const RowFeature& f : rows) {
      const auto& row = map->rows()[f.row];
      const Eigen::Vector2d d = (row.end - row.start).normalized();
      const Eigen::Vector2d n(-d.y(), d.x());
      RowNoise& rn = row_noise[row_class[f.row]];
      const double dt = std::isfinite(rn.t) ? std::clamp(t - rn.t, 0.0, 1.0) : 0.0;
      rn.t = t;
      const double alpha = std::min(1.0, dt / cfg.row_noise_adapt_time);
      if (alpha <= 0.0) continue;
      const double e_off = f.lateral_innovation, e_head = f.heading_innovation;
      const double obs_off = std::max(e_off * e_off - n.dot(P.topLeftCorner<2, 2>() * n), 0.0);
      const double obs_head = std::max(e_head * e_head - P(2, 2), 0.0);
      rn.off =
          std::max(rn.off + alpha * (obs_off - rn.off), std::pow(cfg.row_lateral_sigma_floor, 2));
      rn.head = std::max(rn.head + alpha * (obs_head - rn.head),
                         std::pow(cfg.row_heading_sigma_floor, 2));
    }
  }

  // Canopy depth (fraction of the canopy radius) from the two rows of a lane: the mapped
  // row-to-row distance minus the measured one is twice the depth of the fitted lines (the
  // same canopy on both sides); an exponential average over row_canopy_adapt_time of stamp
  // time, per row class (other trees, other canopy depth).
  void adaptCanopyDepth(const std::vector<RowFeature>& rows, double t) {
    if (cfg.row_canopy_adapt_time <= 0.0 || rows.size() < 2) return;
    for (std::size_t a = 0; a < rows.size(); ++a)
      for (std::size_t b = 0; b < rows.size(); ++b) {
        if (!(rows[a].lateral_offset > 0.0 && rows[b].lateral_offset < 0.0)) continue;
        const auto& ra = map->rows()[rows[a].row];
        const auto& rb = map->rows()[rows[b].row];
        const std::size_t k = row_class[rows[a].row];
        if (row_class[rows[b].row] != k) continue;
        if (!(cfg.laser_height >= ra.canopy_bottom && cfg.laser_height <= ra.canopy_top)) continue;
        const double width = std::abs(lineOffset(rb.start, ra.start, ra.end - ra.start));
        if (width > orchard_map::OrchardMap::kMaxLaneWidth) continue;  // not one lane
        const double measured = rows[a].lateral_offset - rows[b].lateral_offset;
        const double shortfall =
            0.5 * (width - measured) + cfg.rows.surface_offset_factor * ra.trunk_radius;
        const double obs = std::clamp(shortfall / ra.canopy_radius, 0.0, 0.95);
        const double dt =
            std::isfinite(canopy_depth_t[k]) ? std::clamp(t - canopy_depth_t[k], 0.0, 0.1) : 0.0;
        canopy_depth_t[k] = t;
        const double alpha = std::min(1.0, dt / cfg.row_canopy_adapt_time);
        canopy_depth[k] += alpha * (obs - canopy_depth[k]);
        return;
      }
  }

  // At least two mapped trees in front of the laser, within 80 % of its range.
  bool treesInView(const Eigen::Vector3d& x, const LaserScan2D& scan) const {
    const double c = std::cos(x.z()), s = std::sin(x.z());
    const Eigen::Vector2d laser(x.x() + c * cfg.laser_mount.x - s * cfg.laser_mount.y,
                                x.y() + s * cfg.laser_mount.x + c * cfg.laser_mount.y);
    const double yaw = x.z() + cfg.laser_mount.yaw;
    const Eigen::Vector2d fwd(std::cos(yaw), std::sin(yaw));
    const double r = 0.8 * scan.range_max;
    int n = 0;
    for (const auto& tree : map->trees()) {
      const Eigen::Vector2d d = tree.position - laser;
      if (d.squaredNorm() < r * r && d.dot(fwd) > 0.5 && ++n >= 2) return true;
    }
    return false;
  }

  void tryInitialise(const Input& in, const Eigen::Matrix2d& cov) {
    if (in.quality < cfg.min_init_quality) return;
    GpsFix now{in.t, in.p, std::sqrt(0.5 * cov.trace()), odo};
    if (!init_first) {
      init_first = now;
      init_turn = 0.0;
      return;
    }
    const Eigen::Vector2d disp = in.p - init_first->p;
    const double d = disp.norm();
    if (d < cfg.init_distance) return;
    const double driven = odo - init_first->odo;
    const bool straight = std::abs(init_turn) < 0.05;
    const bool consistent = std::abs(std::abs(driven) - d) < 0.2 * d;
    if (!straight || !consistent) {  // not a straight line: start again from here
      init_first = now;
      init_turn = 0.0;
      return;
    }
    double psi = std::atan2(disp.y(), disp.x());
    if (driven < 0.0) psi = orchard_common::wrapAngle(psi + M_PI);
    // The heading of the displacement is the mean heading; the turn since is small.
    const Eigen::Vector2d lever = leverInMap(psi);
    Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
    const double s2 = now.sigma * now.sigma;
    P(0, 0) = P(1, 1) = s2 + 0.05 * 0.05;
    P(2, 2) = 2.0 * s2 / (d * d) + std::pow(0.05, 2);
    initialiseAt(in.t, Eigen::Vector3d((in.p - lever).x(), (in.p - lever).y(), psi), P);
  }

  void initialiseAt(double t, const Eigen::Vector3d& pose, const Eigen::Matrix3d& P) {
    ekf.reset(pose, P, cfg.gyro_bias, 0.002);
    gps_free = ekf;
    initialised = true;
    t_pred = t;
    for (auto& g : gens)
      if (g) g->reset();
    for (auto& test : tests) test.reset();
  }
};

Localiser::Localiser(std::shared_ptr<const orchard_map::OrchardMap> map,
                     const LocaliserConfig& config) {
  config.validate();
  impl_ = std::make_unique<Impl>(std::move(map), config);
}
Localiser::~Localiser() = default;
Localiser::Localiser(Localiser&&) noexcept = default;
Localiser& Localiser::operator=(Localiser&&) noexcept = default;

void Localiser::addEncoders(double t, std::int64_t left_counts, std::int64_t right_counts) {
  Input in;
  in.t = t;
  in.kind = kEncoder;
  in.left = left_counts;
  in.right = right_counts;
  impl_->add(std::move(in), "encoder");
}

void Localiser::addSteering(double t, double angle) {
  if (!std::isfinite(angle)) {
    ++impl_->arrivals["steering"].received;
    ++impl_->arrivals["steering"].non_finite;
    return;
  }
  Input in;
  in.t = t;
  in.kind = kSteering;
  in.value = angle;
  impl_->add(std::move(in), "steering");
}

void Localiser::addGyro(double t, double yaw_rate) {
  if (!std::isfinite(yaw_rate)) {
    ++impl_->arrivals["gyro"].received;
    ++impl_->arrivals["gyro"].non_finite;
    return;
  }
  Input in;
  in.t = t;
  in.kind = kGyro;
  in.value = yaw_rate;
  impl_->add(std::move(in), "gyro");
}

void Localiser::addGps(double t, const Eigen::Vector2d& antenna_map,
                       const Eigen::Matrix2d& covariance, int quality) {
  if (!antenna_map.allFinite() || !covariance.allFinite()) {
    ++impl_->arrivals["gps"].received;
    ++impl_->arrivals["gps"].non_finite;
    return;
  }
  Input in;
  in.t = t;
  in.kind = kGps;
  in.p = antenna_map;
  in.cov = covariance;
  in.quality = quality;
  impl_->add(std::move(in), "gps");
}

void Localiser::addScan(double t, const LaserScan2D& scan) {
  Input in;
  in.t = t;
  in.kind = kScan;
  in.scan = std::make_shared<LaserScan2D>(scan);
  impl_->add(std::move(in), "laser");
}

void Localiser::setSemanticState(double t, const std::string& state, bool row_features_trusted) {
  Input in;
  in.t = t;
  in.kind = kSemantic;
  in.state = state;
  in.trusted = row_features_trusted;
  impl_->add(std::move(in), "semantic");
}

bool Localiser::rowFeaturesTrusted() const { return impl_->rows_trusted; }

bool Localiser::rowFeaturesFused() const {
  return impl_->initialised && impl_->fused("laser_rows") && impl_->rowsUsable();
}

void Localiser::flush(double t) { impl_->process(t); }

void Localiser::initialise(double t, const Eigen::Vector3d& pose,
                           const Eigen::Matrix3d& covariance) {
  impl_->initialiseAt(t, pose, covariance);
}

bool Localiser::initialised() const { return impl_->initialised; }

std::optional<std::string> Localiser::initialPoseRefusal(double max_speed) const {
  if (!impl_->initialised) return std::nullopt;
  const LocaliserEstimate e = estimate();
  if (!e.valid) return std::nullopt;  // lost: the operator's pose is the way back
  if (std::abs(e.speed) <= max_speed) return std::nullopt;
  std::ostringstream o;
  o << "the tractor is moving (" << std::fixed << std::setprecision(2) << e.speed << " m/s, above "
    << max_speed << " m/s) in mode "
    << (impl_->sup ? impl_->sup->mode() : std::string("unsupervised"))
    << ": stop it first (an operator pose is accepted standing or when lost)";
  return o.str();
}

LocaliserEstimate Localiser::estimate() const {
  LocaliserEstimate e;
  const Impl& m = *impl_;
  e.stamp = m.t_pred;
  e.processing_delay = std::isfinite(m.newest) ? m.newest - m.horizon() : 0.0;
  if (!m.initialised) return e;
  e.gives =
      m.cfg.variant == FusionVariant::kSupervised ? m.sup->modeData().gives : ModeGives::kPose;
  e.valid = e.gives != ModeGives::kNone;
  e.pose = e.filter_pose = m.ekf.pose();
  e.filter_stamp = m.t_pred;
  e.covariance = m.ekf.poseCovariance();
  // Ahead to the newest input stamp with the last speed and turn rate (the inputs in
  // between are still queued): what the consumers of the pose control with.
  if (m.cfg.extrapolate_output && std::isfinite(m.newest) && m.newest > m.t_pred) {
    LocalisationEkf& ahead = m.ahead;  // assigned: keeps its filter objects
    ahead = m.ekf;
    const double dt = m.newest - m.t_pred;
    if (ahead.predictWithRates(dt, m.v_used, m.var_v * dt, m.rate_used, m.var_rate * dt, false) ==
        EkfStatus::Ok) {
      e.stamp = m.newest;
      e.pose = ahead.pose();
      e.covariance = ahead.poseCovariance();
    }
  }
  e.speed = m.v_used;
  e.yaw_rate = m.rate_used;
  e.var_speed = m.var_v;
  e.var_yaw_rate = m.var_rate;
  e.gyro_bias = m.ekf.gyroBias();
  e.gnss_bias = m.ekf.gnssBias();
  e.encoder_scale = m.ekf.encoderScale();
  e.motion_model = m.motion_model;
  return e;
}

std::vector<ResidualReport> Localiser::residuals() const { return impl_->reports; }

double Localiser::gpsWhiteSigma(int quality) const {
  if (quality < 0 || quality > 9) return kNaN;
  const double r = impl_->gps_white_var[static_cast<std::size_t>(quality)];
  if (std::isnan(r)) return kNaN;
  return std::sqrt(std::max(r, std::pow(impl_->cfg.gps_white_sigma_floor, 2)));
}
const Supervisor& Localiser::supervisor() const { return *impl_->sup; }
const Diagnosis& Localiser::lastDiagnosis() const { return impl_->diagnosis; }
std::vector<RowFeature> Localiser::lastRowFeatures() const { return impl_->row_features; }
std::vector<TreeBearing> Localiser::lastTreeBearings() const { return impl_->tree_bearings; }

InputCounters Localiser::counters(const std::string& input) const {
  const auto it = impl_->counters.find(input);
  const auto a = impl_->arrivals.find(input);
  if (it == impl_->counters.end() || a == impl_->arrivals.end())
    throw std::invalid_argument("unknown input '" + input +
                                "' (encoder, steering, gyro, gps, laser, semantic)");
  InputCounters c = it->second;
  c.received = a->second.received;
  c.stale = a->second.stale;
  c.non_finite += a->second.non_finite;
  c.late = a->second.late;
  c.max_lateness = a->second.max_lateness;
  c.mean_lateness = a->second.late > 0 ? a->second.sum_lateness / a->second.late : 0.0;
  return c;
}

long Localiser::refilterings() const { return impl_->refilterings; }
long Localiser::resets() const { return impl_->resets; }

const LocaliserConfig& Localiser::config() const { return impl_->cfg; }
const ResidualModel& Localiser::residualModel() const { return impl_->rmodel; }

VariantIsolability Localiser::residualSet() const {
  const Impl& m = *impl_;
  std::vector<std::string> usable;
  for (const auto& s : m.presentSensors(m.last_processed)) {
    const auto si = m.smodel.sensorIndex(s);
    if (!si || m.sup->validity()[*si]) usable.push_back(s);
  }
  const auto key = std::make_pair(usable, m.semantic);
  auto it = m.variant_cache.find(key);
  if (it == m.variant_cache.end())
    it = m.variant_cache.emplace(key, isolabilityOf(m.rmodel, m.cmodel, usable, m.semantic)).first;
  return it->second;
}

}  // namespace orchard_localisation
