#include "orchard_localisation/isolation.hpp"

#include <functional>
#include <sstream>
#include <stdexcept>

namespace orchard_localisation {

void FaultSignatureMatrix::validate() const {
  if (incidence.size() != residuals.size()) {
    std::ostringstream os;
    os << "FaultSignatureMatrix: incidence has " << incidence.size() << " rows, residuals has "
       << residuals.size() << " names";
    throw std::invalid_argument(os.str());
  }
  for (std::size_t j = 0; j < incidence.size(); ++j) {
    if (incidence[j].size() != faults.size()) {
      std::ostringstream os;
      os << "FaultSignatureMatrix: incidence row " << residuals[j] << " has " << incidence[j].size()
         << " entries, expected " << faults.size() << " (faults)";
      throw std::invalid_argument(os.str());
    }
  }
}

std::vector<bool> FaultSignatureMatrix::column(std::size_t fault) const {
  if (fault >= faults.size())
    throw std::invalid_argument("FaultSignatureMatrix::column: fault index " +
                                std::to_string(fault) + " >= " + std::to_string(faults.size()));
  std::vector<bool> c(residuals.size());
  for (std::size_t j = 0; j < residuals.size(); ++j) c[j] = incidence[j][fault];
  return c;
}

std::vector<std::string> Diagnosis::names(const FaultSignatureMatrix& m) const {
  std::vector<std::string> out;
  for (const auto& c : candidates) {
    std::string s;
    for (std::size_t i = 0; i < c.size(); ++i) s += (i ? "+" : "") + m.faults.at(c[i]);
    out.push_back(s);
  }
  return out;
}

Diagnosis isolateFaults(const FaultSignatureMatrix& m, const std::vector<bool>& alarms,
                        std::size_t max_cardinality) {
  m.validate();
  if (alarms.size() != m.residuals.size())
    throw std::invalid_argument("isolateFaults: alarms has " + std::to_string(alarms.size()) +
                                " entries, expected " + std::to_string(m.residuals.size()) +
                                " (residuals)");
  Diagnosis d;
  for (bool a : alarms) d.detected = d.detected || a;
  if (!d.detected) return d;

  const std::size_t nf = m.faults.size();
  std::vector<std::vector<bool>> cols(nf);
  for (std::size_t f = 0; f < nf; ++f) cols[f] = m.column(f);

  // Single faults: exact column match.
  for (std::size_t f = 0; f < nf; ++f)
    if (cols[f] == alarms) d.candidates.push_back({f});
  if (!d.candidates.empty()) {
    d.consistent = d.single_fault = true;
    return d;
  }

  // Multiple faults: only faults whose column is a non-empty subset of the pattern can be
  // part of an exact explanation.
  std::vector<std::size_t> eligible;
  for (std::size_t f = 0; f < nf; ++f) {
    bool subset = true, any = false;
    for (std::size_t j = 0; j < alarms.size(); ++j) {
      if (cols[f][j] && !alarms[j]) subset = false;
      any = any || cols[f][j];
    }
    if (subset && any) eligible.push_back(f);
  }
  std::vector<std::size_t> chosen;
  std::function<void(std::size_t, std::size_t)> choose = [&](std::size_t from, std::size_t k) {
    if (chosen.size() == k) {
      std::vector<bool> u(alarms.size(), false);
      for (std::size_t f : chosen)
        for (std::size_t j = 0; j < u.size(); ++j) u[j] = u[j] || cols[f][j];
      if (u == alarms) d.candidates.push_back(chosen);
      return;
    }
    for (std::size_t i = from; i < eligible.size(); ++i) {
      chosen.push_back(eligible[i]);
      choose(i + 1, k);
      chosen.pop_back();
    }
  };
  for (std::size_t k = 2; k <= max_cardinality && d.candidates.empty(); ++k) choose(0, k);
  d.consistent = !d.candidates.empty();
  return d;
}

IsolabilityGroups isolabilityGroups(const FaultSignatureMatrix& m) {
  m.validate();
  IsolabilityGroups out;
  std::vector<std::vector<bool>> keys;
  for (std::size_t f = 0; f < m.faults.size(); ++f) {
    const auto c = m.column(f);
    bool any = false;
    for (bool b : c) any = any || b;
    if (!any) {
      out.undetectable.push_back(f);
      continue;
    }
    std::size_t g = 0;
    while (g < keys.size() && keys[g] != c) ++g;
    if (g == keys.size()) {
      keys.push_back(c);
      out.groups.emplace_back();
    }
    out.groups[g].push_back(f);
  }
  return out;
}

}  // namespace orchard_localisation
