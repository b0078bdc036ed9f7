<launch>
  <!-- The semantic level: indicators + the trained automaton's observer + the semantic
       supervisor (/semantic/state), and the OctoMap obstacle grid (/obstacle_grid/*).
       roslaunch launch/semantic.launch [map:=FILE] [model:=FILE] -->
  <arg name="map" default="$(dirname)/../maps/default_orchard.yaml"/>
  <arg name="model" default="$(dirname)/../src/orchard_semantic/config/semantic_model.yaml"/>
  <arg name="obstacle_grid" default="true"/>
  <arg name="observer" default="true"/>

  <node if="$(arg observer)" pkg="nodelet" type="nodelet" name="semantic" args="standalone orchard_semantic/Semantic"
        output="screen">
    <param name="map_file" value="$(arg map)"/>
    <param name="model_file" value="$(arg model)"/>
  </node>

  <node if="$(arg obstacle_grid)" pkg="nodelet" type="nodelet" name="obstacle_grid"
        args="standalone orchard_semantic/ObstacleGrid" output="screen"/>
</launch>
