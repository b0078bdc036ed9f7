<launch>
  <!-- scripts/demo's run: the simulated orchard and the stack that exists, recorded. -->
  <arg name="scenario" default="$(dirname)/../scenarios/default.yaml"/>
  <arg name="seed" default="-1"/>
  <arg name="realtime_factor" default="4.0"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default=""/>
  <arg name="record_args" default="--all"/>

  <include file="$(dirname)/sim.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="realtime_factor" value="$(arg realtime_factor)"/>
    <arg name="shutdown_when_finished" value="true"/>
    <arg name="wait_for_subscriber" value="$(eval record != '')"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>

  <node if="$(eval record != '')" pkg="rosbag" type="record" name="recorder"
        args="$(arg record_args) --lz4 -O $(arg record)"/>
</launch>
