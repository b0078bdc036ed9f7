<library path="lib/liborchard_map_nodelets">
  <class name="orchard_map/MapPublisher" type="orchard_map::MapPublisherNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Publishes the orchard map latched as visualization_msgs markers and its datum.</description>
  </class>
  <class name="orchard_map/FixToMap" type="orchard_map::FixToMapNodelet"
         base_class_type="nodelet::Nodelet">
    <description>GNSS fixes into the map frame through the datum: pose with covariance and an rviz trail.</description>
  </class>
</library>
