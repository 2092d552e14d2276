<?xml version="1.0"?>
<!-- kinetree's own test robot: a branching tree with every URDF joint kind
     that moves in one axis, axes off the coordinate axes, origins with rpy,
     full inertia tensors with centers of mass off the origin, fixed joints
     whose links are merged, a massless link, multi-line tags and comments. -->
<robot name="branching_arm">
  <link name="base">
    <inertial>
      <origin xyz="0.01 -0.02 0.05" rpy="0.1 0 0.2"/>
      <mass value="4.0"/>
      <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.06" iyz="0.003" izz="0.04"/>
    </inertial>
  </link>
  <link name="shoulder">
    <inertial>
      <origin xyz="0 0.03 0.1" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.025" iyz="0.001" izz="0.01"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0.3 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0" iyy="0.03" iyz="0" izz="0.031"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.12 0.01 -0.01"/>
      <mass value="1.1"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0001" iyy="0.015" iyz="0" izz="0.016"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <mass value="0.4"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <!-- welded to the slider: its mass joins the slider's body -->
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.04"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <link name="tool_tip"/>
  <link name="camera_mount">
    <inertial>
      <origin xyz="0.02 0 0.01"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <link name="camera">
    <inertial>
      <mass value="0.15"/>
      <inertia ixx="0.00005" ixy="0.00001" ixz="0" iyy="0.00006" iyz="0" izz="0.00004"/>
    </inertial>
  </link>

  <joint name="shoulder_yaw" type="revolute">
    <parent link="base"/>
    <child link="shoulder"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2"/>
  </joint>
  <joint
      name="shoulder_pitch"
      type="revolute">
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <origin xyz="0 0.05 0.15" rpy="0.2 -0.1 0.05"/>
    <!-- not a unit vector, and off the coordinate axes -->
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-1.8" upper="1.8" effort="60" velocity="2"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0.267261 0.534522 0.801784"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="forearm"/>
    <child link="slider"/>
    <origin xyz="0.25 0 0" rpy="0.4 0.2 -0.3"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.12" effort="40" velocity="0.5"/>
  </joint>
  <joint name="tool_weld" type="fixed">
    <parent link="slider"/>
    <child link="tool"/>
    <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <joint name="tip_weld" type="fixed">
    <parent link="tool"/>
    <child link="tool_tip"/>
    <origin xyz="0 0 0.09"/>
  </joint>
  <!-- a second branch from the shoulder -->
  <joint name="mount_weld" type="fixed">
    <parent link="shoulder"/>
    <child link="camera_mount"/>
    <origin xyz="-0.05 0 0.2" rpy="0 0.5 3.14159"/>
  </joint>
  <joint name="camera_tilt" type="revolute">
    <parent link="camera_mount"/>
    <child link="camera"/>
    <origin xyz="0.03 0 0.02"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.9" upper="1.2" effort="5" velocity="3"/>
  </joint>
</robot>
