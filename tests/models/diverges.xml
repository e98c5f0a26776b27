<!-- A stiff spring integrated with far too large a step: blows up within a few steps. -->
<mujoco model="diverges">
  <option timestep="0.05" gravity="0 0 0" integrator="Euler"/>
  <worldbody>
    <body name="mass" pos="0 0 0">
      <joint name="spring" type="slide" axis="1 0 0" stiffness="20"/>
      <geom type="sphere" size="0.05" mass="0.01" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <keyframe><key name="stretched" qpos="0.1"/></keyframe>
</mujoco>
