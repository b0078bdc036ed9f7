<library path="lib/liborchard_semantic_nodelets">
  <class name="orchard_semantic/Semantic" type="orchard_semantic::SemanticNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Perception indicators per laser scan, the trained stochastic automaton's observer and the semantic supervisor against the map: /semantic/state, /semantic/indicators, /diagnostics.</description>
  </class>
  <class name="orchard_semantic/ObstacleGrid" type="orchard_semantic::ObstacleGridNodelet"
         base_class_type="nodelet::Nodelet">
    <description>OctoMap obstacle grid from laser and stereo in a rolling window around the tractor, ground removed: /obstacle_grid/occupied, /obstacle_grid/markers, /diagnostics.</description>
  </class>
</library>
