// Pure pursuit: convergence to a straight line and onto a circle at 1.5 m/s on a kinematic
// bicycle with the tractor's steering-rate limit; reversing; speed limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "orchard_mission/tracker.hpp"

namespace om = orchard_mission;

namespace {

// Kinematic bicycle on the rear axle (orchard_sim's tractor without slip): the steering angle
// follows the command at <= 0.6 rad/s (TractorParams::max_steering_rate), the speed is the
// commanded one. Commands at 10 Hz (0.15 m of travel at 1.5 m/s, within the 0.5-1 m a
// command covers), integration at 100 Hz.
struct Result {
  double max_abs_lateral_after = 0.0;
  double final_s = 0.0;
  bool finished = false;
  double min_speed = 1e9, max_speed = -1e9;
};

// Lateral error recorded for settle_s < s < path length - lookahead (near the end the target
// is on the extended tangent, on purpose).
Result drive(om::PathTracker& tracker, om::Pose2 pose, double speed_limit, double settle_s,
             double t_end, const om::TractorSpec& spec, double lateral_slip_per_rad = 0.0) {
  const double s_end = tracker.path().length() - om::TrackerParams{}.lookahead_min;
  Result r;
  double steer = 0.0, v = 0.0;
  om::TrackerOutput cmd;
  const double dt = 0.01;
  for (int k = 0; k * dt < t_end; ++k) {
    if (k % 10 == 0) {
      cmd = tracker.update(pose, v, speed_limit);
      if (cmd.finished) {
        r.finished = true;
        break;
      }
      if (cmd.s > settle_s && cmd.s < s_end) {
        r.max_abs_lateral_after = std::max(r.max_abs_lateral_after, std::abs(cmd.lateral_error));
      }
      r.min_speed = std::min(r.min_speed, cmd.speed);
      r.max_speed = std::max(r.max_speed, cmd.speed);
    }
    const double ds = std::clamp(cmd.steering_angle - steer, -0.6 * dt, 0.6 * dt);
    steer += ds;
    v = cmd.speed;
    // Exact arc over the step (Euler would drift outwards on a circle by itself).
    // orchard_sim's slip model: yaw rate times (1 - lateral_slip_per_rad * |steering|).
    const double kap =
        std::tan(steer) / spec.wheelbase * (1.0 - lateral_slip_per_rad * std::abs(steer));
    const double dist = v * dt;
    if (std::abs(kap) < 1e-12) {
      pose.x += dist * std::cos(pose.yaw);
      pose.y += dist * std::sin(pose.yaw);
    } else {
      pose.x += (std::sin(pose.yaw + kap * dist) - std::sin(pose.yaw)) / kap;
      pose.y += (std::cos(pose.yaw) - std::cos(pose.yaw + kap * dist)) / kap;
      pose.yaw += kap * dist;
    }
  }
  r.final_s = tracker.progress();
  return r;
}

}  // namespace

TEST(Tracker, ConvergesToAStraightLine) {
  om::TractorSpec spec;
  om::PathTracker tracker(spec);
  om::PathBuilder b({0.0, 0.0, 0.0}, 0.1);
  b.piece(100.0, 0.0);
  tracker.setPath(b.take());
  // Start 1 m left of the line, 11 deg off.
  const auto r = drive(tracker, {0.0, 1.0, 0.2}, 1.5, 30.0, 200.0, spec);
  std::printf("[ figures  ] straight: max |lateral| after 30 m: %.4f m\n", r.max_abs_lateral_after);
  // 5 cm (brief): the rows leave ~1 m to the canopies; sprayer nozzles are set for +-5 cm.
  EXPECT_LT(r.max_abs_lateral_after, 0.05);
  EXPECT_TRUE(r.finished);
  EXPECT_LE(r.max_speed, 1.5 + 1e-12);
}

TEST(Tracker, ConvergesOntoACircle) {
  om::TractorSpec spec;  // R_min 4.5 m
  om::PathTracker tracker(spec);
  const double radius = 8.0;
  om::PathBuilder b({0.0, 0.0, 0.0}, 0.1);
  b.piece(2.0 * 2.0 * M_PI * radius, 1.0 / radius);  // two laps
  tracker.setPath(b.take());
  // Start 0.5 m outside the circle.
  const auto r = drive(tracker, {0.0, -0.5, 0.0}, 1.5, 60.0, 200.0, spec);
  std::printf("[ figures  ] circle R = 8 m: max |lateral| after 60 m: %.4f m\n",
              r.max_abs_lateral_after);
  EXPECT_LT(r.max_abs_lateral_after, 0.05);
  EXPECT_TRUE(r.finished);
  // With the simulator's lateral slip (0.10 per rad of steering: the tractor turns 2.4 % less
  // than the kinematic model on this circle) pure pursuit has no integral action: a steady
  // offset remains, still below 5 cm at 1.5 m/s.
  om::PathTracker slipping(spec);
  slipping.setPath(tracker.path());
  const auto rs = drive(slipping, {0.0, -0.5, 0.0}, 1.5, 60.0, 200.0, spec, 0.10);
  std::printf("[ figures  ] circle R = 8 m with lateral slip: max |lateral| after 60 m: %.4f m\n",
              rs.max_abs_lateral_after);
  EXPECT_LT(rs.max_abs_lateral_after, 0.05);
}

