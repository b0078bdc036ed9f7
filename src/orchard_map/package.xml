<?xml version="1.0"?>
<package format="2">
  <name>orchard_map</name>
  <version>0.1.0</version>
  <description>The a-priori semantic orchard map: a ROS-free core (loading and validation, trees, zone labels, lanes, treatment areas, UTM datum via GeographicLib) and a nodelet publishing it as rviz markers.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>eigen</depend>
  <depend>geographiclib</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>diagnostic_updater</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>rviz</test_depend>
  <test_depend>diagnostic_msgs</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
