<?xml version="1.0"?>
<package format="2">
  <name>orchard_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the Orchard Supervisor stack (semantic state, GNSS status, supervisor states, residuals, drive commands).</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
