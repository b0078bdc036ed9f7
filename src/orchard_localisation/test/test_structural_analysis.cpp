// Structural analysis: matching, Dulmage-Mendelsohn, MSO sets on small models with
// hand-computed answers, and the chapter's tractor model (SPEC.md section 3).
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/constraint_model.hpp"
#include "orchard_localisation/structural_analysis.hpp"

using namespace orchard_localisation;
using Names = std::vector<std::string>;
using Sets = std::vector<Names>;

namespace {

const std::string kModel = std::string(ORCHARD_CONFIG_DIR) + "/tractor_model.yaml";

// A model from "e1: x1 x2; e2: x2; ..." style constraint lists, every variable unknown.
BipartiteGraph graphOf(const std::vector<std::pair<std::string, std::vector<int>>>& rows,
                       int unknowns) {
  BipartiteGraph g;
  for (int i = 0; i < unknowns; ++i) g.unknowns.push_back("x" + std::to_string(i + 1));
  for (const auto& [name, adj] : rows) {
    g.constraints.push_back(name);
    g.adjacency.push_back(adj);
  }
  return g;
}

Sets namesOf(const BipartiteGraph& g, const std::vector<std::vector<int>>& sets) {
  Sets out;
  for (const auto& s : sets) {
    Names n;
    for (int i : s) n.push_back(g.constraints[i]);
    out.push_back(n);
  }
  return out;
}

std::vector<int> allOf(const BipartiteGraph& g) {
  std::vector<int> v(g.constraints.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<int>(i);
  return v;
}

// Independent check of findMsoSets: every subset that is proper structurally overdetermined
// (M = M+) with redundancy 1 is an MSO (redundancy is strictly monotone on PSO sets, so
// such a set has no PSO proper subset) and every MSO has redundancy 1.
std::set<std::vector<int>> bruteForceMsos(const BipartiteGraph& g) {
  std::set<std::vector<int>> out;
  const int n = static_cast<int>(g.constraints.size());
  for (unsigned mask = 1; mask < (1u << n); ++mask) {
    std::vector<int> s;
    for (int i = 0; i < n; ++i)
      if (mask & (1u << i)) s.push_back(i);
    const DmDecomposition dm = dulmageMendelsohn(g, s);
    if (dm.over_constraints == s && dm.redundancy() == 1) out.insert(s);
  }
  return out;
}

ConstraintModel tractor(const Names& sensors, const std::string& state = "") {
  // Table 1 of the chapter (c7, the wheel-difference kinematics, extends it).
  return ConstraintModel::loadFile(kModel).withoutExtensions().variant(sensors, state);
}
const Names kAll = {"encoder", "steering", "gps", "gyro", "laser"};

bool inClass(const StructuralAnalysisResult& r, const Names& cls) {
  return std::find(r.isolability_classes.begin(), r.isolability_classes.end(), cls) !=
         r.isolability_classes.end();
}

}  // namespace

TEST(Matching, MaximumMatchingOfSmallGraphs) {
  // e1: x1 x2, e2: x1, e3: x1 -> at most 2 (x1 and x2 covered by e1/e2 or e1/e3).
  const auto g = graphOf({{"e1", {0, 1}}, {"e2", {0}}, {"e3", {0}}}, 2);
  const Matching m = maximumMatching(g, allOf(g));
  EXPECT_EQ(m.size, 2);
  EXPECT_EQ(m.constraint_to_unknown[0], 1);  // e1 must take x2 for a maximum matching
  // Restricted to {e2, e3}: only x1 can be matched.
  EXPECT_EQ(maximumMatching(g, {1, 2}).size, 1);
  // A 3x3 chain e1:x1 x2, e2:x2 x3, e3:x3 has the perfect matching e1-x1, e2-x2, e3-x3.
  const auto chain = graphOf({{"e1", {0, 1}}, {"e2", {1, 2}}, {"e3", {2}}}, 3);
  const Matching p = maximumMatching(chain, allOf(chain));
  EXPECT_EQ(p.size, 3);
  EXPECT_EQ(p.constraint_to_unknown, (std::vector<int>{0, 1, 2}));
}

TEST(Dm, ThreeConstraintsOneUnknownHaveThreeMsosOfTwo) {
  const auto g = graphOf({{"e1", {0}}, {"e2", {0}}, {"e3", {0}}}, 1);
  const auto dm = dulmageMendelsohn(g, allOf(g));
  EXPECT_EQ(dm.redundancy(), 2);
  EXPECT_EQ(dm.over_constraints.size(), 3u);
  EXPECT_EQ(namesOf(g, findMsoSets(g)), (Sets{{"e1", "e2"}, {"e1", "e3"}, {"e2", "e3"}}));
}

TEST(Dm, JustAndUnderDeterminedPartsHaveNoMso) {
  // e1, e2: x1 (over-determined); e3: x1 x2 computes x2 (just-determined);
  // e4: x3 x4 cannot compute both (under-determined).
  const auto g = graphOf({{"e1", {0}}, {"e2", {0}}, {"e3", {0, 1}}, {"e4", {2, 3}}}, 4);
  const auto dm = dulmageMendelsohn(g, allOf(g));
  EXPECT_EQ(dm.over_constraints, (std::vector<int>{0, 1}));
  EXPECT_EQ(dm.over_unknowns, (std::vector<int>{0}));
  EXPECT_EQ(dm.just_constraints, (std::vector<int>{2}));
  EXPECT_EQ(dm.just_unknowns, (std::vector<int>{1}));
  EXPECT_EQ(dm.under_constraints, (std::vector<int>{3}));
  EXPECT_EQ(dm.under_unknowns, (std::vector<int>{2, 3}));
  EXPECT_EQ(dm.redundancy(), 1);
  EXPECT_EQ(namesOf(g, findMsoSets(g)), (Sets{{"e1", "e2"}}));
}

TEST(Mso, TwoUnknownExample) {
  // e1: x1, e2: x1 x2, e3: x2, e4: x2 (redundancy 2). By hand: {e3,e4} (x2 twice),
  // {e1,e2,e3} and {e1,e2,e4} (x1 from e1, x2 from e2, checked by e3 or e4); {e2,e3,e4}
  // is not an MSO (e2 is the only equation in x1: its over-determined part is {e3,e4}).
  const auto g = graphOf({{"e1", {0}}, {"e2", {0, 1}}, {"e3", {1}}, {"e4", {1}}}, 2);
  EXPECT_EQ(dulmageMendelsohn(g, allOf(g)).redundancy(), 2);
  EXPECT_EQ(namesOf(g, findMsoSets(g)),
            (Sets{{"e3", "e4"}, {"e1", "e2", "e3"}, {"e1", "e2", "e4"}}));
  EXPECT_EQ(dulmageMendelsohn(g, {1, 2, 3}).over_constraints, (std::vector<int>{2, 3}));
}

TEST(Mso, NoRedundancyNoMso) {
  const auto g = graphOf({{"e1", {0, 1}}, {"e2", {1}}}, 2);
  EXPECT_EQ(dulmageMendelsohn(g, allOf(g)).redundancy(), 0);
  EXPECT_TRUE(findMsoSets(g).empty());
  ConstraintModel m = ConstraintModel::fromNode(orchard_common::DataNode::loadString(
      "unknowns: [x1, x2]\nconstraints:\n  - {name: e1, variables: [x1, x2]}\n"
      "  - {name: e2, variables: [x2]}\n",
      "m.yaml"));
  const auto r = analyse(m);
  EXPECT_EQ(r.redundancy, 0);
  EXPECT_TRUE(r.residuals.empty());
  EXPECT_TRUE(r.isolability_classes.empty());
  EXPECT_EQ(r.undetectable, (Names{"e1", "e2"}));
}

TEST(Tractor, RedundancyFiveAndAllMsosMatchBruteForce) {
  const auto model = tractor(kAll);
  const auto g = BipartiteGraph::fromModel(model);
  const auto dm = dulmageMendelsohn(g, allOf(g));
  EXPECT_EQ(dm.redundancy(), 5);  // SPEC: 13 constraints, 8 unknowns
  EXPECT_EQ(dm.over_constraints.size(), 13u);
  const auto msos = findMsoSets(g);
  const auto brute = bruteForceMsos(g);
  EXPECT_EQ(std::set<std::vector<int>>(msos.begin(), msos.end()), brute);
  EXPECT_EQ(msos.size(), 104u);  // = the exhaustive search over all 8191 subsets
  // The smallest ones, by hand: odometry rotation vs gyro; the laser cues against gps.
  const Sets names = namesOf(g, msos);
  EXPECT_EQ(names[0], (Names{"c3", "m1", "m2", "m4"}));
  EXPECT_NE(std::find(names.begin(), names.end(), Names{"c6", "m5", "m6", "m7"}), names.end());
}

TEST(Tractor, IsolabilityBetweenRows) {
  const auto r = analyse(tractor(kAll));
  EXPECT_EQ(r.redundancy, 5);
  EXPECT_EQ(r.detectable.size(), 13u);
  // SPEC: c3, c6, m4, m5, m6, m7 isolable, each in its own class.
  for (const char* f : {"c3", "c6", "m4", "m5", "m6", "m7"}) EXPECT_TRUE(inClass(r, {f})) << f;
  // Structurally (no causality restrictions) c1, c2, c4 stay one group: the velocity chain
  // u_b -> u_g -> R is used all-or-nothing. c5, m1, m2, m3 come out isolable here (see the
  // report: the chapter's d1..d3 groups come from its five chosen residuals).
  EXPECT_TRUE(inClass(r, {"c1", "c2", "c4"}));
  EXPECT_EQ(r.isolability_classes.size(), 11u);
  // The residual selection reaches the same isolability and covers all faults.
  std::vector<std::vector<std::string>> res;
  for (const auto& kv : r.residuals) res.push_back(kv.second);
  for (const auto& s : res)
    EXPECT_NE(std::find(r.mso_sets.begin(), r.mso_sets.end(), s), r.mso_sets.end());
  for (const auto& f : r.detectable) {
    bool covered = false;
    for (const auto& s : res) covered |= std::find(s.begin(), s.end(), f) != s.end();
    EXPECT_TRUE(covered) << f;
  }
  auto signature = [&](const std::string& f) {
    std::vector<bool> sig;
    for (const auto& s : res) sig.push_back(std::find(s.begin(), s.end(), f) != s.end());
    return sig;
  };
  for (const auto& a : r.isolability_classes)
    for (const auto& b : r.isolability_classes)
      if (a != b) EXPECT_NE(signature(a[0]), signature(b[0])) << a[0] << " vs " << b[0];
  EXPECT_LE(r.residuals.size(), 5u);  // the chapter needs five; fewer MSOs reach this
  EXPECT_EQ(r.residuals[0].first, "r1");
}

TEST(Tractor, HeadlandDropsTheLaserCues) {
  const auto r = analyse(tractor(kAll, "headland"));
  EXPECT_EQ(r.redundancy, 2);  // 5 - 3 laser cues
  EXPECT_EQ(r.mso_sets.size(), 5u);
  EXPECT_EQ(r.undetectable, (Names{"c6"}));  // r is only computed, never checked
  EXPECT_TRUE(inClass(r, {"c3"}));
  EXPECT_TRUE(inClass(r, {"m4"}));
  EXPECT_TRUE(inClass(r, {"c1", "c2", "c4", "c5", "m3"}));
  EXPECT_EQ(analyse(tractor(kAll, "open_field")).redundancy, 2);
  EXPECT_EQ(analyse(tractor(kAll, "dense_trees")).redundancy, 5);
}

TEST(Tractor, AvailableSensors) {
  const auto no_gps = analyse(tractor({"encoder", "steering", "gyro", "laser"}));
  EXPECT_EQ(no_gps.redundancy, 4);
  for (const auto& s : no_gps.mso_sets) EXPECT_EQ(std::find(s.begin(), s.end(), "m3"), s.end());
  EXPECT_EQ(no_gps.detectable.size(), 12u);
  // Odometry alone: just-determined, nothing to check, no residual.
  const auto odo = analyse(tractor({"encoder", "steering"}));
  EXPECT_EQ(odo.redundancy, 0);
  EXPECT_TRUE(odo.mso_sets.empty());
  EXPECT_TRUE(odo.residuals.empty());
  EXPECT_TRUE(odo.detectable.empty());
  // Encoder + steering + gps in the headland: one relation, the dead-reckoning check.
  const auto gps = analyse(tractor({"encoder", "steering", "gps"}, "headland"));
  EXPECT_EQ(gps.redundancy, 1);
  EXPECT_EQ(gps.mso_sets, (Sets{{"c1", "c2", "c3", "c4", "c5", "m1", "m2", "m3"}}));
  EXPECT_EQ(gps.residuals.size(), 1u);
}

TEST(Tractor, JsonHasTheInterfaceKeys) {
  const std::string j = toJson(analyse(tractor(kAll, "headland")));
  for (const char* key :
       {"\"redundancy\": 2", "\"mso_sets\": [[\"c3\", \"m1\", \"m2\", \"m4\"]",
        "\"isolability_classes\": [", "\"detectable\": [", "\"residuals\": {\"r1\": ["})
    EXPECT_NE(j.find(key), std::string::npos) << key << "\n" << j;
}

TEST(Causality, IntegralCausalityAndNonInvertibleConstraints) {
  // e1: x1 = integral of x2 (differential: solvable for x1 only), e2: x1 measured,
  // e3: x2 measured. {e1, e2, e3} is an MSO; x2 from e3, x1 from e1 (integration), e2 is
  // the residual equation: realisable.
  const auto model = [](const std::string& e3) {
    return ConstraintModel::fromNode(orchard_common::DataNode::loadString(
        "unknowns: [x1, x2]\nconstraints:\n"
        "  - {name: e1, variables: [x1, x2], differential: true}\n"
        "  - {name: e2, variables: [x1]}\n  - " +
            e3 + "\n",
        "m.yaml"));
  };
  const auto g = BipartiteGraph::fromModel(model("{name: e3, variables: [x2]}"));
  EXPECT_EQ(g.solvable_for[0], (std::vector<int>{0}));  // differential: its first unknown
  EXPECT_EQ(g.solvable_for[2], (std::vector<int>{1}));
  EXPECT_EQ(namesOf(g, findMsoSets(g)), (Sets{{"e1", "e2", "e3"}}));
  EXPECT_TRUE(realisableWithIntegralCausality(g, {0, 1, 2}));
  // e3 involves x1 and x2 but can only be solved for x1: nothing computes x2 without
  // differentiating x1 through e1, so the same structure gives no realisable residual.
  const auto h =
      BipartiteGraph::fromModel(model("{name: e3, variables: [x1, x2], solvable_for: [x1]}"));
  EXPECT_EQ(namesOf(h, findMsoSets(h)), (Sets{{"e1", "e2", "e3"}}));
  EXPECT_FALSE(realisableWithIntegralCausality(h, {0, 1, 2}));
  const auto r = analyse(model("{name: e3, variables: [x1, x2], solvable_for: [x1]}"));
  EXPECT_EQ(r.mso_sets.size(), 1u);
  EXPECT_TRUE(r.causal_mso_sets.empty());
}

TEST(Causality, NonInvertibleOdometryGroupsEncoderAndSteering) {
  // If f_odo,tran and f_odo,rot are solved only for u_b and rho_b, dL and theta come only
  // from m1 and m2, which then always appear together: one class {m1, m2}.
  std::string text = R"(
unknowns: [dL, theta, R, psi, u_b, u_g, rho_b, r]
sensors: [encoder, steering, gps, gyro, laser]
constraints:
  - {name: c1, variables: [u_b, dL, theta], solvable_for: [u_b]}
  - {name: c2, variables: [u_g, u_b, psi]}
  - {name: c3, variables: [rho_b, dL, theta], solvable_for: [rho_b]}
  - {name: c4, variables: [R, u_g], differential: true}
  - {name: c5, variables: [psi, rho_b], differential: true}
  - {name: c6, variables: [r, R, psi]}
  - {name: m1, variables: [dL], sensor: encoder}
  - {name: m2, variables: [theta], sensor: steering}
  - {name: m3, variables: [R], sensor: gps}
  - {name: m4, variables: [rho_b], sensor: gyro}
  - {name: m5, variables: [r, R, psi], sensor: laser}
  - {name: m6, variables: [r, R, psi], sensor: laser}
  - {name: m7, variables: [r, R, psi], sensor: laser}
)";
  const auto r =
      analyse(ConstraintModel::fromNode(orchard_common::DataNode::loadString(text, "t")));
  EXPECT_EQ(r.redundancy, 5);
  EXPECT_EQ(r.mso_sets.size(), 104u);  // structure unchanged, only realisability
  EXPECT_EQ(r.causal_mso_sets.size(), 50u);
  const auto& c = r.causal_isolability_classes;
  EXPECT_NE(std::find(c.begin(), c.end(), Names{"m1", "m2"}), c.end());
  EXPECT_NE(std::find(c.begin(), c.end(), Names{"c1", "c2", "c4"}), c.end());
  for (const char* f : {"c3", "c6", "m4", "m5", "m6", "m7"})
    EXPECT_NE(std::find(c.begin(), c.end(), Names{f}), c.end()) << f;
  // The shipped model (odometry invertible): integral causality alone keeps 84 of 104.
  EXPECT_EQ(analyse(tractor(kAll)).causal_mso_sets.size(), 84u);
}
