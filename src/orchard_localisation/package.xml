<?xml version="1.0"?>
<package format="2">
  <name>orchard_localisation</name>
  <version>0.1.0</version>
  <description>Fault-tolerant metric localisation: the constraint model and its structural analysis, an EKF on MRPT's Kalman filter framework, residuals, hypothesis tests (CUSUM/GLR), fault isolation and the localisation supervisor.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>orchard_map</depend>
  <depend>boost</depend>
  <depend>eigen</depend>
  <depend>libmrpt-dev</depend>
  <depend>libpcl-all-dev</depend>
  <test_depend>gtest</test_depend>
</package>
