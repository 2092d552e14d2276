<!-- Included by arm_classes.xml: two fingers of class "finger". -->
<mujoco>
  <body name="finger_a" childclass="finger" pos="0.04 0.015 0">
    <joint name="finger_a_slide"/>
    <geom pos="0 0 0.03"/>
  </body>
  <body name="finger_b" childclass="finger" pos="0.04 -0.015 0" quat="0 0 0 1">
    <joint name="finger_b_slide"/>
    <geom pos="0 0 0.03" mass="0.02"/>
  </body>
</mujoco>
