<launch>
  <!-- scripts/demo's run: the simulated orchard in closed loop with the whole stack
       (launch/stack.launch: localisation, semantic level, mission supervisor driving the
       tractor), recorded. The stack publishes map -> odom -> base_link itself (the
       simulator's truth tf is off). stack:=false: the simulator alone on its own route.
       initial_pose: the operator's start pose for the localiser, "x y yaw" (scripts/demo
       takes it from the scenario's `start:`). -->
  <arg name="scenario" default="$(dirname)/../scenarios/default.yaml"/>
  <arg name="seed" default="-1"/>
  <arg name="realtime_factor" default="4.0"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default=""/>
  <arg name="record_args" default="--all"/>
  <arg name="stack" default="true"/>
  <arg name="semantic" default="true"/>
  <arg name="initial_pose" default=""/>
  <arg name="mission" default=""/>
  <arg name="trailer" default="false"/>
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>

  <include file="$(dirname)/sim.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="realtime_factor" value="$(arg realtime_factor)"/>
    <arg name="shutdown_when_finished" value="true"/>
    <arg name="end_with_mission" value="$(arg stack)"/>
    <arg name="wait_for_subscriber" value="$(eval record != '')"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="closed_loop" value="$(arg stack)"/>
    <arg name="truth_tf" value="$(eval not stack)"/>
    <arg name="map" value="$(arg map)"/>
  </include>

  <include if="$(arg stack)" file="$(dirname)/stack.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="mission" value="$(arg mission)"/>
    <arg name="initial_pose" value="$(arg initial_pose)"/>
    <arg name="semantic" value="$(arg semantic)"/>
    <arg name="trailer" value="$(arg trailer)"/>
    <arg name="shutdown_when_finished" value="true"/>
  </include>

  <node if="$(eval record != '')" pkg="rosbag" type="record" name="recorder"
        args="$(arg record_args) --lz4 -O $(arg record)"/>
</launch>
