<!-- Extrinsic ZYX Euler angles in radians, a free root with ball joints (one limited),
     slide joints and orientations given as axisangle, xyaxes, zaxis and quat. Zero gravity. -->
<mujoco model="extrinsic_radians_ball">
  <compiler angle="radian" eulerseq="ZYX"/>
  <option timestep="0.001" gravity="0 0 0" integrator="implicitfast"/>
  <default>
    <geom contype="0" conaffinity="0" size="0.03"/>
  </default>
  <worldbody>
    <body name="root" pos="0.5 -0.2 1" euler="0.3 -1.1 2.0">
      <freejoint name="root_free"/>
      <geom type="box" size="0.1 0.06 0.03" mass="2"/>
      <site name="imu" pos="0.02 0.01 -0.01" axisangle="1 2 3 0.7"/>
      <body name="link1" pos="0.1 0 0" xyaxes="0 1 0 -1 0 0">
        <joint name="ball1" type="ball" pos="-0.02 0 0"/>
        <inertial pos="0.05 0 0" mass="0.3" diaginertia="0.001 0.002 0.0025"
                  quat="0.8 0.2 -0.3 0.4"/>
        <geom type="capsule" fromto="0 0 0 0.1 0 0"/>
        <body name="link2" pos="0.1 0 0" zaxis="1 1 1">
          <joint name="ball2" type="ball" range="0 1.2" limited="true"/>
          <geom type="sphere" mass="0.1"/>
          <site name="tip" pos="0 0 0.05" euler="1.5707963267948966 0.2 -0.4"/>
          <body name="slider" pos="0 0.05 0" quat="0.5 0.5 -0.5 0.5">
            <joint name="slide1" type="slide" axis="1 0 0"/>
            <joint name="slide2" type="slide" axis="0 0 1" pos="0.01 0.02 0.03"/>
            <geom type="box" size="0.01 0.02 0.03" mass="0.05"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <framepos name="tip_pos" objtype="site" objname="tip"/>
  </sensor>
  <keyframe>
    <key name="tumble" qpos="0.5 -0.2 1 0.9 0.1 -0.3 0.2  0.8 0 0.6 0  0.96 0.28 0 0  0.01 -0.02"
         qvel="0.1 0 -0.2  1 -2 0.5  0.3 0.2 -0.1  -0.5 0.4 0.2  0.1 -0.1"/>
  </keyframe>
</mujoco>
