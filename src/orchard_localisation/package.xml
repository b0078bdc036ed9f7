<?xml version="1.0"?>
<package format="2">
  <name>orchard_localisation</name>
  <version>0.1.0</version>
  <description>Fault-tolerant metric localisation: the constraint model and its structural analysis, an EKF on MRPT's Kalman filter framework, residuals, hypothesis tests (CUSUM/GLR), fault isolation and the localisation supervisor.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>orchard_drivers</depend>
  <depend>orchard_map</depend>
  <depend>orchard_msgs</depend>
  <depend>boost</depend>
  <depend>eigen</depend>
  <depend>libmrpt-dev</depend>
  <depend>libpcl-all-dev</depend>
  <depend>diagnostic_updater</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>sensor_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>visualization_msgs</depend>
  <exec_depend>rosbag</exec_depend>
  <test_depend>gtest</test_depend>
  <test_depend>orchard_sim</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
