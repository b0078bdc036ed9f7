<launch>
  <!-- The stack on a recorded bag (real or simulated): roslaunch launch/replay.launch bag:=BAG
       [rate:=1] [rviz:=false] [record:=OUT.bag]. Everything runs on the bag's /clock. -->
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default=""/>
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>

  <param name="/use_sim_time" value="true"/>

  <include file="$(dirname)/map.launch">
    <arg name="map" value="$(arg map)"/>
  </include>

  <node pkg="rosbag" type="play" name="player" required="true" output="screen"
        args="--clock --quiet -d 1 -r $(arg rate) $(arg bag)"/>

  <node if="$(eval record != '')" pkg="rosbag" type="record" name="recorder"
        args="--all --lz4 -O $(arg record)"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(dirname)/../rviz/sim.rviz"/>
</launch>
