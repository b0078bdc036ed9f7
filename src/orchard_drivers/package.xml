<?xml version="1.0"?>
<package format="2">
  <name>orchard_drivers</name>
  <version>0.1.0</version>
  <description>Sensor drivers of the tractor as nodelets over ROS-free cores: SICK LMS-200 (serial telegram protocol), NMEA 0183 RTK-GNSS, wheel odometry with steering and gyro (and its calibration), stereo point clouds (OpenCV StereoSGBM).</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>orchard_msgs</depend>
  <depend>geographiclib</depend>
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>yaml-cpp</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>diagnostic_updater</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>cv_bridge</depend>
  <depend>image_geometry</depend>
  <depend>message_filters</depend>
  <depend>rosbag</depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
