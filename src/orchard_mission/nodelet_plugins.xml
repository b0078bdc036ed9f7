<library path="lib/liborchard_mission_nodelets">
  <class name="orchard_mission/Mission" type="orchard_mission::MissionNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Mission supervisor: the mission and its OMPL route, the rule tables, obstacle handling (avoid or halt), pure-pursuit tracking, the tool gate: /drive/command, /cmd_vel, /implement/sprayer, /mission/state, /mission/path, /diagnostics.</description>
  </class>
  <class name="orchard_mission/Watchdog" type="orchard_mission::WatchdogNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Watchdog of the mission supervisor (own process): no heartbeat -> stop and sprayer off.</description>
  </class>
</library>
