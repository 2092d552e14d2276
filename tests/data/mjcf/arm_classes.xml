<!-- kinetree's own MJCF test arm: nested default classes and childclass,
     every orientation form (quat, axisangle, euler with a non-default
     sequence, xyaxes, zaxis), hinge, slide and ball joints, two joints in one
     body, armature, inertia from every geom shape and from explicit
     diagonal and full inertials, and an <include>. -->
<mujoco model="arm_classes">
  <compiler angle="degree" eulerseq="zyx"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.1" armature="0.01"/>
    <geom density="800"/>
    <default class="link">
      <geom type="capsule" size="0.03"/>
      <joint type="hinge" axis="0 1 0" range="-120 120" armature="0.02"/>
      <default class="finger">
        <joint type="slide" axis="1 0 0" range="0 0.04" armature="0.005"/>
        <geom type="box" size="0.01 0.01 0.03"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.1" quat="0.9659258 0 0 0.2588190">
      <inertial pos="0 0 0.02" mass="3" diaginertia="0.02 0.02 0.03"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1" armature="0.05"/>
      <body name="upper" childclass="link" pos="0 0 0.12" axisangle="1 0 0 20">
        <joint name="shoulder"/>
        <geom fromto="0 0 0 0 0 0.3"/>
        <body name="lower" pos="0 0 0.3" euler="10 20 30">
          <joint name="elbow" axis="0 1 1"/>
          <joint name="elbow_twist" axis="0 0 1" range="-90 90"/>
          <geom type="cylinder" fromto="0 0 0 0.25 0 0" size="0.025"/>
          <geom type="sphere" pos="0.25 0 0" size="0.035"/>
          <body name="wrist" pos="0.27 0 0" xyaxes="0 1 0 -1 0 0">
            <joint name="wrist_ball" type="ball" range="0 60"/>
            <geom type="ellipsoid" size="0.03 0.02 0.015" density="1200"/>
            <include file="_hand.xml"/>
          </body>
        </body>
      </body>
      <body name="counterweight" pos="-0.1 0 0.05" zaxis="0 1 1">
        <joint name="weight_slide" type="slide" axis="0 0 1" range="-0.05 0.05"/>
        <inertial pos="0.01 0 0" mass="0.7" fullinertia="0.004 0.005 0.006 0.0003 -0.0002 0.0001"/>
      </body>
    </body>
  </worldbody>
</mujoco>
