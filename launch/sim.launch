<launch>
  <!-- The simulated orchard with the map: roslaunch launch/sim.launch [scenario:=FILE]
       [seed:=N] [realtime_factor:=4] [closed_loop:=false] [rviz:=false]
       All nodes run on the simulator's /clock. -->
  <arg name="scenario" default="$(dirname)/../scenarios/default.yaml"/>
  <arg name="seed" default="-1"/>
  <arg name="realtime_factor" default="4.0"/>
  <arg name="closed_loop" default="false"/>
  <arg name="truth_tf" default="true"/>
  <arg name="shutdown_when_finished" default="false"/>
  <!-- with shutdown_when_finished: end the run 2 s after the mission says it finished -->
  <arg name="end_with_mission" default="false"/>
  <arg name="wait_for_subscriber" default="false"/>
  <!-- Serial emulation: links to pseudo-terminals where the simulated LMS-200 / GNSS talk
       their serial protocols (the simulator then does not publish /scan, /gps/fix). -->
  <arg name="lms200_pty" default=""/>
  <arg name="gnss_pty" default=""/>
  <arg name="lms200_preconfigured" default="false"/>
  <arg name="rviz" default="false"/>
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>

  <param name="/use_sim_time" value="true"/>

  <node pkg="nodelet" type="nodelet" name="orchard_sim" args="standalone orchard_sim/Simulator"
        output="screen" required="true">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="repo_root" value="$(dirname)/.."/>
    <param name="seed" value="$(arg seed)"/>
    <param name="realtime_factor" value="$(arg realtime_factor)"/>
    <param name="closed_loop" value="$(arg closed_loop)"/>
    <param name="truth_tf" value="$(arg truth_tf)"/>
    <param name="shutdown_when_finished" value="$(arg shutdown_when_finished)"/>
    <param name="end_with_mission" value="$(arg end_with_mission)"/>
    <param name="wait_for_subscriber" value="$(arg wait_for_subscriber)"/>
    <param name="lms200_pty" value="$(arg lms200_pty)"/>
    <param name="gnss_pty" value="$(arg gnss_pty)"/>
    <param name="lms200_preconfigured" value="$(arg lms200_preconfigured)"/>
  </node>

  <include file="$(dirname)/map.launch">
    <arg name="map" value="$(arg map)"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(dirname)/../rviz/sim.rviz"/>
</launch>
