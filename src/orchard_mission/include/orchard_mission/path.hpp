// Shared types of the mission package: planar poses, the tractor/implement description and
// the path representation (poses + signed curvature + arc length s) that the planner
// produces, the tracker follows and the supervisor measures progress on. ROS-free.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

namespace orchard_mission {

using Point2 = Eigen::Vector2d;

/// Pose of base_link (rear axle centre) in the map frame; yaw CCW from east (REP-103).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
  Point2 p() const { return Point2(x, y); }
};

/// Tractor and implement (mission file `tractor:`; defaults match orchard_sim's tractor).
struct TractorSpec {
  double wheelbase = 1.9;           ///< m, rear axle to front axle
  double min_turning_radius = 4.5;  ///< m, at the rear axle centre
  double length = 3.6;              ///< m, footprint (with the implement) along x
  double width = 1.8;               ///< m, footprint across
  double rear_overhang = 0.8;       ///< m, footprint behind the rear axle
  bool trailer = false;             ///< trailer hitched: no reversing
  double treatment_speed = 1.5;     ///< m/s while treating (spraying) in a row
  double max_speed = 3.0;           ///< m/s, never exceeded
  /// atan(wheelbase / min_turning_radius): the steering angle at the minimum radius.
  double maxSteeringAngle() const;
};

/// Oriented-rectangle footprint of the tractor relative to base_link.
struct Footprint {
  double front = 2.8;  ///< m ahead of base_link
  double rear = 0.8;   ///< m behind base_link
  double half_width = 0.9;
  static Footprint of(const TractorSpec& t);
  /// Corners in the map frame, counter-clockwise (front-left first).
  std::vector<Point2> corners(const Pose2& pose) const;
};

struct PathPoint {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;        ///< heading of the vehicle (not of travel when reversing)
  double curvature = 0.0;  ///< signed 1/m of the travelled curve, + = left (in travel direction)
  double s = 0.0;          ///< arc length from the path start, m (monotonic)
  bool reverse = false;    ///< driven backwards here
  Pose2 pose() const { return {x, y, yaw}; }
};

/// A path sampled densely (spacing <= PathBuilder step) along analytic pieces.
struct Path {
  std::vector<PathPoint> points;
  bool empty() const { return points.empty(); }
  double length() const { return points.empty() ? 0.0 : points.back().s; }
  /// Index of the last point with s <= `s` (clamped).
  std::size_t indexAt(double s) const;
  /// Interpolated pose at arc length s (clamped to the path).
  PathPoint at(double s) const;
  /// Largest |curvature| of any point.
  double maxCurvature() const;
  bool hasReverse() const;
  /// Appends `other` (its s shifted); a duplicate first point is dropped.
  void append(const Path& other);
};

/// Builds paths from straights and arcs, sampling every `step` m of arc length.
class PathBuilder {
 public:
  explicit PathBuilder(const Pose2& start, double step = 0.1);
  /// Straight (curvature 0) or arc of signed curvature; negative length is not allowed,
  /// `reverse` drives it backwards (the vehicle heading stays opposite to travel).
  PathBuilder& piece(double length, double curvature, bool reverse = false);
  /// Current end pose.
  const Pose2& pose() const { return pose_; }
  const Path& path() const { return path_; }
  Path take() { return std::move(path_); }

 private:
  Pose2 pose_;
  double step_;
  Path path_;
};

}  // namespace orchard_mission
