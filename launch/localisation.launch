<launch>
  <!-- The localisation level of the stack: wheel odometry (odom -> base_link) and the
       fault-tolerant localiser (map -> odom, /localisation/*).
       roslaunch launch/localisation.launch [map:=FILE] [variant:=supervised|unsupervised|gated]
       [calibration:=FILE] -->
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="calibration" default="$(dirname)/../src/orchard_drivers/config/odometry.yaml"/>
  <arg name="variant" default="supervised"/>
  <arg name="use_semantic_state" default="true"/>
  <!-- operator's start pose "x y yaw" (map frame, rad); empty: from GPS and motion -->
  <arg name="initial_pose" default=""/>

  <arg name="odometry" default="true"/>
  <include if="$(arg odometry)" file="$(dirname)/odometry.launch">
    <arg name="calibration" value="$(arg calibration)"/>
  </include>

  <node pkg="nodelet" type="nodelet" name="localiser" args="standalone orchard_localisation/Localiser"
        output="screen">
    <param name="map_file" value="$(arg map)"/>
    <param name="odometry_calibration" value="$(arg calibration)"/>
    <param name="variant" value="$(arg variant)"/>
    <param name="use_semantic_state" value="$(arg use_semantic_state)"/>
    <param name="initial_pose" value="$(arg initial_pose)"/>
  </node>
</launch>
