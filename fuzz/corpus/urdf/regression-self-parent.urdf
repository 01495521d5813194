<?xml version="1.0"?>
<robot name="seed">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="slider"/>
  <link name="finger"/>
  <link name="float"/>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l1"/>
    <origin xyz="1 0 0" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="l2"/><child link="slider"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="prismatic">
    <parent link="l1"/><child link="finger"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>
    <mimic joint="j3" multiplier="-1" offset="0.01"/>
  </joint>
  <joint name="j5" type="floating">
    <parent link="slider"/><child link="float"/>
  </joint>
  <joint name="j6" type="fixed">
    <parent link="float"/><child link="tip"/><origin xyz="0 0 0.05"/>
  </joint>
</robot>
