<!-- kinetree's own MJCF test creature: a free root, ball and hinge joints,
     geoms of several shapes giving the inertia, a nameless body, and the
     legacy compiler settings (radians, inertia from geoms everywhere). -->
<mujoco model="free_creature">
  <compiler angle="radian" inertiafromgeom="true"/>
  <default>
    <geom type="capsule" size="0.04" density="1000"/>
    <joint type="hinge" range="-1 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="torso" pos="0 0 0.7" euler="0 0.2 0">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.1 0.05"/>
      <geom type="sphere" pos="0.25 0 0.05" size="0.07"/>
      <body name="left_leg" pos="0.15 0.12 -0.05">
        <joint name="left_hip" type="ball" range="0 1.2"/>
        <geom fromto="0 0 0 0 0.05 -0.3"/>
        <body name="left_shin" pos="0 0.05 -0.3">
          <joint name="left_knee" axis="1 0 0" range="-2 0"/>
          <geom fromto="0 0 0 0 0 -0.25" size="0.03"/>
        </body>
      </body>
      <body name="right_leg" pos="0.15 -0.12 -0.05" axisangle="0 0 1 0.3">
        <joint name="right_hip" type="ball" range="0 1.2"/>
        <geom fromto="0 0 0 0 -0.05 -0.3"/>
        <body pos="0 -0.05 -0.3">
          <joint name="right_knee" axis="1 0 0" range="-2 0"/>
          <geom type="cylinder" fromto="0 0 0 0 0 -0.25" size="0.03"/>
          <body name="right_foot" pos="0 0 -0.25">
            <joint name="right_ankle" axis="0 1 0"/>
            <geom type="box" size="0.06 0.03 0.01" pos="0.03 0 0"/>
          </body>
        </body>
      </body>
      <body name="tail" pos="-0.2 0 0">
        <joint name="tail_yaw" axis="0 0 1"/>
        <joint name="tail_pitch" axis="0 1 0"/>
        <geom fromto="0 0 0 -0.3 0 0.1" size="0.02"/>
      </body>
    </body>
  </worldbody>
</mujoco>
