<launch>
  <!-- The three supervision levels over the sensor topics (drivers or simulator):
       localisation (odometry + fault-tolerant localiser), semantic (observer + obstacle grid)
       and mission (supervisor + watchdog). No node is `required`: a node that dies leaves the
       others running, and the watchdog (respawned) stops the tractor.
       roslaunch launch/stack.launch [map:=FILE] [mission:=FILE] [initial_pose:="x y yaw"]
         [semantic:=true] [mission_level:=true] [odometry:=true] [trailer:=false]
         [predict_moving:=true] [watchdog:=true] -->
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="mission" default=""/>
  <arg name="initial_pose" default=""/>
  <arg name="calibration" default="$(dirname)/../src/orchard_drivers/config/odometry.yaml"/>
  <arg name="semantic" default="true"/>
  <arg name="mission_level" default="true"/>
  <arg name="odometry" default="true"/>
  <arg name="trailer" default="false"/>
  <arg name="variant" default="supervised"/>
  <arg name="shutdown_when_finished" default="false"/>
  <arg name="watchdog" default="true"/>
  <arg name="predict_moving" default="true"/>

  <include file="$(dirname)/localisation.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="calibration" value="$(arg calibration)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="use_semantic_state" value="$(arg semantic)"/>
    <arg name="initial_pose" value="$(arg initial_pose)"/>
    <arg name="odometry" value="$(arg odometry)"/>
  </include>

  <!-- the obstacle grid always (the mission needs it); the observer when semantic:=true -->
  <include file="$(dirname)/semantic.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="observer" value="$(arg semantic)"/>
  </include>

  <include if="$(arg mission_level)" file="$(dirname)/mission.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="mission" value="$(arg mission)"/>
    <arg name="trailer" value="$(arg trailer)"/>
    <arg name="use_semantic_state" value="$(arg semantic)"/>
    <arg name="shutdown_when_finished" value="$(arg shutdown_when_finished)"/>
    <arg name="predict_moving" value="$(arg predict_moving)"/>
  </include>

  <include if="$(eval mission_level and watchdog)" file="$(dirname)/watchdog.launch">
    <arg name="map" value="$(arg map)"/>
  </include>
</launch>
