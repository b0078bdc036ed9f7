#include "ros_conversions.hpp"

#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/LinearMath/Quaternion.h>

#include <cmath>
#include <limits>

namespace orchard_sim {

namespace {

geometry_msgs::Quaternion quaternion(double roll, double pitch, double yaw) {
  tf2::Quaternion q;
  q.setRPY(roll, pitch, yaw);
  geometry_msgs::Quaternion out;
  out.x = q.x();
  out.y = q.y();
  out.z = q.z();
  out.w = q.w();
  return out;
}

geometry_msgs::TransformStamped mountTf(const Mount& m, const std::string& parent,
                                        const std::string& child, const ros::Time& stamp) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = m.xyz.x();
  t.transform.translation.y = m.xyz.y();
  t.transform.translation.z = m.xyz.z();
  t.transform.rotation = quaternion(m.roll, m.pitch, m.yaw);
  return t;
}

std::uint8_t navSatStatus(int quality) {
  switch (quality) {
    case 0:
      return static_cast<std::uint8_t>(sensor_msgs::NavSatStatus::STATUS_NO_FIX);
    case 2:
      return sensor_msgs::NavSatStatus::STATUS_SBAS_FIX;
    case 4:
    case 5:
      return sensor_msgs::NavSatStatus::STATUS_GBAS_FIX;
    default:
      return sensor_msgs::NavSatStatus::STATUS_FIX;
  }
}

}  // namespace

