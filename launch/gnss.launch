<launch>
  <!-- NMEA 0183 GNSS receiver on a serial port, alone (bench test):
       roslaunch launch/gnss.launch port:=/dev/ttyUSB1 baud:=115200
       Publishes /gps/fix, /gps/status, /gps/vel, /gps/time_reference (frame `gps_antenna`). -->
  <arg name="port" default="/dev/ttyUSB1"/>
  <arg name="baud" default="115200"/>
  <arg name="frame_id" default="gps_antenna"/>
  <arg name="manager" default=""/>
  <arg name="nodelet_args" value="$(eval 'standalone orchard_drivers/Gnss' if manager == '' else 'load orchard_drivers/Gnss ' + manager)"/>

  <node pkg="nodelet" type="nodelet" name="gnss" args="$(arg nodelet_args)" output="screen">
    <param name="port" value="$(arg port)"/>
    <param name="baud" value="$(arg baud)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
  </node>
</launch>
