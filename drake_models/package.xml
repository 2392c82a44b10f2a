<?xml version="1.0"?>
<package format="2">
  <name>affordance_models</name>
  <version>0.1.0</version>
  <description>
    Model files of the affordance dual-arm station: a 7-DOF arm (iiwa14-like kinematics),
    a torso, a two-finger hand with compliant sphere pads, a WSG-50-like gripper, objects
    with ground-truth friction sidecars, and scenario YAML files.  Reference files as
    package://affordance_models/PATH.
  </description>
  <maintainer email="affordance@example.org">affordance contributors</maintainer>
  <license>BSD-3-Clause</license>
</package>
