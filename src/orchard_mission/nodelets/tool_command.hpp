// The stamped sprayer command both the mission supervisor and its watchdog publish on
// implement/sprayer_command (orchard_msgs/ToolCommand: valid from stamp for valid_for).
#pragma once

#include <orchard_msgs/ToolCommand.h>
#include <ros/time.h>

#include <string>

namespace orchard_mission {

inline orchard_msgs::ToolCommand sprayerCommand(const ros::Time& stamp, bool on, double valid_for,
                                                const std::string& reason) {
  orchard_msgs::ToolCommand c;
  c.header.stamp = stamp;
  c.tool = "sprayer";
  c.on = on;
  c.valid_for = static_cast<float>(valid_for);
  c.reason = reason;
  return c;
}

}  // namespace orchard_mission
