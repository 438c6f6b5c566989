<?xml version="1.0"?>
<package format="3">
  <name>palpate</name>
  <version>0.1.0</version>
  <description>Haptic feedback for teleoperated surgical robots (dVRK) as a graph of DDS components.</description>
  <maintainer email="palpate@example.org">palpate developers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>cmake</buildtool_depend>
  <export>
    <build_type>cmake</build_type>
  </export>
</package>
