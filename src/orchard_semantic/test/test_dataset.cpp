// DatasetBuilder: samples made as the semantic nodelet makes its frames; CSV round trip;
// scores and change-detection delays of evaluate_semantic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include "orchard_semantic/dataset.hpp"

using namespace orchard_semantic;

namespace {
// A flat ground patch 2..6 m ahead, 4 m wide, 0.1 m spacing: 41 x 41 points, y_gp > 0.
std::vector<Eigen::Vector3f> groundCloud() {
  std::vector<Eigen::Vector3f> c;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) c.emplace_back(2.0f + 0.1f * i, -2.0f + 0.1f * j, 0.0f);
  return c;
}

// A wall 3 m to the left of the laser along x: returns on the left half of the fan.
PlanarScan wallScan() {
  PlanarScan s;
  s.ranges.resize(361);
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    const double a = s.angle_min + static_cast<double>(i) * s.angle_increment;
    const double r = a > 0.05 ? 3.0 / std::sin(a) : std::numeric_limits<double>::infinity();
    s.ranges[i] = r < s.range_max ? static_cast<float>(r) : std::numeric_limits<float>::infinity();
  }
  return s;
}

std::string tmpPath(const std::string& name) {
  return ::testing::TempDir() + "/orchard_dataset_" + name;
}
}  // namespace

TEST(DatasetBuilder, UsesTheLatestCloudOnlyWhileFresh) {
  DatasetBuilder b;
  const PlanarScan scan = wallScan();
  b.addPose(0.0, {0.0, 0.0, 0.0}, 1.5, 0.0);
  b.addCloud(0.0, groundCloud());
  // 0.25 s after the cloud: fresh (nodelet's cloud_max_age 0.3 s).
  const auto a = b.addScan(0.25, scan);
  ASSERT_TRUE(a.has_value());
  // bit-identical: same inputs, same code (and a wall memory of its own, as the builder has)
  orchard_semantic::WallMemory memory(b.options().indicators);
  const IndicatorFrame direct = computeIndicators(scan, groundCloud(), {0.0, 0.0, 0.0},
                                                  b.options().indicators, &memory, 0.25);
  EXPECT_EQ(a->features, direct.values());
  EXPECT_GT(a->features[0], 100.0);  // y_gp: 4 x 4 m at 0.25 m cells = 256 cells
  // 0.35 s after it: stale, the frame is computed without a cloud (y_gp = 0).
  b.addPose(0.3, {0.0, 0.0, 0.0}, 1.5, 0.0);
  const auto c = b.addScan(0.35, scan);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->features[0], 0.0);
  EXPECT_EQ(
      c->features,
      computeIndicators(scan, {}, {0.0, 0.0, 0.0}, b.options().indicators, &memory, 0.35).values());
  EXPECT_EQ(b.stats().without_cloud, 1u);
  EXPECT_EQ(b.samples().samples.size(), 2u);
  EXPECT_EQ(b.samples().features, IndicatorFrame::names());
}

TEST(DatasetBuilder, SkipsScansWithoutOrWithAStalePoseAndLabelsWithTheLatest) {
  DatasetBuilder b;
  const PlanarScan scan = wallScan();
  EXPECT_FALSE(b.addScan(0.0, scan).has_value());  // no pose yet
  b.addPose(0.02, {1.0, 2.0, 0.5}, 1.2, -0.1);
  auto s = b.addScan(0.03, scan);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->label, 0);  // no label yet
  EXPECT_DOUBLE_EQ(s->speed, 1.2);
  EXPECT_DOUBLE_EQ(s->yaw_rate, -0.1);
  b.addLabel(0.04, 3);
  b.addLabel(0.06, 2);
  s = b.addScan(0.06, scan);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->label, 2);
  // Pose 0.51 s old: the nodelet skips the scan (pose_max_age 0.5 s).
  EXPECT_FALSE(b.addScan(0.53, scan).has_value());
  EXPECT_EQ(b.stats().skipped_no_pose, 1u);
  EXPECT_EQ(b.stats().skipped_stale_pose, 1u);
  EXPECT_EQ(b.stats().unlabelled, 1u);
  EXPECT_THROW(b.addLabel(1.0, 6), std::invalid_argument);
  DatasetOptions bad;
  bad.cloud_max_age = 0.0;
  EXPECT_THROW(DatasetBuilder{bad}, std::invalid_argument);
}

