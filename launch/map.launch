<launch>
  <!-- The orchard map alone: latched rviz markers on /orchard_map/markers, datum on
       /orchard_map/datum, GNSS fixes in the map frame on /gps/fix_map
       and /gps/trail. roslaunch launch/map.launch [map:=FILE] [rviz:=true] -->
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="rviz" default="false"/>
  <arg name="frame_id" default="map"/>

  <node pkg="nodelet" type="nodelet" name="orchard_map" args="standalone orchard_map/MapPublisher"
        output="screen">
    <param name="map_file" value="$(arg map)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
  </node>

  <!-- GNSS fixes in the map frame (for rviz and legacy consumers); idle without /gps/fix. -->
  <node pkg="nodelet" type="nodelet" name="gps_fix_to_map" args="standalone orchard_map/FixToMap">
    <param name="map_file" value="$(arg map)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(dirname)/../rviz/orchard.rviz"/>
</launch>
