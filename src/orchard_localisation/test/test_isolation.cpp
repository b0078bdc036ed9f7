// Fault isolation on a hand-made signature matrix shaped like the chapter's example: residuals
// r1..r5 over the constraints c1..c6, m1..m7, with two groups of equal columns (d1 = {c1, m1,
// m2}, d2 = {c2, c4, m3}) and the other faults isolable.
#include "orchard_localisation/isolation.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace ol = orchard_localisation;

namespace {

std::vector<bool> bits(const std::string& s) {
  std::vector<bool> b;
  for (char c : s) b.push_back(c == '1');
  return b;
}

// Columns (r1..r5) per fault.
ol::FaultSignatureMatrix example() {
  const std::vector<std::pair<std::string, std::string>> cols = {
      {"c1", "11000"}, {"c2", "10100"}, {"c3", "01010"}, {"c4", "10100"}, {"c5", "00110"},
      {"c6", "00101"}, {"m1", "11000"}, {"m2", "11000"}, {"m3", "10100"}, {"m4", "00010"},
      {"m5", "00100"}, {"m6", "00001"}, {"m7", "00011"}};
  ol::FaultSignatureMatrix m;
  m.residuals = {"r1", "r2", "r3", "r4", "r5"};
  m.incidence.assign(5, std::vector<bool>(cols.size(), false));
  for (std::size_t f = 0; f < cols.size(); ++f) {
    m.faults.push_back(cols[f].first);
    for (std::size_t j = 0; j < 5; ++j) m.incidence[j][f] = cols[f].second[j] == '1';
  }
  return m;
}

}  // namespace

TEST(Isolation, NoAlarmNoFault) {
  const auto d = ol::isolateFaults(example(), bits("00000"));
  EXPECT_FALSE(d.detected);
  EXPECT_TRUE(d.candidates.empty());
  EXPECT_FALSE(d.isolated());
}

TEST(Isolation, IsolableSingleFaults) {
  const auto m = example();
  for (const std::string f : {"c3", "c5", "c6", "m4", "m5", "m6", "m7"}) {
    std::size_t idx = 0;
    while (m.faults[idx] != f) ++idx;
    const auto d = ol::isolateFaults(m, m.column(idx));
    EXPECT_TRUE(d.detected) << f;
    EXPECT_TRUE(d.single_fault) << f;
    ASSERT_TRUE(d.isolated()) << f;
    EXPECT_EQ(d.names(m)[0], f);
  }
}

TEST(Isolation, EqualColumnsGiveGroups) {
  const auto m = example();
  const auto d1 = ol::isolateFaults(m, bits("11000"));
  EXPECT_TRUE(d1.single_fault);
  EXPECT_FALSE(d1.isolated());
  EXPECT_EQ(d1.names(m), (std::vector<std::string>{"c1", "m1", "m2"}));
  const auto d2 = ol::isolateFaults(m, bits("10100"));
  EXPECT_EQ(d2.names(m), (std::vector<std::string>{"c2", "c4", "m3"}));

  const auto g = ol::isolabilityGroups(m);
  EXPECT_TRUE(g.undetectable.empty());
  ASSERT_EQ(g.groups.size(), 9u);                               // 13 faults, 9 distinct columns
  EXPECT_EQ(g.groups[0], (std::vector<std::size_t>{0, 6, 7}));  // c1, m1, m2
  EXPECT_EQ(g.groups[1], (std::vector<std::size_t>{1, 3, 8}));  // c2, c4, m3
}

TEST(Isolation, DoubleFaults) {
  const auto m = example();
  // c3 + c6 = 01111: no single column; the only pair is {c3, c6} (r2 is only in c3, and the
  // remainder 00101 only in c6 among the subsets).
  const auto d = ol::isolateFaults(m, bits("01111"));
  EXPECT_TRUE(d.consistent);
  EXPECT_FALSE(d.single_fault);
  ASSERT_TRUE(d.isolated());
  EXPECT_EQ(d.names(m)[0], "c3+c6");

  // c3 + m6 = 01011 is also explained by c3 + m7: a group of two double faults.
  const auto d2 = ol::isolateFaults(m, bits("01011"));
  EXPECT_EQ(d2.names(m), (std::vector<std::string>{"c3+m6", "c3+m7"}));
  EXPECT_FALSE(d2.isolated());

  // A group fault plus an isolable one: d1 + m6 = 11001.
  const auto d3 = ol::isolateFaults(m, bits("11001"));
  EXPECT_EQ(d3.names(m), (std::vector<std::string>{"c1+m6", "m1+m6", "m2+m6"}));

  // m4 + m6 gives the column of m7: the single-fault explanation wins (minimal cardinality).
  const auto d4 = ol::isolateFaults(m, bits("00011"));
  EXPECT_EQ(d4.names(m), (std::vector<std::string>{"m7"}));

  // All five residuals: the minimal explanations are pairs (e.g. d1 + c6 = 11101 is not
  // enough, 11000 | 00111 has no single column), found at cardinality <= 3.
  const auto d5 = ol::isolateFaults(m, bits("11111"));
  EXPECT_TRUE(d5.consistent);
  for (const auto& c : d5.candidates) EXPECT_EQ(c.size(), d5.candidates[0].size());
  // Limited to single faults, no explanation.
  const auto d6 = ol::isolateFaults(m, bits("01111"), 1);
  EXPECT_TRUE(d6.detected);
  EXPECT_FALSE(d6.consistent);
}

TEST(Isolation, Inconsistencies) {
  auto m = example();
  EXPECT_THROW(ol::isolateFaults(m, bits("0100")), std::invalid_argument);
  m.incidence[2].pop_back();
  EXPECT_THROW(ol::isolateFaults(m, bits("01000")), std::invalid_argument);
  try {
    m.validate();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("r3"), std::string::npos);
  }
  ol::FaultSignatureMatrix z;
  z.residuals = {"r1"};
  z.faults = {"a", "b"};
  z.incidence = {{true, false}};
  EXPECT_EQ(ol::isolabilityGroups(z).undetectable, (std::vector<std::size_t>{1}));
  // r1 alarm: only "a" — but a pattern no fault set can produce is reported inconsistent.
  z.residuals = {"r1", "r2"};
  z.incidence = {{true, false}, {false, false}};
  EXPECT_FALSE(ol::isolateFaults(z, bits("01")).consistent);
}
