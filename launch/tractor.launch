<launch>
  <!-- On the tractor: every real driver with the rest of the stack that exists.
       roslaunch launch/tractor.launch [lms200_port:=/dev/orchard/lms200] [gnss_port:=...]
         [calibration:=FILE] [stereo_mode:=sgbm|passthrough] [map:=FILE] [rviz:=false]
       Device names: see scripts/udev/99-orchard-tractor.rules for stable links. -->
  <arg name="lms200_port" default="/dev/orchard/lms200"/>
  <arg name="lms200_baud" default="500000"/>
  <arg name="lms200_configure" default="true"/>
  <arg name="gnss_port" default="/dev/orchard/gnss"/>
  <arg name="gnss_baud" default="115200"/>
  <arg name="calibration" default="$(dirname)/../src/orchard_drivers/config/odometry.yaml"/>
  <arg name="stereo_mode" default="sgbm"/>
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="rviz" default="false"/>

  <!-- One nodelet manager for the drivers: scans and clouds stay in process. -->
  <node pkg="nodelet" type="nodelet" name="tractor_drivers" args="manager" output="screen"
        respawn="true"/>

  <include file="$(dirname)/lms200.launch">
    <arg name="port" value="$(arg lms200_port)"/>
    <arg name="baud" value="$(arg lms200_baud)"/>
    <arg name="configure" value="$(arg lms200_configure)"/>
    <arg name="manager" value="tractor_drivers"/>
  </include>
  <include file="$(dirname)/gnss.launch">
    <arg name="port" value="$(arg gnss_port)"/>
    <arg name="baud" value="$(arg gnss_baud)"/>
    <arg name="manager" value="tractor_drivers"/>
  </include>
  <include file="$(dirname)/stereo.launch">
    <arg name="mode" value="$(arg stereo_mode)"/>
    <arg name="manager" value="tractor_drivers"/>
  </include>
  <include file="$(dirname)/odometry.launch">
    <arg name="calibration" value="$(arg calibration)"/>
  </include>

  <!-- Sensor mounts on base_link (rear axle centre on the ground), as on the simulated
       tractor; measure and set them for a real one. x y z yaw pitch roll. -->
  <node pkg="tf2_ros" type="static_transform_publisher" name="mount_laser"
        args="1.9 0 0.55 0 0 0 base_link laser"/>
  <node pkg="tf2_ros" type="static_transform_publisher" name="mount_stereo"
        args="1.7 0 1.6 0 0.35 0 base_link stereo_link"/>
  <node pkg="tf2_ros" type="static_transform_publisher" name="mount_gps"
        args="0.3 0 2.6 0 0 0 base_link gps_antenna"/>
  <node pkg="tf2_ros" type="static_transform_publisher" name="mount_imu"
        args="0.5 0 1.0 0 0 0 base_link imu_link"/>

  <include file="$(dirname)/map.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
