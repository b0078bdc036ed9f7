#include "orchard_localisation/structural_analysis.hpp"

#include <algorithm>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/max_cardinality_matching.hpp>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace orchard_localisation {

BipartiteGraph BipartiteGraph::fromModel(const ConstraintModel& model) {
  BipartiteGraph g;
  g.unknowns = model.unknowns();
  for (const auto& c : model.constraints()) {
    g.constraints.push_back(c.name);
    std::vector<int> adj;
    std::vector<int> outputs;
    for (const auto& v : c.variables) {
      const auto it = std::find(g.unknowns.begin(), g.unknowns.end(), v);
      if (it == g.unknowns.end()) continue;
      const int u = static_cast<int>(it - g.unknowns.begin());
      adj.push_back(u);
      const bool listed =
          std::find(c.solvable_for.begin(), c.solvable_for.end(), v) != c.solvable_for.end();
      if (c.solvable_for.empty() ? (!c.differential || outputs.empty()) : listed)
        outputs.push_back(u);
    }
    std::sort(outputs.begin(), outputs.end());
    g.solvable_for.push_back(outputs);
    std::sort(adj.begin(), adj.end());
    g.adjacency.push_back(adj);
  }
  return g;
}

Matching maximumMatching(const BipartiteGraph& graph, const std::vector<int>& subset) {
  const int nc = static_cast<int>(graph.constraints.size());
  const int nu = static_cast<int>(graph.unknowns.size());
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS>;
  // Vertices 0..nc-1 are constraints, nc..nc+nu-1 unknowns.
  Graph g(nc + nu);
  for (int c : subset) {
    if (c < 0 || c >= nc) throw std::out_of_range("maximumMatching: constraint index");
    for (int u : graph.adjacency[c]) boost::add_edge(c, nc + u, g);
  }
  std::vector<boost::graph_traits<Graph>::vertex_descriptor> mate(nc + nu);
  boost::edmonds_maximum_cardinality_matching(g, &mate[0]);
  const auto null = boost::graph_traits<Graph>::null_vertex();
  Matching m;
  m.constraint_to_unknown.assign(nc, -1);
  m.unknown_to_constraint.assign(nu, -1);
  for (int c = 0; c < nc; ++c) {
    if (mate[c] == null) continue;
    const int u = static_cast<int>(mate[c]) - nc;
    m.constraint_to_unknown[c] = u;
    m.unknown_to_constraint[u] = c;
    ++m.size;
  }
  return m;
}

DmDecomposition dulmageMendelsohn(const BipartiteGraph& graph, const std::vector<int>& subset) {
  const int nc = static_cast<int>(graph.constraints.size());
  const int nu = static_cast<int>(graph.unknowns.size());
  const Matching m = maximumMatching(graph, subset);
  std::vector<bool> in_subset(nc, false), used_unknown(nu, false);
  for (int c : subset) {
    in_subset[c] = true;
    for (int u : graph.adjacency[c]) used_unknown[u] = true;
  }
  // M+: alternating paths from unmatched constraints (constraint -edge-> unknown
  // -matching-> constraint). Every reached unknown is matched (else the matching would have
  // an augmenting path).
  std::vector<bool> over_c(nc, false), over_u(nu, false);
  std::vector<int> stack;
  for (int c : subset)
    if (m.constraint_to_unknown[c] < 0) {
      over_c[c] = true;
      stack.push_back(c);
    }
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    for (int u : graph.adjacency[c]) {
      if (over_u[u]) continue;
      over_u[u] = true;
      const int next = m.unknown_to_constraint[u];
      if (next >= 0 && !over_c[next]) {
        over_c[next] = true;
        stack.push_back(next);
      }
    }
  }
  // M-: alternating paths from unmatched unknowns (unknown -edge-> constraint -matching->
  // unknown).
  std::vector<std::vector<int>> unknown_adj(nu);
  for (int c : subset)
    for (int u : graph.adjacency[c]) unknown_adj[u].push_back(c);
  std::vector<bool> under_c(nc, false), under_u(nu, false);
  for (int u = 0; u < nu; ++u)
    if (used_unknown[u] && m.unknown_to_constraint[u] < 0) {
      under_u[u] = true;
      stack.push_back(u);
    }
  while (!stack.empty()) {
    const int u = stack.back();
    stack.pop_back();
    for (int c : unknown_adj[u]) {
      if (under_c[c]) continue;
      under_c[c] = true;
      const int next = m.constraint_to_unknown[c];
      if (next >= 0 && !under_u[next]) {
        under_u[next] = true;
        stack.push_back(next);
      }
    }
  }
  DmDecomposition dm;
  for (int c = 0; c < nc; ++c) {
    if (!in_subset[c]) continue;
    if (over_c[c])
      dm.over_constraints.push_back(c);
    else if (under_c[c])
      dm.under_constraints.push_back(c);
    else
      dm.just_constraints.push_back(c);
  }
  for (int u = 0; u < nu; ++u) {
    if (!used_unknown[u]) continue;
    if (over_u[u])
      dm.over_unknowns.push_back(u);
    else if (under_u[u])
      dm.under_unknowns.push_back(u);
    else
      dm.just_unknowns.push_back(u);
  }
  return dm;
}

