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
  <depend>eigen</depend>
  <depend>ompl</depend>
  <test_depend>gtest</test_depend>
</package>
