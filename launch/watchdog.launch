<launch>
  <!-- The mission watchdog on its own: stop and sprayer off when the mission supervisor or the
       localiser falls silent (killed, hung, its nodelet manager gone) or the estimated pose
       leaves the geofence (the map's zones + a margin). On the tractor run it in a roslaunch
       of its own, so that nothing another launch does can take it down:
         roslaunch launch/watchdog.launch map:=FILE [config:=FILE]
       launch/stack.launch includes it (watchdog:=true); no node of the stack is `required`,
       so the death of another node never ends this one, and it is respawned if it dies. -->
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="config" default="$(dirname)/../src/orchard_mission/config/watchdog.yaml"/>
  <node pkg="nodelet" type="nodelet" name="mission_watchdog" args="standalone orchard_mission/Watchdog"
        output="screen" respawn="true" respawn_delay="0">
    <param name="config" value="$(arg config)"/>
    <param name="map_file" value="$(arg map)"/>
  </node>
</launch>
