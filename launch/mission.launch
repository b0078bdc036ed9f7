<launch>
  <!-- The mission level: the mission supervisor (planner, rules, tracker, tool gate). Its
       watchdog is launch/watchdog.launch (stack.launch starts both).
       roslaunch launch/mission.launch [map:=FILE] [mission:=FILE] [trailer:=false] -->
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="mission" default=""/>
  <arg name="rules" default="$(dirname)/../src/orchard_mission/config/mission_rules.yaml"/>
  <arg name="trailer" default="false"/>
  <arg name="use_semantic_state" default="true"/>
  <arg name="shutdown_when_finished" default="false"/>
  <!-- predict moving obstacles (people walking) and yield to them (false: path check only) -->
  <arg name="predict_moving" default="true"/>

  <node pkg="nodelet" type="nodelet" name="mission" args="standalone orchard_mission/Mission"
        output="screen">
    <param name="map_file" value="$(arg map)"/>
    <param name="mission_file" value="$(arg mission)"/>
    <param name="rules_file" value="$(arg rules)"/>
    <param name="trailer" value="$(arg trailer)"/>
    <param name="use_semantic_state" value="$(arg use_semantic_state)"/>
    <param name="shutdown_when_finished" value="$(arg shutdown_when_finished)"/>
    <param name="predict_moving" value="$(arg predict_moving)"/>
  </node>
</launch>
