<?xml version="1.0"?>
<!-- kinetree's own test of the multi-DOF URDF joints: a planar base (x, y,
     heading) and a floating joint deep in the tree, beside a turret. -->
<robot name="mobile_base">
  <link name="odom"/>
  <link name="chassis">
    <inertial>
      <origin xyz="0.05 0 0.1" rpy="0 0 0.1"/>
      <mass value="12"/>
      <inertia ixx="0.4" ixy="0.01" ixz="0" iyy="0.5" iyz="0" izz="0.7"/>
    </inertial>
  </link>
  <link name="turret">
    <inertial>
      <origin xyz="0 0.02 0.05"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <link name="drone">
    <inertial>
      <origin xyz="0.01 0.01 -0.02"/>
      <mass value="0.8"/>
      <inertia ixx="0.003" ixy="0.0001" ixz="0" iyy="0.004" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="base_planar" type="planar">
    <parent link="odom"/><child link="chassis"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="turret_yaw" type="revolute">
    <parent link="chassis"/><child link="turret"/>
    <origin xyz="0.1 0 0.25" rpy="0 0.05 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="20" velocity="1"/>
  </joint>
  <joint name="drone_free" type="floating">
    <parent link="chassis"/><child link="drone"/>
    <origin xyz="-0.2 0 0.4" rpy="0.1 0.2 0.3"/>
  </joint>
</robot>
