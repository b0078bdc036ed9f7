<?xml version="1.0"?>
<package format="2">
  <name>orchard_semantic</name>
  <version>0.1.0</version>
  <description>Semantic mapping: perception indicators from laser and stereo, optimised quantisation, a trained stochastic automaton and its observer, the semantic supervisor against the a-priori map, and the OctoMap obstacle grid.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>orchard_map</depend>
  <depend>orchard_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>nav_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>rosbag</depend>
  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>sensor_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>visualization_msgs</depend>
  <depend>eigen</depend>
  <depend>libpcl-all-dev</depend>
  <depend>octomap</depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>orchard_localisation</test_depend>
  <test_depend>orchard_sim</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>rostest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
