<?xml version="1.0"?>
<package format="2">
  <name>orchard_evaluation</name>
  <version>0.1.0</version>
  <description>Evaluation tools of the stack (ROS-free): the simulator core driving the localisation, semantic and mission cores in-process for scripts/benchmark, with metrics and baselines.</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_common</depend>
  <depend>orchard_map</depend>
  <depend>orchard_sim</depend>
  <depend>orchard_mission</depend>
  <depend>orchard_localisation</depend>
  <depend>orchard_semantic</depend>
  <depend>eigen</depend>
  <test_depend>gtest</test_depend>
</package>
