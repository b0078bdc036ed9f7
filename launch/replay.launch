<launch>
  <!-- The stack on a recorded bag (real or simulated): roslaunch launch/replay.launch bag:=BAG
       [rate:=1] [rviz:=false] [record:=OUT.bag] [stack:=true]. Everything runs on the bag's
       /clock. With stack:=true the bag's /tf is played as /bag/tf (the stack computes
       map -> odom -> base_link again) and the localisation runs on the raw sensor topics. -->
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default=""/>
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="stack" default="true"/>

  <param name="/use_sim_time" value="true"/>

  <include file="$(dirname)/map.launch">
    <arg name="map" value="$(arg map)"/>
  </include>

  <node pkg="rosbag" type="play" name="player" required="true" output="screen"
        args="--clock --quiet -d 1 -r $(arg rate) $(arg bag)">
    <remap if="$(arg stack)" from="/tf" to="/bag/tf"/>
    <!-- what the stack itself publishes, if the bag was recorded with the stack running -->
    <remap if="$(arg stack)" from="/odom" to="/bag/odom"/>
    <remap if="$(arg stack)" from="/localisation/odometry" to="/bag/localisation/odometry"/>
    <remap if="$(arg stack)" from="/localisation/supervisor" to="/bag/localisation/supervisor"/>
    <remap if="$(arg stack)" from="/localisation/residuals" to="/bag/localisation/residuals"/>
  </node>

  <include if="$(arg stack)" file="$(dirname)/localisation.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="use_semantic_state" value="false"/>
  </include>

  <node if="$(eval record != '')" pkg="rosbag" type="record" name="recorder"
        args="--all --lz4 -O $(arg record)"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(dirname)/../rviz/sim.rviz"/>
</launch>
