// Quantiser design: Bayes boundaries on known densities, KDE design from samples, merging,
// motion and output alphabets.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "orchard_semantic/quantiser.hpp"

namespace orchard_semantic {
namespace {

double logNormal(double x, double mu, double sigma) {
  const double u = (x - mu) / sigma;
  return -0.5 * u * u - std::log(sigma * std::sqrt(2.0 * M_PI));
}

TEST(BayesBoundaries, EqualVariancesEqualPriorsGiveTheMidpoint) {
  // N(0, 1) and N(3, 1), priors 1/2: the Bayes boundary is 1.5.
  const double lp = std::log(0.5);
  std::vector<std::function<double(double)>> g{[&](double x) { return lp + logNormal(x, 0, 1); },
                                               [&](double x) { return lp + logNormal(x, 3, 1); }};
  const double lo = -10, hi = 13;
  const int grid = 101;  // coarse on purpose: the bisection must refine
  std::vector<int> region;
  const auto b = bayesBoundaries(g, lo, hi, grid, &region);
  ASSERT_EQ(b.size(), 1u);
  // Grid resolution 0.23; the refinement bisects to 1e-9 (hi - lo).
  EXPECT_NEAR(b[0], 1.5, (hi - lo) / (grid - 1));
  EXPECT_NEAR(b[0], 1.5, 1e-7);
  EXPECT_EQ(region, (std::vector<int>{0, 1}));
}

TEST(BayesBoundaries, UnequalPriorsShiftTheBoundaryAnalytically) {
  // x* = (mu1 + mu2) / 2 + sigma^2 ln(pi1 / pi2) / (mu2 - mu1) = 1.5 + ln 3 / 3.
  std::vector<std::function<double(double)>> g{
      [](double x) { return std::log(0.75) + logNormal(x, 0, 1); },
      [](double x) { return std::log(0.25) + logNormal(x, 3, 1); }};
  const auto b = bayesBoundaries(g, -10, 13, 2001);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NEAR(b[0], 1.5 + std::log(3.0) / 3.0, 1e-7);
}

TEST(BayesBoundaries, UnequalVariancesGiveBothAnalyticRoots) {
  // N(0, 1) vs N(2, 2^2), equal priors: -x^2/2 = -(x-2)^2/8 - ln 2
  // <=> 3 x^2 + 4 x - 4 - 8 ln 2 = 0; the wider class wins on both tails.
  std::vector<std::function<double(double)>> g{[](double x) { return logNormal(x, 0, 1); },
                                               [](double x) { return logNormal(x, 2, 2); }};
  std::vector<int> region;
  const auto b = bayesBoundaries(g, -12, 14, 2001, &region);
  const double disc = std::sqrt(16.0 + 12.0 * (4.0 + 8.0 * std::log(2.0)));
  ASSERT_EQ(b.size(), 2u);
  EXPECT_NEAR(b[0], (-4.0 - disc) / 6.0, 1e-7);
  EXPECT_NEAR(b[1], (-4.0 + disc) / 6.0, 1e-7);
  EXPECT_EQ(region, (std::vector<int>{1, 0, 1}));
}

TEST(Kde, SilvermanBandwidthAndDensityOfANormalSample) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> x(10000);
  for (auto& v : x) v = n(rng);
  // h = 0.9 min(sigma, IQR/1.34) n^-1/5 = 0.1427 for sigma = 1; the sample sigma and IQR
  // have relative standard errors ~1 %, so 3 %.
  const double h = silvermanBandwidth(x);
  EXPECT_NEAR(h, 0.9 * std::pow(10000.0, -0.2), 0.03 * 0.1427);
  const Kde kde(x, 0.0, 1.0);
  EXPECT_DOUBLE_EQ(kde.bandwidth(), h);
  // E f_h(0) = N(0; 0, 1 + h^2) (1 % below the pdf); the estimate's relative sd is
  // sqrt(R(K) / (n h f)) = 4 %: tolerance 12 %.
  EXPECT_NEAR(kde.density(0.0), 1.0 / std::sqrt(2 * M_PI), 0.12 / std::sqrt(2 * M_PI));
  // Integrates to 1 (trapezoid on a fine grid).
  double integral = 0.0;
  for (double t = -8; t < 8; t += 0.01) integral += 0.01 * kde.density(t + 0.005);
  EXPECT_NEAR(integral, 1.0, 1e-3);
  // Far tails stay finite in the log domain (no underflow to -inf).
  EXPECT_TRUE(std::isfinite(kde.logDensity(1e3)));
  EXPECT_LT(kde.logDensity(50.0), kde.logDensity(10.0));
  EXPECT_THROW(Kde(std::vector<double>{}, 0.0, 1.0), std::invalid_argument);
}

TEST(QuantiserDesign, KdeDesignFindsTheBayesBoundaryFromSamples) {
  std::mt19937 rng(3);
  std::normal_distribution<double> a(0.0, 1.0), b(3.0, 1.0);
  std::vector<std::vector<double>> s(2);
  for (int i = 0; i < 2000; ++i) {
    s[0].push_back(a(rng));
    s[1].push_back(b(rng));
  }
  QuantiserDesign d;
  const Quantiser q = Quantiser::design(s, QuantiserOptions{}, &d);
  ASSERT_EQ(q.levels(), 2);
  // KDE error at the midpoint: relative sd of each density ~7 % (n = 2000, h = 0.21, f = 0.13),
  // slope of the log ratio 3 per unit: boundary sd ~0.035; 0.15 is > 4 sd.
  EXPECT_NEAR(q.boundaries()[0], 1.5, 0.15);
  // Resubstitution error ~ Phi(-1.5) = 0.0668 (binomial sd 0.004 on 4000 samples, plus the
  // boundary error).
  EXPECT_NEAR(d.training_error, 0.0668, 0.015);
  ASSERT_EQ(d.levels.size(), 2u);
  EXPECT_EQ(d.levels[0].best_class, 0);
  EXPECT_EQ(d.levels[1].best_class, 1);
  EXPECT_DOUBLE_EQ(d.levels[0].total() + d.levels[1].total(), 4000.0);
}

TEST(QuantiserDesign, UnequalVariancesFromSamplesFindTheInnerRoot) {
  std::mt19937 rng(11);
  std::normal_distribution<double> a(0.0, 1.0), b(2.0, 2.0);
  std::vector<std::vector<double>> s(2);
  for (int i = 0; i < 3000; ++i) {
    s[0].push_back(a(rng));
    s[1].push_back(b(rng));
  }
  QuantiserOptions no_merge;
  no_merge.min_level_fraction = 0.0;
  no_merge.min_level_samples = 0;
  QuantiserDesign d;
  const Quantiser q = Quantiser::design(s, no_merge, &d);
  const double disc = std::sqrt(16.0 + 12.0 * (4.0 + 8.0 * std::log(2.0)));
  const double inner = (-4.0 + disc) / 6.0, outer = (-4.0 - disc) / 6.0;  // 1.39, -2.73
  ASSERT_EQ(q.levels(), 3);
  // The inner root has a log-ratio slope ~1.7 and densities ~0.1-0.15 there (relative sd ~7 %):
  // sd ~0.06, tolerance 0.25. The outer root sits where class 0 has few samples (Phi(-2.7) =
  // 0.35 %, ~10 samples): its KDE tail is poor, tolerance 0.8.
  EXPECT_NEAR(q.boundaries()[1], inner, 0.25);
  EXPECT_NEAR(q.boundaries()[0], outer, 0.8);
  // With the default minimum (1 % of the samples) the left tail level (~0.6 % of them:
  // P(N(2, 4) < -2.73) / 2 + P(N(0, 1) < -2.73) / 2) is merged away.
  const double tail = d.levels[0].total() / 6000.0;
  EXPECT_LT(tail, 0.01);
  const Quantiser merged = Quantiser::design(s, QuantiserOptions{});
  ASSERT_EQ(merged.levels(), 2);
  EXPECT_NEAR(merged.boundaries()[0], inner, 0.25);
}

TEST(QuantiserDesign, ConstantClassAndEmptyClassesDoNotBreakTheDesign) {
  std::vector<std::vector<double>> s(5);
  s[1] = std::vector<double>(100, 0.0);  // e.g. y_o = 0 in the open field
  std::mt19937 rng(5);
  std::normal_distribution<double> n(10.0, 2.0);
  for (int i = 0; i < 100; ++i) s[3].push_back(n(rng));
  s[3].push_back(std::nan(""));  // NaNs are ignored
  QuantiserDesign d;
  const Quantiser q = Quantiser::design(s, QuantiserOptions{}, &d);
  ASSERT_EQ(q.levels(), 2);
  EXPECT_GT(q.boundaries()[0], 0.0);
  EXPECT_LT(q.boundaries()[0], 10.0);
  EXPECT_EQ(q.quantise(0.0), 0);
  EXPECT_EQ(q.quantise(10.0), 1);
  EXPECT_DOUBLE_EQ(d.training_error, 0.0);
  EXPECT_THROW(Quantiser::design(std::vector<std::vector<double>>(3), QuantiserOptions{}),
               std::invalid_argument);
}

TEST(QuantiserDesign, LevelCapHoldsForManyOverlappingClasses) {
  std::mt19937 rng(9);
  std::vector<std::vector<double>> s(5);
  for (int c = 0; c < 5; ++c) {
    std::normal_distribution<double> n(1.0 * c, 0.3);
    for (int i = 0; i < 400; ++i) s[static_cast<std::size_t>(c)].push_back(n(rng));
  }
  QuantiserOptions o;
  o.max_levels = 3;
  QuantiserDesign d;
  const Quantiser q = Quantiser::design(s, o, &d);
  EXPECT_EQ(d.bayes_boundaries.size(), 4u);  // five well-ordered classes: four changes
  EXPECT_EQ(q.levels(), 3);
  for (std::size_t i = 0; i + 1 < d.levels.size(); ++i) {
    EXPECT_NE(d.levels[i].best_class, d.levels[i + 1].best_class);
  }
}

QuantiserLevel level(double lo, double hi, std::vector<double> mass) {
  QuantiserLevel l;
  l.lower = lo;
  l.upper = hi;
  l.mass = std::move(mass);
  return l;
}

TEST(MergeLevels, SmallLevelGoesToTheCheaperNeighbourThenSameClassLevelsMerge) {
  const double inf = std::numeric_limits<double>::infinity();
  // Level 1 holds 3 samples (< 5): merging it left costs 3 (class 1 lost in [10,3]), merging
  // it right costs 1 ([1,3] + [8,0] -> [9,3]: error 3 - 2 = 1).
  std::vector<QuantiserLevel> lv{level(-inf, 0, {10, 0}), level(0, 1, {1, 2}),
                                 level(1, inf, {8, 0})};
  auto m = mergeLevels(lv, 5.0, 10);
  // After the small-level merge, both remaining levels are class 0: merged into one.
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].best_class, 0);
  EXPECT_DOUBLE_EQ(m[0].total(), 21.0);
  // Without the minimum mass nothing is merged (three different classes 0, 1, 0).
  m = mergeLevels(lv, 0.0, 10);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[1].best_class, 1);
}

