<launch>
  <!-- SICK LMS-200 on a serial port, alone (bench test):
       roslaunch launch/lms200.launch port:=/dev/ttyUSB0 baud:=500000 configure:=true
       configure:=false skips the start-up dialogue and only decodes the 0xB0 telegrams a
       pre-configured scanner streams (at `baud`). Publishes /scan (frame `laser`). -->
  <arg name="port" default="/dev/ttyUSB0"/>
  <arg name="baud" default="500000"/>
  <arg name="configure" default="true"/>
  <arg name="resolution" default="0.5"/>
  <arg name="frame_id" default="laser"/>
  <arg name="manager" default=""/>
  <arg name="nodelet_args" value="$(eval 'standalone orchard_drivers/Lms200' if manager == '' else 'load orchard_drivers/Lms200 ' + manager)"/>

  <node pkg="nodelet" type="nodelet" name="lms200" args="$(arg nodelet_args)" output="screen">
    <param name="port" value="$(arg port)"/>
    <param name="baud" value="$(arg baud)"/>
    <param name="configure" value="$(arg configure)"/>
    <param name="resolution" value="$(arg resolution)"/>
    <param name="angle" value="180"/>
    <param name="frame_id" value="$(arg frame_id)"/>
  </node>
</launch>
