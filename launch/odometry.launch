<launch>
  <!-- Wheel odometry alone: /wheel/ticks, /steering/angle, /imu/data -> /odom and
       odom -> base_link on /tf. roslaunch launch/odometry.launch [calibration:=FILE]
       [heading_source:=gyro|steering|encoders-differential (default: the file's)]
       [publish_tf:=true]
       FILE: the parameter YAML, by default the simulated tractor's
       (src/orchard_drivers/config/odometry.yaml); scripts/calibrate_odometry writes one. -->
  <arg name="calibration" default="$(dirname)/../src/orchard_drivers/config/odometry.yaml"/>
  <arg name="heading_source" default=""/>
  <arg name="publish_tf" default="true"/>

  <node pkg="nodelet" type="nodelet" name="odometry" args="standalone orchard_drivers/Odometry"
        output="screen">
    <param name="calibration_file" value="$(arg calibration)"/>
    <param name="heading_source" value="$(arg heading_source)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
  </node>
</launch>
