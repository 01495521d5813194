<?xml version="1.0"?>
<!-- A small upper body for the IK examples (docs/ik.md) and tests: a torso on a yaw joint
     0.5 m above the root and two 6-DOF arms, l_ and r_ (shoulder yaw z and pitch y at
     (0, +-0.25, 0.4) in the torso, elbow pitch y 0.35 m further, a spherical wrist x-y-z
     0.3 m further), each ending in a fixed <side>_hand 8 cm along the last wrist axis (the
     hand's z). All joints bounded: torso +-1.5 rad, arms +-2.5 rad. 13 configuration values.
     The root link is called "floor", not "world". -->
<robot name="two_arm">
  <link name="floor"/>
  <link name="torso"/>
  <joint name="torso_yaw" type="revolute">
    <parent link="floor"/><child link="torso"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_link1"/>
  <joint name="l_j1" type="revolute">
    <parent link="torso"/><child link="l_link1"/>
    <origin xyz="0 0.25 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_link2"/>
  <joint name="l_j2" type="revolute">
    <parent link="l_link1"/><child link="l_link2"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_link3"/>
  <joint name="l_j3" type="revolute">
    <parent link="l_link2"/><child link="l_link3"/>
    <origin xyz="0.35 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_link4"/>
  <joint name="l_j4" type="revolute">
    <parent link="l_link3"/><child link="l_link4"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_link5"/>
  <joint name="l_j5" type="revolute">
    <parent link="l_link4"/><child link="l_link5"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_link6"/>
  <joint name="l_j6" type="revolute">
    <parent link="l_link5"/><child link="l_link6"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_hand"/>
  <joint name="l_hand_fixed" type="fixed">
    <parent link="l_link6"/><child link="l_hand"/>
    <origin xyz="0 0 0.08"/>
  </joint>
  <link name="r_link1"/>
  <joint name="r_j1" type="revolute">
    <parent link="torso"/><child link="r_link1"/>
    <origin xyz="0 -0.25 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="r_link2"/>
  <joint name="r_j2" type="revolute">
    <parent link="r_link1"/><child link="r_link2"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="r_link3"/>
  <joint name="r_j3" type="revolute">
    <parent link="r_link2"/><child link="r_link3"/>
    <origin xyz="0.35 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="r_link4"/>
  <joint name="r_j4" type="revolute">
    <parent link="r_link3"/><child link="r_link4"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="r_link5"/>
  <joint name="r_j5" type="revolute">
    <parent link="r_link4"/><child link="r_link5"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="r_link6"/>
  <joint name="r_j6" type="revolute">
    <parent link="r_link5"/><child link="r_link6"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="r_hand"/>
  <joint name="r_hand_fixed" type="fixed">
    <parent link="r_link6"/><child link="r_hand"/>
    <origin xyz="0 0 0.08"/>
  </joint>
</robot>