TEST(Tracker, ReversingAndTrailer) {
  om::TractorSpec spec;
  om::PathBuilder b({0.0, 0.0, 0.0}, 0.1);
  b.piece(25.0, 0.0, true);  // backwards along -x, heading east
  const om::Path path = b.take();
  {
    om::PathTracker tracker(spec);
    tracker.setPath(path);
    const auto r = drive(tracker, {0.0, 0.3, 0.0}, 1.0, 12.0, 100.0, spec);
    std::printf("[ figures  ] reversing: max |lateral| after 12 m: %.4f m\n",
                r.max_abs_lateral_after);
    EXPECT_LT(r.max_speed, 0.0);  // every command backwards
    EXPECT_LT(r.max_abs_lateral_after, 0.05);
    EXPECT_TRUE(r.finished);
  }
  {
    spec.trailer = true;  // never reverse with a trailer
    om::PathTracker tracker(spec);
    tracker.setPath(path);
    const auto cmd = tracker.update({0.0, 0.0, 0.0}, 0.0, 1.0);
    EXPECT_EQ(cmd.speed, 0.0);
  }
}

TEST(Tracker, ThreePointTurnSwitchesDirectionAtEachCusp) {
  // Forward arc, cusp, reverse arc, cusp, forward: the forward and reverse stretches lie side
  // by side at the cusps, so the nearest point must not decide the direction (it did: the
  // tractor crept on forward past a cusp for ever). Started 0.3 m off the path.
  om::TractorSpec spec;
  om::PathBuilder b({0.0, 0.0, 0.0}, 0.1);
  b.piece(6.0, 0.0);
  b.piece(5.0, 0.2, true);  // back over the forward stretch, curving
  b.piece(12.0, -0.1);
  const om::Path path = b.take();
  ASSERT_TRUE(path.hasReverse());
  om::PathTracker tracker(spec);
  tracker.setPath(path);
  const auto r = drive(tracker, {0.0, 0.3, 0.0}, 1.0, 4.0, 120.0, spec);
  std::printf("[ figures  ] three-point turn: finished %d, max |lateral| %.3f m\n", r.finished,
              r.max_abs_lateral_after);
  EXPECT_TRUE(r.finished);
  EXPECT_LT(r.min_speed, 0.0) << "never reversed";
  EXPECT_GT(r.max_speed, 0.0);
  // Off the path while the steering (0.6 rad/s) swings to the reverse arc's 0.36 rad after
  // each cusp: bounded by a third of the planner's 1.5 m plan margin to the geofence.
  EXPECT_LT(r.max_abs_lateral_after, 0.5);
}

TEST(Tracker, SpeedLimitsAndStopAtTheEnd) {
  om::TractorSpec spec;
  om::TrackerParams p;
  om::PathTracker tracker(spec, p);
  om::PathBuilder b({0.0, 0.0, 0.0}, 0.1);
  b.piece(20.0, 0.0);
  tracker.setPath(b.take());
  // Limit above the tractor's max speed: the tractor's max speed.
  EXPECT_DOUBLE_EQ(tracker.update({0.0, 0.0, 0.0}, 0.0, 10.0).speed, spec.max_speed);
  // Zero limit (halt): zero.
  EXPECT_EQ(tracker.update({0.0, 0.0, 0.0}, 0.0, 0.0).speed, 0.0);
  // Progress only advances within the search window: drive the progress along.
  for (double x = 0.0; x <= 19.0; x += 1.0) tracker.update({x, 0.0, 0.0}, 1.0, 3.0);
  // 1 m before the end: at most sqrt(2 a d) = 1 m/s.
  const auto c = tracker.update({19.0, 0.0, 0.0}, 1.0, 3.0);
  EXPECT_LE(c.speed, std::sqrt(2.0 * p.max_decel * 1.0) + 1e-9);
  EXPECT_GT(c.speed, 0.0);
  // Steering within the limit for a large error.
  const auto big = tracker.update({19.0, 3.0, 1.5}, 1.0, 3.0);
  EXPECT_LE(std::abs(big.steering_angle), spec.maxSteeringAngle() + 1e-12);
  EXPECT_TRUE(tracker.update({20.0, 0.0, 0.0}, 0.0, 1.0).finished);
  // A pose far ahead on the path cannot capture the progress (search window).
  om::PathTracker fresh(spec, p);
  om::PathBuilder b2({0.0, 0.0, 0.0}, 0.1);
  b2.piece(20.0, 0.0);
  fresh.setPath(b2.take());
  EXPECT_LE(fresh.update({15.0, 0.0, 0.0}, 1.0, 3.0).s, p.search_window + 0.1);  // + 1 sample
}