TEST(MergeLevels, CapMergesTheCheapestAdjacentPairs) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<QuantiserLevel> lv{level(-inf, 0, {50, 0}), level(0, 1, {0, 40}),
                                 level(1, 2, {30, 5}), level(2, inf, {2, 20})};
  // Costs: (0,1) 40, (1,2) 25, (2,3) 18 -> merge (2,3) = [32,25]; then (0,1) 40, (1,2) 7 ->
  // merge (1,2) = [32,65].
  const auto m = mergeLevels(lv, 0.0, 2);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].mass, (std::vector<double>{50, 0}));
  EXPECT_EQ(m[1].mass, (std::vector<double>{32, 65}));
  EXPECT_EQ(m[1].lower, 0.0);
  EXPECT_EQ(m[1].upper, inf);
  EXPECT_EQ(m[1].best_class, 1);
  // Classes 0, 1, 0 capped at 2: the cheaper merge (1 into its right neighbour, cost 2) leaves
  // two class-0 levels, which are then merged too.
  const auto one =
      mergeLevels({level(-inf, 0, {50, 0}), level(0, 1, {1, 3}), level(1, inf, {40, 0})}, 0.0, 2);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].mass, (std::vector<double>{91, 3}));
  EXPECT_THROW(mergeLevels(lv, 0.0, 0), std::invalid_argument);
  std::vector<QuantiserLevel> gap{level(-inf, 0, {1, 0}), level(1, inf, {0, 1})};
  EXPECT_THROW(mergeLevels(gap, 0.0, 2), std::invalid_argument);
}