TEST(DatasetCsv, RoundTripsThroughTheTrainerReader) {
  DatasetBuilder b;
  b.addPose(0.0, {0.0, 0.0, 0.0}, 1.5, 0.01);
  b.addCloud(0.0, groundCloud());
  b.addLabel(0.0, 3);
  for (int k = 0; k < 5; ++k) b.addScan(k / 37.5, wallScan());
  const std::string path = tmpPath("roundtrip.csv");
  writeSamplesCsv(b.samples(), path);
  const SampleSet r = readSamplesCsv(path);
  ASSERT_EQ(r.features, IndicatorFrame::names());
  ASSERT_EQ(r.samples.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    const Sample& a = b.samples().samples[k];
    EXPECT_EQ(r.samples[k].label, 3);
    EXPECT_NEAR(r.samples[k].t, a.t, 1e-6);  // written with microseconds
    for (std::size_t i = 0; i < a.features.size(); ++i) {
      // 9 significant digits.
      EXPECT_NEAR(r.samples[k].features[i], a.features[i], 1e-8 * (1.0 + std::abs(a.features[i])));
    }
  }
  // Several files: times of the second start after the first's end, headers must agree.
  const SampleSet two = readSamplesCsvs({path, path}, 100.0);
  ASSERT_EQ(two.samples.size(), 10u);
  EXPECT_NEAR(two.samples[5].t - two.samples[4].t, 100.0, 1e-6);
  const std::string other = tmpPath("other.csv");
  SampleSet sub = selectFeatures(r, {"y_fs", "y_gp"});
  EXPECT_EQ(sub.samples[0].features[1], r.samples[0].features[0]);
  writeSamplesCsv(sub, other);
  try {
    readSamplesCsvs({path, other});
    FAIL() << "different features accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(other), std::string::npos) << e.what();
  }
  EXPECT_THROW(selectFeatures(r, {"y_nope"}), std::invalid_argument);
}

TEST(Scores, AccuracyConfusionAndChangeDelay) {
  // 37.5 Hz: 10 s of state 3, then 10 s of state 2.
  SampleSet set;
  set.features = {"f"};
  const double dt = 1.0 / 37.5;
  std::vector<int> pred;
  for (int k = 0; k < 750; ++k) {
    Sample s;
    s.t = k * dt;
    s.features = {0.0};
    s.label = k < 375 ? 3 : 2;
    set.samples.push_back(s);
    // The prediction flickers to 2 for 5 frames (0.13 s < hold) at 0.2 s after the change,
    // then switches for good at 0.8 s after it.
    const double since = s.t - 375 * dt;
    int p = 3;
    if (since >= 0.2 - 1e-9 && since < 0.2 + 5 * dt - 1e-9) p = 2;
    if (since >= 0.8 - 1e-9) p = 2;
    pred.push_back(p);
  }
  const ClassifierScores sc = scorePredictions(pred, set, 0.5);
  EXPECT_EQ(sc.frames, 750u);
  EXPECT_EQ(sc.changes, 1u);
  ASSERT_EQ(sc.detected, 1u);
  EXPECT_NEAR(sc.delays[0], 0.8, dt / 2);  // the flicker does not count (held < 0.5 s)
  // 0.8 s of state 2 predicted as 3, minus the 5 flicker frames: 30 - 5 = 25 wrong frames.
  EXPECT_EQ(sc.confusion[1][2], 25u);
  EXPECT_EQ(sc.correct, 725u);
  EXPECT_NEAR(sc.recall()[2], 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(sc.recall()[0]));
  // Never switching: a change, not detected.
  const ClassifierScores miss = scorePredictions(std::vector<int>(750, 3), set, 0.5);
  EXPECT_EQ(miss.changes, 1u);
  EXPECT_EQ(miss.detected, 0u);
  EXPECT_TRUE(std::isnan(miss.meanDelay()));
  // A gap longer than max_gap separates sequences: no change counted across it.
  SampleSet gap = set;
  for (std::size_t k = 375; k < gap.samples.size(); ++k) gap.samples[k].t += 5.0;
  EXPECT_EQ(scorePredictions(pred, gap, 0.5).changes, 0u);
  EXPECT_THROW(scorePredictions({1, 2}, set), std::invalid_argument);
}
