<?xml version="1.0"?>
<package format="2">
  <name>orchard_sim</name>
  <version>0.1.0</version>
  <description>The simulated orchard: a ROS-free core (scenario, world ray casting, tractor kinematics with slip, SICK LMS-200 / stereo / RTK-GPS / encoder / steering / gyro models, fault injection, default route) and the simulator nodelet.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>orchard_drivers</depend>
  <depend>orchard_map</depend>
  <depend>orchard_msgs</depend>
  <depend>eigen</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>rosbag</depend>
  <depend>diagnostic_updater</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>visualization_msgs</depend>
  <depend>ompl</depend>
  <depend>yaml-cpp</depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