namespace {

// Krysander, Aslund & Nyberg (2008), basic algorithm: M is an MSO iff it is structurally
// overdetermined (M = M+) with redundancy 1; otherwise every MSO in M lies in (M \ {e})+
// for some e in M. Memoising the visited sets keeps it polynomial in the number of
// distinct subsets actually visited (small for models of this size).
void msoSearch(const BipartiteGraph& graph, const DmDecomposition& dm,
               std::set<std::vector<int>>& visited, std::set<std::vector<int>>& out) {
  const std::vector<int>& m = dm.over_constraints;
  if (m.empty() || !visited.insert(m).second) return;
  if (dm.redundancy() == 1) {
    out.insert(m);
    return;
  }
  for (std::size_t i = 0; i < m.size(); ++i) {
    std::vector<int> rest = m;
    rest.erase(rest.begin() + static_cast<long>(i));
    msoSearch(graph, dulmageMendelsohn(graph, rest), visited, out);
  }
}

std::vector<std::string> names(const std::vector<std::string>& all, const std::vector<int>& ix) {
  std::vector<std::string> out;
  for (int i : ix) out.push_back(all[i]);
  return out;
}

// Faults i, j are in one class iff exactly the same chosen sets contain them.
std::vector<std::vector<int>> classesOf(const std::vector<std::vector<int>>& sets,
                                        const std::vector<int>& faults) {
  std::map<std::vector<int>, std::vector<int>> by_signature;
  std::vector<std::vector<int>> order;
  for (int f : faults) {
    std::vector<int> sig;
    for (std::size_t k = 0; k < sets.size(); ++k)
      if (std::binary_search(sets[k].begin(), sets[k].end(), f)) sig.push_back(static_cast<int>(k));
    by_signature[sig].push_back(f);
  }
  std::vector<std::vector<int>> out;
  for (auto& kv : by_signature) out.push_back(kv.second);
  std::sort(out.begin(), out.end());
  return out;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

std::string list(const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + quoted(v[i]);
  return s + "]";
}

std::string plain(const std::vector<std::string>& v) {
  std::string s = "{";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s + "}";
}

}  // namespace

bool realisableWithIntegralCausality(const BipartiteGraph& graph, const std::vector<int>& mso) {
  // The graph with the edges a differential constraint may not be solved for removed.
  BipartiteGraph causal = graph;
  for (std::size_t c = 0; c < causal.adjacency.size() && c < graph.solvable_for.size(); ++c)
    if (!graph.solvable_for[c].empty()) causal.adjacency[c] = graph.solvable_for[c];
  std::set<int> vars;
  for (int c : mso) vars.insert(graph.adjacency[c].begin(), graph.adjacency[c].end());
  for (std::size_t i = 0; i < mso.size(); ++i) {
    std::vector<int> rest = mso;
    rest.erase(rest.begin() + static_cast<long>(i));
    if (maximumMatching(causal, rest).size == static_cast<int>(vars.size())) return true;
  }
  return false;
}

std::vector<std::vector<int>> findMsoSets(const BipartiteGraph& graph) {
  std::vector<int> all(graph.constraints.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  std::set<std::vector<int>> visited, found;
  msoSearch(graph, dulmageMendelsohn(graph, all), visited, found);
  std::vector<std::vector<int>> out(found.begin(), found.end());
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  return out;
}

StructuralAnalysisResult analyse(const ConstraintModel& model) {
  const BipartiteGraph g = BipartiteGraph::fromModel(model);
  std::vector<int> all(g.constraints.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const DmDecomposition dm = dulmageMendelsohn(g, all);
  const std::vector<std::vector<int>> msos = findMsoSets(g);

  StructuralAnalysisResult r;
  r.redundancy = dm.redundancy();
  r.overdetermined = names(g.constraints, dm.over_constraints);
  for (const auto& s : msos) r.mso_sets.push_back(names(g.constraints, s));
  std::vector<int> detectable;
  for (int c : all) {
    const bool in_some = std::any_of(msos.begin(), msos.end(), [c](const auto& s) {
      return std::binary_search(s.begin(), s.end(), c);
    });
    (in_some ? r.detectable : r.undetectable).push_back(g.constraints[c]);
    if (in_some) detectable.push_back(c);
  }
  const std::vector<std::vector<int>> best = classesOf(msos, detectable);
  for (const auto& cl : best) r.isolability_classes.push_back(names(g.constraints, cl));
  std::vector<std::vector<int>> causal;
  for (const auto& s : msos)
    if (realisableWithIntegralCausality(g, s)) causal.push_back(s);
  for (const auto& s : causal) r.causal_mso_sets.push_back(names(g.constraints, s));
  std::vector<int> causal_detectable;
  for (int c : all)
    if (std::any_of(causal.begin(), causal.end(),
                    [c](const auto& s) { return std::binary_search(s.begin(), s.end(), c); }))
      causal_detectable.push_back(c);
  for (const auto& cl : classesOf(causal, causal_detectable))
    r.causal_isolability_classes.push_back(names(g.constraints, cl));

  // Greedy residual selection. Score of a selection: number of detectable faults covered
  // plus number of fault pairs separated (different signatures). Each step adds the MSO set
  // with the largest gain (ties: the smaller set, then the first in order); it stops when
  // the selection's classes equal those of all MSO sets and every fault is covered.
  auto score = [&](const std::vector<std::vector<int>>& sel) {
    const auto cls = classesOf(sel, detectable);
    std::size_t covered = 0;
    for (int f : detectable)
      for (const auto& s : sel)
        if (std::binary_search(s.begin(), s.end(), f)) {
          ++covered;
          break;
        }
    std::size_t same_pairs = 0;
    for (const auto& c : cls) same_pairs += c.size() * (c.size() - 1) / 2;
    const std::size_t n = detectable.size();
    return covered + (n * (n - 1) / 2 - same_pairs);
  };
  std::vector<std::vector<int>> selected;
  std::vector<bool> used(msos.size(), false);
  std::size_t current = 0;
  const std::size_t target = score(msos);  // all faults covered, classes as with all MSOs
  while (current < target) {
    std::size_t best_gain = 0;
    int best_k = -1;
    for (std::size_t k = 0; k < msos.size(); ++k) {
      if (used[k]) continue;
      auto trial = selected;
      trial.push_back(msos[k]);
      const std::size_t s = score(trial);
      const std::size_t gain = s > current ? s - current : 0;
      if (gain > best_gain ||
          (gain == best_gain && gain > 0 && best_k >= 0 && msos[k].size() < msos[best_k].size())) {
        best_gain = gain;
        best_k = static_cast<int>(k);
      }
    }
    if (best_k < 0) break;  // cannot happen: all MSO sets together reach the target
    used[best_k] = true;
    selected.push_back(msos[best_k]);
    current += best_gain;
  }
  for (std::size_t k = 0; k < selected.size(); ++k)
    r.residuals.emplace_back("r" + std::to_string(k + 1), names(g.constraints, selected[k]));
  return r;
}

std::string toJson(const StructuralAnalysisResult& r) {
  std::ostringstream o;
  o << "{\"redundancy\": " << r.redundancy << ",\n \"mso_sets\": [";
  for (std::size_t i = 0; i < r.mso_sets.size(); ++i) o << (i ? ", " : "") << list(r.mso_sets[i]);
  o << "],\n \"isolability_classes\": [";
  for (std::size_t i = 0; i < r.isolability_classes.size(); ++i)
    o << (i ? ", " : "") << list(r.isolability_classes[i]);
  o << "],\n \"detectable\": " << list(r.detectable) << ",\n \"residuals\": {";
  for (std::size_t i = 0; i < r.residuals.size(); ++i)
    o << (i ? ", " : "") << quoted(r.residuals[i].first) << ": " << list(r.residuals[i].second);
  o << "}}\n";
  return o.str();
}

std::string summary(const StructuralAnalysisResult& r) {
  std::ostringstream o;
  o << "structural redundancy: " << r.redundancy << "\n";
  o << "over-determined part: " << plain(r.overdetermined) << "\n";
  o << r.mso_sets.size() << " MSO sets:\n";
  for (const auto& s : r.mso_sets) o << "  " << plain(s) << "\n";
  o << "detectable faults: " << plain(r.detectable) << "\n";
  o << "undetectable faults: " << plain(r.undetectable) << "\n";
  o << "isolability classes:";
  for (const auto& c : r.isolability_classes) o << " " << plain(c);
  o << "\nunder integral causality (and non-invertible constraints): " << r.causal_mso_sets.size()
    << " of the MSO sets are realisable; isolability classes:";
  for (const auto& c : r.causal_isolability_classes) o << " " << plain(c);
  o << "\nresiduals:\n";
  for (const auto& [name, set] : r.residuals) o << "  " << name << ": " << plain(set) << "\n";
  return o.str();
}

}  // namespace orchard_localisation
