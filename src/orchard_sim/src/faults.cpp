#include "orchard_sim/scenario.hpp"

namespace orchard_sim {

std::vector<const FaultSpec*> activeFaults(const Scenario& s, double t) {
  std::vector<const FaultSpec*> out;
  for (const auto& f : s.faults) {
    if (f.activeAt(t)) out.push_back(&f);
  }
  return out;
}

const FaultSpec* activeFault(const Scenario& s, const std::string& sensor, double t) {
  for (const auto& f : s.faults) {
    if (f.sensor == sensor && f.activeAt(t)) return &f;
  }
  return nullptr;
}

}  // namespace orchard_sim