void convert(const SimOutputs& out, const Simulation& sim, const orchard_map::OrchardMap& map,
             const Frames& frames, const ros::Time& t0, bool truth_tf, Outgoing& msgs) {
  auto stamp = [&](double t) { return t0 + ros::Duration(t); };
  if (out.laser) {
    const auto& l = *out.laser;
    sensor_msgs::LaserScan s;
    s.header.stamp = stamp(l.stamp);
    s.header.frame_id = frames.laser;
    s.angle_min = static_cast<float>(l.angle_min);
    s.angle_increment = static_cast<float>(l.angle_increment);
    s.angle_max = static_cast<float>(l.angle_min + l.angle_increment * (l.ranges.size() - 1));
    // The LMS-200 mirror turns at 75 Hz; a beam every resolution degrees of a 360 deg turn.
    s.time_increment = static_cast<float>(l.angle_increment / (2.0 * M_PI) / 75.0);
    s.scan_time = static_cast<float>(l.scan_time);
    s.range_min = 0.05f;
    s.range_max = static_cast<float>(sim.params().laser.max_range);
    s.ranges = l.ranges;
    msgs.scans.push_back(std::move(s));
  }
  if (out.stereo) {
    sensor_msgs::PointCloud2 c;
    c.header.stamp = stamp(out.stereo->stamp);
    c.header.frame_id = frames.stereo;
    sensor_msgs::PointCloud2Modifier mod(c);
    mod.setPointCloud2FieldsByString(1, "xyz");
    mod.resize(out.stereo->points.size());
    sensor_msgs::PointCloud2Iterator<float> x(c, "x"), y(c, "y"), z(c, "z");
    for (const auto& p : out.stereo->points) {
      *x = p.x();
      *y = p.y();
      *z = p.z();
      ++x;
      ++y;
      ++z;
    }
    c.height = 1;
    c.width = static_cast<std::uint32_t>(out.stereo->points.size());
    c.is_dense = true;
    msgs.clouds.push_back(std::move(c));
  }
  if (out.gps) {
    const auto& g = *out.gps;
    sensor_msgs::NavSatFix f;
    f.header.stamp = stamp(g.stamp);
    f.header.frame_id = frames.gps;
    const auto ll = map.datum().mapToWgs84(g.position);
    f.latitude = ll.latitude;
    f.longitude = ll.longitude;
    f.altitude = g.altitude;
    f.status.status = static_cast<std::int8_t>(navSatStatus(g.quality));
    f.status.service = sensor_msgs::NavSatStatus::SERVICE_GPS;
    f.position_covariance = {g.sigma_east * g.sigma_east,   0, 0, 0,
                             g.sigma_north * g.sigma_north, 0, 0, 0,
                             g.sigma_up * g.sigma_up};
    f.position_covariance_type = sensor_msgs::NavSatFix::COVARIANCE_TYPE_DIAGONAL_KNOWN;
    msgs.fixes.push_back(f);
    orchard_msgs::GnssStatus st;
    st.header = f.header;
    st.quality = static_cast<std::uint8_t>(g.quality);
    st.satellites = static_cast<std::uint8_t>(g.satellites);
    st.hdop = static_cast<float>(g.hdop);
    st.sigma_lat = static_cast<float>(g.sigma_north);
    st.sigma_lon = static_cast<float>(g.sigma_east);
    st.sigma_alt = static_cast<float>(g.sigma_up);
    msgs.gnss_status.push_back(st);
  }
  if (out.encoders) {
    orchard_msgs::WheelTicks w;
    w.header.stamp = stamp(out.encoders->stamp);
    w.header.frame_id = frames.base;
    w.left = out.encoders->left;
    w.right = out.encoders->right;
    msgs.ticks.push_back(w);
  }
  if (out.steering) {
    orchard_msgs::SteeringAngle a;
    a.header.stamp = stamp(out.steering->stamp);
    a.header.frame_id = frames.base;
    a.angle = out.steering->angle;
    msgs.steering.push_back(a);
  }
  if (out.gyro) {
    sensor_msgs::Imu imu;
    imu.header.stamp = stamp(out.gyro->stamp);
    imu.header.frame_id = frames.imu;
    imu.orientation_covariance[0] = -1.0;  // no orientation estimate (REP-145)
    imu.linear_acceleration_covariance[0] = -1.0;
    imu.angular_velocity.z = out.gyro->yaw_rate;
    const double var = sim.params().odometry.gyro_sigma * sim.params().odometry.gyro_sigma;
    imu.angular_velocity_covariance = {var, 0, 0, 0, var, 0, 0, 0, var};
    msgs.imu.push_back(imu);
  }
  if (out.truth) {
    const auto& s = sim.truth();
    nav_msgs::Odometry o;
    o.header.stamp = stamp(s.t);
    o.header.frame_id = frames.map;
    o.child_frame_id = frames.base;
    o.pose.pose.position.x = s.x;
    o.pose.pose.position.y = s.y;
    o.pose.pose.orientation = quaternion(0.0, 0.0, s.yaw);
    o.twist.twist.linear.x = s.speed;
    o.twist.twist.angular.z = s.yaw_rate;
    msgs.truth.push_back(o);
    orchard_msgs::SemanticState l;
    l.header.stamp = o.header.stamp;
    l.header.frame_id = frames.map;
    l.state = static_cast<std::uint8_t>(out.label);
    l.probabilities.assign(orchard_map::kNumLabels, 0.0f);
    l.probabilities[l.state - 1] = 1.0f;
    l.possible_states = {l.state};
    l.map_state = l.state;
    l.consistent = true;
    msgs.labels.push_back(l);
    orchard_msgs::ActiveFaults f;
    f.header.stamp = o.header.stamp;
    for (const FaultSpec* spec : out.faults) {
      f.sensors.push_back(spec->sensor);
      f.types.push_back(spec->type);
    }
    msgs.faults.push_back(f);
    if (truth_tf) {
      geometry_msgs::TransformStamped mo;
      mo.header.stamp = o.header.stamp;
      mo.header.frame_id = frames.map;
      mo.child_frame_id = frames.odom;
      mo.transform.rotation.w = 1.0;
      msgs.tf.push_back(mo);
      geometry_msgs::TransformStamped ob;
      ob.header.stamp = o.header.stamp;
      ob.header.frame_id = frames.odom;
      ob.child_frame_id = frames.base;
      ob.transform.translation.x = s.x;
      ob.transform.translation.y = s.y;
      ob.transform.rotation = o.pose.pose.orientation;
      msgs.tf.push_back(ob);
    }
  }
}

std::vector<geometry_msgs::TransformStamped> staticMounts(const SimulationParams& p,
                                                          const Frames& frames,
                                                          const ros::Time& stamp) {
  return {mountTf(p.laser.mount, frames.base, frames.laser, stamp),
          mountTf(p.stereo.mount, frames.base, frames.stereo, stamp),
          mountTf(p.gps.mount, frames.base, frames.gps, stamp),
          mountTf(p.odometry.imu_mount, frames.base, frames.imu, stamp)};
}

}  // namespace orchard_sim
