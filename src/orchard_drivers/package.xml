<?xml version="1.0"?>
<package format="2">
  <name>orchard_drivers</name>
  <version>0.1.0</version>
  <description>Sensor drivers of the tractor. For now the ROS-free protocol core: the SICK LMS-200 serial telegram codec (CRC-16, start-up dialogue requests, streaming decoder, measured-value reply 0xB0, sensor-side encoder for emulation) and an NMEA 0183 parser and writer (GGA, RMC, GST, VTG, HDT, streaming line splitter).</description>
  <maintainer email="dev@orchard-supervisor.invalid">Orchard Supervisor developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <test_depend>gtest</test_depend>
</package>
