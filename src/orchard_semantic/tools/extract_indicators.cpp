// Samples of the semantic observer from a recorded bag (real or simulated), made by the same
// DatasetBuilder as the simulated training data: one sample per /scan message with the latest
// /stereo/points cloud (<= 0.3 s old, transformed to base_link with the mount on /tf_static),
// the latest pose (+ speed, yaw rate) of --pose-topic, and a label from /sim/semantic_label
// (simulated bags) or from --intervals (a start,end,label CSV, times in seconds from the start
// of the bag). Sample times in the CSV are seconds from the start of the bag too.
//
// usage: extract_indicators --bag BAG --out CSV [--pose-topic /localisation/odometry]
//          [--intervals CSV] [--scan-topic /scan] [--cloud-topic /stereo/points]
//          [--label-topic /sim/semantic_label] [--base-frame base_link]
#include <nav_msgs/Odometry.h>
#include <orchard_msgs/SemanticState.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "orchard_semantic/dataset.hpp"
#include "orchard_semantic/trainer.hpp"

namespace os = orchard_semantic;

namespace {
void usage() {
  std::cerr << "usage: extract_indicators --bag BAG --out CSV [--pose-topic TOPIC]\n"
               "         [--intervals CSV] [--scan-topic /scan]\n"
               "         [--cloud-topic /stereo/points] [--label-topic /sim/semantic_label]\n"
               "         [--base-frame base_link]\n"
               "  --pose-topic: /localisation/odometry (default) or /sim/ground_truth\n";
}

Eigen::Isometry3d toEigen(const geometry_msgs::Transform& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(t.translation.x, t.translation.y, t.translation.z);
  return T;
}

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}
}  // namespace

