// Semantic supervisor (SPEC.md section 4, last item): compares the observer's state with the
// state the a-priori map gives at the estimated metric pose (OrchardMap::labelAt).
//
// A pair (detected, map) is compatible if detected == map or the pair is listed in the config
// (config/semantic_supervisor.yaml, e.g. dense trees detected as sparse trees is tolerated).
// Hysteresis: an incompatible pair must persist for `inconsistency_hold` seconds before the
// inconsistency is declared (consistent = false), and compatible pairs must then persist for
// `recovery_hold` seconds before consistency is declared again. This table and these holds are
// the only ones: the mission supervisor acts on the declared verdict (SemanticState.consistent)
// and has no table of its own.
// The row localiser may be used when the state is declared consistent AND the map state is one
// of `row_localiser_states` AND the detected state is one of them too (no wrong input to the
// fusion while the observer disagrees); the localiser reads it as
// SemanticState.row_features_trusted.
// Time comes from the caller and must not go backwards (std::invalid_argument).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "orchard_map/orchard_map.hpp"

namespace orchard_semantic {

struct SemanticSupervisorConfig {
  double inconsistency_hold = 2.0;  ///< s
  double recovery_hold = 2.0;       ///< s
  /// compatible[detected - 1][map - 1]; the diagonal is always true.
  std::array<std::array<bool, 5>, 5> compatible{};
  std::array<bool, 5> row_localiser_states{};  ///< index = state id - 1

  SemanticSupervisorConfig();  ///< the diagonal only, rows in dense/sparse/end_of_row
  /// Loads and validates; errors are orchard_common::DataFileError naming file/field/value.
  static SemanticSupervisorConfig loadFile(const std::string& path);
  static SemanticSupervisorConfig loadString(const std::string& text, const std::string& source);
  bool isCompatible(orchard_map::Label detected, orchard_map::Label map) const;
};

struct SemanticSupervisorOutput {
  orchard_map::Label state = orchard_map::Label::kOpenField;      ///< detected
  orchard_map::Label map_state = orchard_map::Label::kOpenField;  ///< map at the pose
  bool compatible = true;  ///< this frame's pair, before the hysteresis
  bool consistent = true;  ///< declared (after the hysteresis)
  bool row_localiser_allowed = false;
  double pending_since = -1.0;  ///< start of the current run of the opposite verdict, -1 none
};

class SemanticSupervisor {
 public:
  /// `map` may be null when only the label overload of update() is used; it must outlive this.
  SemanticSupervisor(SemanticSupervisorConfig config, const orchard_map::OrchardMap* map);

  /// One frame: detected state at `time` with the estimated pose position (map frame).
  const SemanticSupervisorOutput& update(double time, orchard_map::Label detected,
                                         const orchard_map::Point2& position);
  /// Same with the map state given directly.
  const SemanticSupervisorOutput& update(double time, orchard_map::Label detected,
                                         orchard_map::Label map_state);
  const SemanticSupervisorOutput& output() const { return out_; }
  const SemanticSupervisorConfig& config() const { return config_; }
  /// Back to consistent with no history.
  void reset();

 private:
  SemanticSupervisorConfig config_;
  const orchard_map::OrchardMap* map_;
  SemanticSupervisorOutput out_;
  bool started_ = false;
  double last_time_ = 0.0;
  double run_start_ = -1.0;  // start of the current run of frames opposite to the verdict
};

}  // namespace orchard_semantic
