<?xml version="1.0"?>
<!-- kinetree's own test robot for visuals: a two-joint arm whose links show
     every URDF visual geometry (box, cylinder, sphere, and the same wedge as
     STL, OBJ with MTL colours and COLLADA), materials named before and after
     their use, inline colours, and a collision layer of primitives. -->
<robot name="visual_arm">
  <material name="steel"><color rgba="0.6 0.62 0.66 1"/></material>
  <link name="base">
    <visual>
      <origin xyz="0 0 0.05"/>
      <geometry><box size="0.3 0.3 0.1"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05"/>
      <geometry><box size="0.3 0.3 0.1"/></geometry>
    </collision>
  </link>
  <link name="upper">
    <visual>
      <origin xyz="0 0 0.25"/>
      <geometry><cylinder radius="0.05" length="0.5"/></geometry>
      <material name="orange"/>
    </visual>
    <visual>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="inline"><color rgba="0.2 0.3 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.25"/>
      <geometry><cylinder radius="0.05" length="0.5"/></geometry>
    </collision>
  </link>
  <link name="fore">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://kinetree_test/meshes/wedge.dae" scale="2 2 2"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.15"/>
      <geometry><mesh filename="../meshes/wedge.obj" scale="2 2 2"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.3"/>
      <geometry><mesh filename="../meshes/wedge.stl" scale="2 2 2"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
</robot>
