<?xml version="1.0"?>
<package format="2">
  <name>orchard_mission</name>
  <version>0.1.0</version>
  <description>Mission execution: mission files, OMPL route planning (headland turns, obstacle avoidance), the mission supervisor automaton and its rule tables as data, path tracking and the tool gate.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>orchard_map</depend>
  <depend>orchard_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>topic_tools</depend>
  <depend>visualization_msgs</depend>
  <depend>eigen</depend>
  <depend>ompl</depend>
  <test_depend>gtest</test_depend>
  <test_depend>orchard_sim</test_depend>
  <exec_depend>orchard_localisation</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>python3-pyproj</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>tf2_ros</test_depend>
  <test_depend>diagnostic_msgs</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
