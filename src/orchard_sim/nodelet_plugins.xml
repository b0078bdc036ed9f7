<library path="lib/liborchard_sim_nodelets">
  <class name="orchard_sim/Simulator" type="orchard_sim::SimulatorNodelet"
         base_class_type="nodelet::Nodelet">
    <description>The simulated orchard: sensor topics as the real drivers publish them, ground truth, labels, faults, /clock and tf; open or closed loop.</description>
  </class>
</library>
