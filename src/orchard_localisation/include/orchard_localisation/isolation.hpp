// Fault isolation from fault signatures (SPEC.md section 3): the structural analysis gives,
// for every residual r_j, the constraints (faults) it depends on; the residual tests give an
// alarm per residual. Under the exoneration assumption (a fault triggers every residual it
// enters) a fault set F explains the alarm pattern when the OR of its signature columns equals
// the pattern. ROS-free.
#pragma once

#include <string>
#include <vector>

namespace orchard_localisation {

struct FaultSignatureMatrix {
  std::vector<std::string> residuals;  // row names (r1 ... r5)
  std::vector<std::string> faults;     // column names (c1 ... m7)
  // incidence[j][f] = residual j depends on fault f. Size residuals x faults.
  std::vector<std::vector<bool>> incidence;

  // Throws std::invalid_argument (naming the row and its size) if the sizes disagree.
  void validate() const;
  std::vector<bool> column(std::size_t fault) const;
};

struct Diagnosis {
  bool detected = false;      // at least one residual in alarm
  bool consistent = false;    // some fault set (up to max_cardinality) explains the pattern
  bool single_fault = false;  // the candidates are single faults (exact column match)
  // Candidate explanations, each a sorted list of fault indices; all of the same (minimal)
  // cardinality. Empty when nothing is detected or nothing explains the pattern.
  std::vector<std::vector<std::size_t>> candidates;
  bool isolated() const { return candidates.size() == 1; }  // unique diagnosis
  // Candidate explanations as fault names joined with '+', e.g. "c3+m6".
  std::vector<std::string> names(const FaultSignatureMatrix& m) const;
};

// Candidates consistent with the alarms (alarms.size() == residuals): single faults whose
// column equals the pattern; if none, the minimal-cardinality fault sets (up to
// max_cardinality) whose columns OR to the pattern. Throws std::invalid_argument on sizes.
Diagnosis isolateFaults(const FaultSignatureMatrix& m, const std::vector<bool>& alarms,
                        std::size_t max_cardinality = 3);

// Faults grouped by equal signature columns (each group only group-wise isolable); faults
// with an all-zero column (undetectable) are returned separately.
struct IsolabilityGroups {
  std::vector<std::vector<std::size_t>> groups;  // in order of first fault index
  std::vector<std::size_t> undetectable;
};
IsolabilityGroups isolabilityGroups(const FaultSignatureMatrix& m);

}  // namespace orchard_localisation
