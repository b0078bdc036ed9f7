#include <gtest/gtest.h>

#include <cmath>

#include "orchard_common/geometry.hpp"

using namespace orchard_common;

TEST(Geometry, WrapAngle) {
  EXPECT_NEAR(wrapAngle(3.0 * M_PI / 2.0), -M_PI / 2.0, 1e-12);
  EXPECT_NEAR(wrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(0.25), 0.25, 1e-12);
}

TEST(Geometry, ContainsEitherOrientationAndBoundary) {
  const Polygon2 ccw{{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  const Polygon2 cw{{0, 0}, {0, 2}, {2, 2}, {2, 0}};
  for (const auto& poly : {ccw, cw}) {
    EXPECT_TRUE(contains(poly, {1, 1}));
    EXPECT_TRUE(contains(poly, {2, 1}));  // boundary
    EXPECT_FALSE(contains(poly, {2.01, 1}));
  }
  EXPECT_NEAR(signedArea(ccw), 4.0, 1e-12);
  EXPECT_NEAR(signedArea(cw), -4.0, 1e-12);
}

TEST(Geometry, ConcavePolygon) {
  // U shape: the notch (1..2, 1..3) is outside.
  const Polygon2 u{{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
  EXPECT_TRUE(contains(u, {0.5, 2.5}));
  EXPECT_FALSE(contains(u, {1.5, 2.0}));
  EXPECT_TRUE(polygonProblem(u).empty());
  const auto tris = triangulate(u);
  ASSERT_EQ(tris.size(), u.size() - 2);
  double area = 0.0;
  for (const auto& t : tris) area += std::abs(signedArea({u[t[0]], u[t[1]], u[t[2]]}));
  EXPECT_NEAR(area, std::abs(signedArea(u)), 1e-9);
}

TEST(Geometry, DistanceToPolygonIsZeroInsideAndEuclideanOutside) {
  const Polygon2 u{{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
  EXPECT_EQ(distanceToPolygon(u, {0.5, 2.5}), 0.0);
  EXPECT_EQ(distanceToPolygon(u, {3.0, 1.5}), 0.0);           // boundary
  EXPECT_NEAR(distanceToPolygon(u, {1.5, 2.0}), 0.5, 1e-12);  // in the notch
  EXPECT_NEAR(distanceToPolygon(u, {6.0, 7.0}), 5.0, 1e-12);  // beyond the corner (3, 3)
  EXPECT_NEAR(distanceToPolygon(u, {-2.0, 1.0}), 2.0, 1e-12);
}

TEST(Geometry, SelfIntersectionIsReported) {
  const Polygon2 bowtie{{0, 0}, {2, 2}, {2, 0}, {0, 2}};
  EXPECT_FALSE(polygonProblem(bowtie).empty());
  EXPECT_FALSE(polygonProblem({{0, 0}, {1, 1}}).empty());
}

TEST(Geometry, DistanceToSegment) {
  EXPECT_NEAR(distanceToSegment({1, 1}, {0, 0}, {2, 0}), 1.0, 1e-12);
  EXPECT_NEAR(distanceToSegment({3, 0}, {0, 0}, {2, 0}), 1.0, 1e-12);
  EXPECT_NEAR(distanceToSegment({-3, 4}, {0, 0}, {0, 0}), 5.0, 1e-12);
}
