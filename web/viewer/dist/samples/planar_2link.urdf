<?xml version="1.0"?>
<!-- The lecture's planar 2-link arm (l1 = l2 = 1 m): pins about z at the base and at the elbow.
     Identical to the server's built-in sample planar_2link, so registering this file returns
     the same content-addressed skeleton id. -->
<robot name="planar_2link">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="tip"/>
  <joint name="theta1" type="continuous">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="theta2" type="continuous">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="tip" type="fixed">
    <parent link="link2"/><child link="tip"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