TEST(Quantiser, LevelsAndValidation) {
  const Quantiser q({0.0, 1.0});
  EXPECT_EQ(q.levels(), 3);
  EXPECT_EQ(q.quantise(-1.0), 0);
  EXPECT_EQ(q.quantise(0.0), 1);  // a boundary belongs to the upper level
  EXPECT_EQ(q.quantise(0.5), 1);
  EXPECT_EQ(q.quantise(1.0), 2);
  EXPECT_EQ(q.quantise(std::nan("")), -1);
  EXPECT_EQ(Quantiser().levels(), 1);
  EXPECT_THROW(Quantiser({1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(Quantiser({0.0, std::numeric_limits<double>::infinity()}), std::invalid_argument);
}

TEST(MotionQuantiser, SpeedAndYawRateLevels) {
  const MotionQuantiser m;  // |speed| 0.2 m/s, |yaw rate| 0.15 rad/s
  EXPECT_EQ(m.inputs(), 4);
  EXPECT_EQ(m.quantise(0.0, 0.0), 0);
  EXPECT_EQ(m.quantise(1.5, 0.0), 1);
  EXPECT_EQ(m.quantise(-1.5, 0.0), 1);  // reversing counts as moving
  EXPECT_EQ(m.quantise(0.1, -0.3), 2);
  EXPECT_EQ(m.quantise(1.5, 0.3), 3);
  EXPECT_EQ(m.quantise(std::nan(""), std::nan("")), 0);
}

TEST(OutputAlphabet, MixedRadixRoundTrip) {
  const OutputAlphabet a({3, 2, 4});
  EXPECT_EQ(a.size(), 24);
  EXPECT_EQ(a.combine({2, 1, 3}), 2 + 3 * (1 + 2 * 3));
  for (int w = 0; w < a.size(); ++w) EXPECT_EQ(a.combine(a.split(w)), w);
  EXPECT_EQ(a.combine({1, -1, 0}), -1);
  EXPECT_THROW(a.combine({3, 0, 0}), std::invalid_argument);
  EXPECT_THROW(a.combine({0, 0}), std::invalid_argument);
  EXPECT_THROW(a.split(24), std::invalid_argument);
  EXPECT_THROW(OutputAlphabet({256, 256, 2}), std::invalid_argument);
  EXPECT_THROW(OutputAlphabet({2, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace orchard_semantic
