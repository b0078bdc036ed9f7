// ROS translation of the simulator's outputs: the same messages, frames and conventions
// the real drivers publish (INTERFACES.md "Topics"). No simulation logic here.
#pragma once

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <orchard_msgs/ActiveFaults.h>
#include <orchard_msgs/GnssStatus.h>
#include <orchard_msgs/SemanticState.h>
#include <orchard_msgs/SteeringAngle.h>
#include <orchard_msgs/WheelTicks.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/PointCloud2.h>

#include <string>
#include <vector>

#include "orchard_sim/simulation.hpp"

namespace orchard_sim {

struct Frames {
  std::string map = "map";
  std::string odom = "odom";
  std::string base = "base_link";
  std::string laser = "laser";
  std::string stereo = "stereo_link";
  std::string gps = "gps_antenna";
  std::string imu = "imu_link";
};

/// A message with the topic it goes to (for publishers and bag writing alike).
struct Outgoing {
  std::vector<sensor_msgs::LaserScan> scans;
  std::vector<sensor_msgs::PointCloud2> clouds;
  std::vector<sensor_msgs::NavSatFix> fixes;
  std::vector<orchard_msgs::GnssStatus> gnss_status;
  std::vector<orchard_msgs::WheelTicks> ticks;
  std::vector<orchard_msgs::SteeringAngle> steering;
  std::vector<sensor_msgs::Imu> imu;
  std::vector<nav_msgs::Odometry> truth;
  std::vector<orchard_msgs::SemanticState> labels;
  std::vector<orchard_msgs::ActiveFaults> faults;
  std::vector<geometry_msgs::TransformStamped> tf;
};

/// `t0` is the ROS time of simulation time 0; `truth_tf` adds map->odom (identity) and
/// odom->base_link (truth) to tf, for runs without the stack's odometry and localiser.
void convert(const SimOutputs& out, const Simulation& sim, const orchard_map::OrchardMap& map,
             const Frames& frames, const ros::Time& t0, bool truth_tf, Outgoing& msgs);

/// The static sensor mounts (base_link -> laser, stereo_link, gps_antenna, imu_link).
std::vector<geometry_msgs::TransformStamped> staticMounts(const SimulationParams& p,
                                                          const Frames& frames,
                                                          const ros::Time& stamp);

}  // namespace orchard_sim