int main(int argc, char** argv) {
  std::string bag_file, out, intervals_file;
  std::string pose_topic = "/localisation/odometry", scan_topic = "/scan",
              cloud_topic = "/stereo/points", label_topic = "/sim/semantic_label",
              base_frame = "base_link";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      usage();
      return 0;
    }
    if (i + 1 >= argc) {
      std::cerr << "extract_indicators: " << a << " needs a value\n";
      usage();
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--bag") {
      bag_file = v;
    } else if (a == "--out") {
      out = v;
    } else if (a == "--pose-topic") {
      pose_topic = v;
    } else if (a == "--intervals") {
      intervals_file = v;
    } else if (a == "--scan-topic") {
      scan_topic = v;
    } else if (a == "--cloud-topic") {
      cloud_topic = v;
    } else if (a == "--label-topic") {
      label_topic = v;
    } else if (a == "--base-frame") {
      base_frame = v;
    } else {
      std::cerr << "extract_indicators: unknown argument '" << a << "'\n";
      usage();
      return 2;
    }
  }
  if (bag_file.empty() || out.empty()) {
    usage();
    return 2;
  }
  try {
    ros::Time::init();
    rosbag::Bag bag;
    try {
      bag.open(bag_file, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      throw std::runtime_error("cannot open the bag " + bag_file + ": " + e.what());
    }
    auto count = [&](const std::string& topic) {
      rosbag::View v(bag, rosbag::TopicQuery(topic));
      return v.size();
    };
    if (count(scan_topic) == 0) {
      throw std::runtime_error(bag_file + ": no messages on " + scan_topic);
    }
    if (count(pose_topic) == 0) {
      throw std::runtime_error(bag_file + ": no messages on the pose topic " + pose_topic +
                               (pose_topic == "/sim/ground_truth"
                                    ? std::string()
                                    : " (a simulated bag: --pose-topic /sim/ground_truth)"));
    }
    const bool have_labels = count(label_topic) > 0;
    std::vector<os::LabelInterval> intervals;
    if (!intervals_file.empty()) intervals = os::readIntervalsCsv(intervals_file);
    if (!have_labels && intervals_file.empty()) {
      std::cerr << "extract_indicators: warning: " << bag_file << " has no " << label_topic
                << " and no --intervals was given: every sample is unlabelled\n";
    }

    // Static mounts.
    tf2::BufferCore tf(ros::Duration(1e6));
    std::size_t statics = 0;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery("/tf_static"))) {
      if (const auto msg = m.instantiate<tf2_msgs::TFMessage>()) {
        for (const auto& t : msg->transforms) {
          tf.setTransform(t, "bag", /*is_static=*/true);
          ++statics;
        }
      }
    }
    if (statics == 0) throw std::runtime_error(bag_file + ": no transforms on /tf_static");
    auto mount = [&](const std::string& frame) {
      try {
        return toEigen(tf.lookupTransform(base_frame, frame, ros::Time(0)).transform);
      } catch (const tf2::TransformException& e) {
        throw std::runtime_error(bag_file + ": no /tf_static transform " + base_frame + " -> " +
                                 frame + ": " + e.what());
      }
    };
    rosbag::View all(bag);
    const double t0 = all.getBeginTime().toSec();
    std::string laser_frame;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(scan_topic))) {
      if (const auto s = m.instantiate<sensor_msgs::LaserScan>()) {
        laser_frame = s->header.frame_id;
        break;
      }
    }
    if (laser_frame.empty()) {
      throw std::runtime_error(bag_file + ": " + scan_topic + " holds no sensor_msgs/LaserScan");
    }
    const Eigen::Isometry3d lm = mount(laser_frame);
    os::DatasetOptions options;
    options.indicators.laser_mount = {lm.translation().x(), lm.translation().y(),
                                      lm.translation().z(),
                                      std::atan2(lm.linear()(1, 0), lm.linear()(0, 0))};
    os::DatasetBuilder builder(options);

    std::string cloud_frame;
    Eigen::Isometry3f cloud_T = Eigen::Isometry3f::Identity();
    std::vector<Eigen::Vector3f> cloud;
    const std::vector<std::string> topics{scan_topic, cloud_topic, pose_topic, label_topic};
    rosbag::View view(bag, rosbag::TopicQuery(topics));
    std::size_t done = 0, total = view.size();
    int last_pct = -1;
    for (const rosbag::MessageInstance& m : view) {
      ++done;
      const int pct = static_cast<int>(100 * done / std::max<std::size_t>(total, 1));
      if (pct != last_pct && pct % 10 == 0) {
        last_pct = pct;
        std::fprintf(stderr, "extract_indicators: %3d%%\n", pct);
      }
      const std::string& topic = m.getTopic();
      if (topic == scan_topic) {
        const auto s = m.instantiate<sensor_msgs::LaserScan>();
        if (!s) continue;
        os::PlanarScan scan;
        scan.ranges = s->ranges;
        scan.angle_min = s->angle_min;
        scan.angle_increment = s->angle_increment;
        scan.range_min = s->range_min;
        scan.range_max = s->range_max;
        builder.addScan(s->header.stamp.toSec() - t0, scan);
      } else if (topic == cloud_topic) {
        const auto c = m.instantiate<sensor_msgs::PointCloud2>();
        if (!c) continue;
        if (c->header.frame_id != cloud_frame) {
          cloud_frame = c->header.frame_id;
          cloud_T = mount(cloud_frame).cast<float>();
        }
        cloud.clear();
        cloud.reserve(c->width * c->height);
        for (sensor_msgs::PointCloud2ConstIterator<float> x(*c, "x"), y(*c, "y"), z(*c, "z");
             x != x.end(); ++x, ++y, ++z) {
          const Eigen::Vector3f p(*x, *y, *z);
          if (p.allFinite()) cloud.push_back(cloud_T * p);
        }
        builder.addCloud(c->header.stamp.toSec() - t0, cloud);
      } else if (topic == pose_topic) {
        const auto o = m.instantiate<nav_msgs::Odometry>();
        if (!o) {
          throw std::runtime_error(bag_file + ": " + pose_topic + " is not nav_msgs/Odometry");
        }
        builder.addPose(
            o->header.stamp.toSec() - t0,
            {o->pose.pose.position.x, o->pose.pose.position.y, yawOf(o->pose.pose.orientation)},
            o->twist.twist.linear.x, o->twist.twist.angular.z);
      } else if (topic == label_topic && intervals.empty()) {
        const auto l = m.instantiate<orchard_msgs::SemanticState>();
        if (!l) continue;
        if (l->state < 1 || l->state > os::kNumStates) {
          throw std::runtime_error(bag_file + ": " + label_topic +
                                   " at t = " + std::to_string(l->header.stamp.toSec() - t0) +
                                   " s has state " + std::to_string(l->state) + " (expected 1..5)");
        }
        builder.addLabel(l->header.stamp.toSec() - t0, l->state);
      }
    }
    os::SampleSet set = builder.samples();
    if (!intervals.empty()) os::applyLabels(set, intervals);
    os::writeSamplesCsv(set, out);
    const auto& st = builder.stats();
    std::printf(
        "extract_indicators: %zu samples (%zu labelled) from %zu scans of %s; %zu without a "
        "fresh cloud, %zu skipped (no or stale pose) -> %s\n"
        "extract_indicators: indicators %.2f ms per frame mean, %.2f ms max\n",
        st.samples, set.labelled(), st.scans, bag_file.c_str(), st.without_cloud,
        st.skipped_no_pose + st.skipped_stale_pose, out.c_str(),
        st.samples ? 1e3 * st.compute_seconds / static_cast<double>(st.samples) : 0.0,
        1e3 * st.compute_max_seconds);
  } catch (const std::exception& e) {
    std::cerr << "extract_indicators: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
