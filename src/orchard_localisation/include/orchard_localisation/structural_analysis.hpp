// Structural analysis of a constraint model (SPEC.md section 3; Blanke et al., Diagnosis and
// Fault-Tolerant Control, ch. 5; Krysander, Aslund & Nyberg 2008): the bipartite graph
// constraints x unknowns, a maximum matching (Boost.Graph's Edmonds matching), the
// Dulmage-Mendelsohn over-determined part, structural redundancy, ALL minimal structurally
// overdetermined (MSO) sets, detectability and isolability of single faults (one fault per
// constraint) and a residual selection. ROS-free.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "orchard_localisation/constraint_model.hpp"

namespace orchard_localisation {

/// Constraints x unknowns; only unknown variables give edges (known ones do not matter).
struct BipartiteGraph {
  std::vector<std::string> constraints;     ///< names, in model order
  std::vector<std::string> unknowns;        ///< names, in model order
  std::vector<std::vector<int>> adjacency;  ///< constraint -> indices of its unknowns
  /// Per constraint: the unknowns it may be solved for (Constraint::solvable_for; integral
  /// causality: a differential constraint only for its integrated state, e.g. R for c4).
  /// Empty (e.g. a hand-built graph) = any unknown of adjacency.
  std::vector<std::vector<int>> solvable_for;

  static BipartiteGraph fromModel(const ConstraintModel& model);
};

/// A maximum matching restricted to the constraints `subset` (indices, any order).
struct Matching {
  std::vector<int> constraint_to_unknown;  ///< -1 = unmatched (or not in the subset)
  std::vector<int> unknown_to_constraint;  ///< -1 = unmatched
  int size = 0;
};
Matching maximumMatching(const BipartiteGraph& graph, const std::vector<int>& subset);

/// Dulmage-Mendelsohn decomposition of the subgraph of `subset`: sorted constraint/unknown
/// indices of the over-determined (M+), just-determined (M0) and under-determined (M-) parts.
struct DmDecomposition {
  std::vector<int> over_constraints, over_unknowns;
  std::vector<int> just_constraints, just_unknowns;
  std::vector<int> under_constraints, under_unknowns;
  /// Structural redundancy |M+| - |var(M+)|.
  int redundancy() const {
    return static_cast<int>(over_constraints.size()) - static_cast<int>(over_unknowns.size());
  }
};
DmDecomposition dulmageMendelsohn(const BipartiteGraph& graph, const std::vector<int>& subset);

/// Every MSO set of the graph (exact: Krysander-Aslund-Nyberg basic algorithm with
/// memoisation), each sorted by constraint index; sorted by size, then lexicographically.
std::vector<std::vector<int>> findMsoSets(const BipartiteGraph& graph);

/// True if the MSO set `mso` gives a residual computable under integral causality: for some
/// constraint e of it, the others have a complete matching onto var(mso) that solves every
/// constraint only for unknowns in its solvable_for (integrate, never differentiate);
/// e is then the residual equation. Algebraic loops are allowed.
bool realisableWithIntegralCausality(const BipartiteGraph& graph, const std::vector<int>& mso);

struct StructuralAnalysisResult {
  int redundancy = 0;
  std::vector<std::string> overdetermined;  ///< constraints of M+
  std::vector<std::vector<std::string>> mso_sets;
  /// Partition of the detectable faults into classes that no MSO set separates (two faults
  /// are in one class iff exactly the same MSO sets contain them). Undetectable faults
  /// (constraints in no MSO) are in no class.
  std::vector<std::vector<std::string>> isolability_classes;
  std::vector<std::string> detectable;    ///< constraints in some MSO set, model order
  std::vector<std::string> undetectable;  ///< the other constraints
  /// Residual generators r1, r2 ...: MSO sets chosen greedily so that together they detect
  /// every detectable fault and reach the isolability of all MSO sets.
  std::vector<std::pair<std::string, std::vector<std::string>>> residuals;
  /// Diagnostic figures for the summary (not in the JSON): MSO sets realisable under
  /// integral causality and the isolability classes those alone give.
  std::vector<std::vector<std::string>> causal_mso_sets;
  std::vector<std::vector<std::string>> causal_isolability_classes;
};

StructuralAnalysisResult analyse(const ConstraintModel& model);

/// The INTERFACES.md JSON (keys redundancy, mso_sets, isolability_classes, detectable,
/// residuals).
std::string toJson(const StructuralAnalysisResult& result);
/// A short human-readable report.
std::string summary(const StructuralAnalysisResult& result);

}  // namespace orchard_localisation
