<!-- Extrinsic XYZ Euler angles in degrees: a free body carrying a hinge-ball-slide chain,
     bodies placed inside rotated <frame>s, with gravity and unnamed bodies/sites. -->
<mujoco model="extrinsic_xyz_mixed">
  <compiler angle="degree" eulerseq="XYZ"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler"/>
  <default>
    <geom contype="0" conaffinity="0" type="sphere" size="0.03"/>
  </default>
  <worldbody>
    <body name="carrier" pos="0 0 2" euler="5 10 15">
      <freejoint/>
      <inertial pos="0.01 0 0" mass="1" diaginertia="0.01 0.02 0.03" euler="30 0 60"/>
      <geom/>
      <frame euler="0 0 90" pos="0 0.1 0">
        <body pos="0 0 0.1" euler="40 -20 10">
          <joint type="hinge" axis="0 0 1" pos="0 0 -0.02"/>
          <geom size="0.02"/>
          <site pos="0.01 0.01 0" euler="90 90 0"/>
          <frame euler="-45 0 0">
            <body name="wrist" pos="0.05 0 0">
              <joint name="wrist_ball" type="ball"/>
              <geom size="0.015"/>
              <body name="finger" pos="0 0.03 0" euler="0 -89 0">
                <joint name="finger_slide" type="slide" axis="0 1 0"/>
                <geom size="0.01"/>
                <site name="fingertip" pos="0 0.02 0" euler="12 34 56"/>
              </body>
            </body>
          </frame>
        </body>
      </frame>
    </body>
  </worldbody>
</mujoco>
