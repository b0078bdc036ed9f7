<?xml version="1.0"?>
<package format="2">
  <name>orchard_common</name>
  <version>0.1.0</version>
  <description>ROS-free helpers shared by every Orchard Supervisor core: the validating YAML data-file reader (errors name file, field and value) and planar geometry.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>eigen</depend>
  <depend>boost</depend>
  <depend>yaml-cpp</depend>
  <test_depend>gtest</test_depend>
</package>
