<!--
  Torque-free rigid box with three distinct principal moments of inertia.

  A uniform 1 kg box of 0.30 x 0.20 x 0.10 m, in zero gravity, with no contacts. Its body
  frame is its principal frame: body x is the minor axis (I1), y the intermediate (I2) and
  z the major axis (I3). The keyframes spin it about each axis at 1 rev/s; the spin about the
  intermediate axis carries a small perturbation and shows the Dzhanibekov (tennis-racket)
  flip about every 4.8 s. See README.md. Made for MuJoCo 4.0.1.
-->
<mujoco model="free_body">
  <compiler angle="degree" autolimits="true"/>

  <!-- Euler is MuJoCo's default integrator; see README.md for its energy drift and RK4. -->
  <option timestep="0.001" gravity="0 0 0" density="0" viscosity="0"/>

  <default>
    <default class="free_body">
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="marker">
        <site type="capsule" size="0.004" group="2"/>
      </default>
      <site group="4" size="0.01"/>
    </default>
  </default>

  <asset>
    <material name="box" rgba="0.85 0.65 0.25 1"/>
  </asset>

  <worldbody>
    <body name="box" childclass="free_body">
      <freejoint name="root"/>
      <!-- Uniform box: I = m/12 (b^2 + c^2), m/12 (a^2 + c^2), m/12 (a^2 + b^2). -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.004166666666666667 0.008333333333333333 0.010833333333333334"/>
      <geom name="box" class="visual" type="box" size="0.15 0.1 0.05" material="box"/>
      <site name="imu" pos="0 0 0"/>
      <!-- A site off the centre and rotated, to exercise site_xpos / site_xmat. -->
      <site name="imu_tilted" pos="0.1 0.05 0.03" euler="30 -20 45"/>
      <!-- Principal-axis markers (x red = minor, y green = intermediate, z blue = major). -->
      <site name="axis_minor" class="marker" fromto="0.15 0 0 0.22 0 0" rgba="0.9 0.1 0.1 1"/>
      <site name="axis_intermediate" class="marker" fromto="0 0.1 0 0 0.17 0" rgba="0.1 0.8 0.1 1"/>
      <site name="axis_major" class="marker" fromto="0 0 0.05 0 0 0.12" rgba="0.1 0.2 0.9 1"/>
    </body>
  </worldbody>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <framequat name="body_quat" objtype="xbody" objname="box"/>
    <framequat name="tilted_quat" objtype="site" objname="imu_tilted"/>
  </sensor>

  <!--
    qpos = (x y z, qw qx qy qz); qvel = (vx vy vz world, wx wy wz BODY frame), rad/s.
    spin_intermediate is first so that it is the default demo.
  -->
  <keyframe>
    <key name="spin_intermediate" qpos="0 0 0 1 0 0 0" qvel="0 0 0 0.02 6.283185307179586 0.02"/>
    <key name="spin_minor" qpos="0 0 0 1 0 0 0" qvel="0 0 0 6.283185307179586 0.02 0.02"/>
    <key name="spin_major" qpos="0 0 0 1 0 0 0" qvel="0 0 0 0.02 0.02 6.283185307179586"/>
  </keyframe>
</mujoco>
