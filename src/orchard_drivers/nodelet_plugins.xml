<library path="lib/liborchard_drivers_nodelets">
  <class name="orchard_drivers/Lms200" type="orchard_drivers::Lms200Nodelet"
         base_class_type="nodelet::Nodelet">
    <description>SICK LMS-200 on a serial line: start-up dialogue, 0xB0 decoding, /scan (REP-117), reconnect, diagnostics.</description>
  </class>
  <class name="orchard_drivers/Gnss" type="orchard_drivers::GnssNodelet"
         base_class_type="nodelet::Nodelet">
    <description>NMEA 0183 RTK-GNSS receiver on a serial line: /gps/fix, /gps/status (every GGA quality kept apart), reconnect, diagnostics.</description>
  </class>
  <class name="orchard_drivers/Odometry" type="orchard_drivers::OdometryNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Wheel encoders, steering angle and gyro into nav_msgs/Odometry and odom -> base_link.</description>
  </class>
  <class name="orchard_drivers/Stereo" type="orchard_drivers::StereoNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Rectified stereo pair to a point cloud with OpenCV's StereoSGBM, or pass-through of a vendor cloud.</description>
  </class>
</library>
