// scripts/simulate: runs a scenario open loop as fast as the machine allows and writes every
// raw sensor topic, ground truth, /tf and /tf_static straight into a bag (no master needed,
// nothing dropped, deterministic for a seed).
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <tf2_msgs/TFMessage.h>

#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>

#include "orchard_common/data_file.hpp"
#include "ros_conversions.hpp"
#include "sim_io.hpp"

namespace {

void usage() {
  std::cerr << "usage: simulate_to_bag --scenario FILE --out BAG [--seed N] [--repo-root DIR]\n"
               "                       [--duration S] [--quiet]\n";
}

template <typename M>
void writeAll(rosbag::Bag& bag, const std::string& topic, const std::vector<M>& msgs) {
  for (const auto& m : msgs) bag.write(topic, m.header.stamp, m);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario, out, repo_root = ".";
  long seed = -1;
  double duration = -1.0;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--scenario") {
        scenario = next();
      } else if (a == "--out") {
        out = next();
      } else if (a == "--seed") {
        seed = std::stol(next());
      } else if (a == "--repo-root") {
        repo_root = next();
      } else if (a == "--duration") {
        duration = std::stod(next());
      } else if (a == "--quiet") {
        quiet = true;
      } else {
        std::cerr << "simulate_to_bag: unknown argument '" << a << "'\n";
        usage();
        return 2;
      }
    } catch (const std::exception&) {
      std::cerr << "simulate_to_bag: bad value for " << a << "\n";
      return 2;
    }
  }
  if (scenario.empty() || out.empty()) {
    usage();
    return 2;
  }
  ros::Time::init();
  try {
    auto loaded = orchard_sim::loadScenarioAndMap(scenario, repo_root, seed);
    if (duration > 0.0) loaded.scenario.duration = duration;
    orchard_sim::SimulationParams params;
    orchard_sim::Simulation sim(loaded.scenario, loaded.map, params, /*open_loop=*/true);
    const orchard_sim::Frames frames;
    const orchard_sim::Topics topics;
    const ros::Time t0(orchard_sim::kSimEpoch);
    rosbag::Bag bag(out, rosbag::bagmode::Write);
    bag.setCompression(rosbag::compression::LZ4);
    tf2_msgs::TFMessage statics;
    statics.transforms = orchard_sim::staticMounts(params, frames, t0);
    // Latched, as tf2's static broadcaster publishes it: `rosbag play` then re-sends it to
    // every late subscriber (otherwise a listener that connects after the first
    // publication never learns the sensor mounts).
    auto latched = boost::make_shared<ros::M_string>();
    (*latched)["latching"] = "1";
    (*latched)["callerid"] = "/simulate_to_bag";
    (*latched)["type"] = ros::message_traits::datatype<tf2_msgs::TFMessage>();
    (*latched)["md5sum"] = ros::message_traits::md5sum<tf2_msgs::TFMessage>();
    (*latched)["message_definition"] = ros::message_traits::definition<tf2_msgs::TFMessage>();
    bag.write("/tf_static", t0, statics, latched);

    const bool tty = ::isatty(STDERR_FILENO) != 0;
    const auto wall0 = std::chrono::steady_clock::now();
    int last_pct = -1;
    orchard_sim::Outgoing msgs;
    const double total = loaded.scenario.duration;
    while (!sim.finished()) {
      msgs = {};
      orchard_sim::convert(sim.step(), sim, *loaded.map, frames, t0, /*truth_tf=*/true, msgs);
      writeAll(bag, "/" + topics.scan, msgs.scans);
      writeAll(bag, "/" + topics.cloud, msgs.clouds);
      writeAll(bag, "/" + topics.fix, msgs.fixes);
      writeAll(bag, "/" + topics.gnss_status, msgs.gnss_status);
      writeAll(bag, "/" + topics.ticks, msgs.ticks);
      writeAll(bag, "/" + topics.steering, msgs.steering);
      writeAll(bag, "/" + topics.imu, msgs.imu);
      writeAll(bag, "/" + topics.truth, msgs.truth);
      writeAll(bag, "/" + topics.label, msgs.labels);
      writeAll(bag, "/" + topics.faults, msgs.faults);
      if (!msgs.tf.empty()) {
        tf2_msgs::TFMessage tf;
        tf.transforms = msgs.tf;
        bag.write("/tf", msgs.tf.front().header.stamp, tf);
      }
      const int pct = static_cast<int>(100.0 * sim.time() / total);
      // A bar on a terminal; a line every 10 % in a log.
      if (!quiet && pct != last_pct && (tty || pct % 10 == 0)) {
        last_pct = pct;
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        std::fprintf(stderr,
                     tty ? "\rsimulate: [%-40s] %3d%% %6.1f / %.0f s simulated, %.1fx real time"
                         : "simulate: [%-40s] %3d%% %6.1f / %.0f s simulated, %.1fx real time\n",
                     std::string(static_cast<std::size_t>(pct * 40 / 100), '#').c_str(), pct,
                     sim.time(), total, wall > 0 ? sim.time() / wall : 0.0);
      }
    }
    bag.close();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!quiet && tty) std::fprintf(stderr, "\n");
    std::printf("simulate: %.1f s simulated in %.1f s wall (%.1fx real time) -> %s\n", sim.time(),
                wall, sim.time() / std::max(wall, 1e-9), out.c_str());
  } catch (const orchard_common::DataFileError& e) {
    std::cerr << "simulate: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "simulate: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
