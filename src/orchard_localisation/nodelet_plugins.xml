<library path="lib/liborchard_localisation_nodelets">
  <class name="orchard_localisation/Localiser" type="orchard_localisation::LocaliserNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Fault-tolerant localisation: EKF (MRPT) on encoders, steering, gyro, RTK-GPS and laser row lines; residual tests, isolation and the supervisor automaton; /localisation/odometry, map -> odom, /localisation/supervisor, /localisation/residuals, /diagnostics.</description>
  </class>
</library>
