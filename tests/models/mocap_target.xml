<!-- A mocap body (moved by a keyframe's mpos/mquat) carrying a welded child and a site,
     next to a hinge pendulum. -->
<mujoco model="mocap_target">
  <compiler angle="degree"/>
  <option gravity="0 0 -9.81"/>
  <default><geom contype="0" conaffinity="0" size="0.02"/></default>
  <worldbody>
    <body name="target" mocap="true" pos="0 0 1" euler="10 20 30">
      <geom type="box" size="0.02 0.02 0.02"/>
      <site name="target_site" pos="0.05 0 0" euler="0 45 0"/>
      <body name="marker" pos="0 0.1 0" euler="90 0 0"><geom/></body>
    </body>
    <body name="pendulum" pos="0 0 0.5">
      <joint name="swing" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3"/>
    </body>
  </worldbody>
  <keyframe>
    <key name="moved" qpos="0.5" mpos="0.3 -0.2 1.4" mquat="0.7071068 0 0.7071068 0"/>
  </keyframe>
</mujoco>
