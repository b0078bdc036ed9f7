<library path="lib/liborchard_map_nodelets">
  <class name="orchard_map/MapPublisher" type="orchard_map::MapPublisherNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Publishes the orchard map latched as visualization_msgs markers and its datum.</description>
  </class>
</library>
