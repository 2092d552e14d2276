<?xml version="1.0"?>
<!-- kinetree's own test hand: mimic joints with multipliers and offsets, a
     chain of mimics resolved to its first source, and a mimic naming a joint
     the file does not have (independent, as urdfdom and Pinocchio read it). -->
<robot name="gripper_mimic">
  <link name="palm">
    <inertial><mass value="0.6"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="wrist">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.3"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0002"/></inertial>
  </link>
  <link name="left_finger">
    <inertial><origin xyz="0 0.01 0.03"/><mass value="0.05"/><inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.000005"/></inertial>
  </link>
  <link name="right_finger">
    <inertial><origin xyz="0 -0.01 0.03"/><mass value="0.05"/><inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.000005"/></inertial>
  </link>
  <link name="left_tip">
    <inertial><origin xyz="0 0 0.01"/><mass value="0.02"/><inertia ixx="0.000002" ixy="0" ixz="0" iyy="0.000002" iyz="0" izz="0.000001"/></inertial>
  </link>
  <link name="thumb">
    <inertial><mass value="0.03"/><inertia ixx="0.000003" ixy="0" ixz="0" iyy="0.000003" iyz="0" izz="0.000001"/></inertial>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="palm"/><child link="wrist"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/>
  </joint>
  <joint name="left_slide" type="prismatic">
    <parent link="wrist"/><child link="left_finger"/>
    <origin xyz="0 0.02 0.04"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <joint name="right_slide" type="prismatic">
    <parent link="wrist"/><child link="right_finger"/>
    <origin xyz="0 -0.02 0.04"/><axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="0.01" effort="20" velocity="0.2"/>
    <mimic joint="left_slide" multiplier="-1.0" offset="0.005"/>
  </joint>
  <joint name="left_tip_bend" type="revolute">
    <parent link="left_finger"/><child link="left_tip"/>
    <origin xyz="0 0 0.06" rpy="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="2" velocity="2"/>
    <!-- a mimic of a mimic: resolves to left_slide (×-20 after ×-1, + offsets) -->
    <mimic joint="right_slide" multiplier="20" offset="0.1"/>
  </joint>
  <joint name="thumb_flex" type="revolute">
    <parent link="wrist"/><child link="thumb"/>
    <origin xyz="0.03 0 0.03" rpy="0 0 0.7"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="1.5" effort="2" velocity="2"/>
    <!-- the source is missing from the file: thumb_flex moves independently -->
    <mimic joint="thumb_driver" multiplier="2"/>
  </joint>
</robot>
