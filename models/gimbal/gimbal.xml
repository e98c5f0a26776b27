<!--
  A physical ZYX gimbal: three nested rings on hinge joints about z, y and x.

  outer (hinge "yaw" about z) -> middle (hinge "pitch" about y) -> inner (hinge "roll" about x),
  all centred on one point, with a pointer payload in the inner ring. The bodies are nested
  with identity pos/quat at zero angles, so the orientation of "inner" relative to the base
  (the world here) is R = Rz(yaw) Ry(pitch) Rx(roll): the joint angles ARE the intrinsic ZYX
  Euler angles (yaw, pitch, roll). At pitch = +-90 deg the roll axis lies along the yaw axis:
  gimbal lock. Zero gravity, so the servos only have to hold the pose. See README.md.
  Made for MuJoCo 4.0.1.
-->
<mujoco model="gimbal">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast" gravity="0 0 0" density="0" viscosity="0"/>

  <default>
    <default class="gimbal">
      <joint type="hinge" armature="0.001" damping="0.002"/>
      <position kp="2" dampratio="1" ctrlrange="-3.14159 3.14159"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <site group="4" size="0.01"/>
    </default>
  </default>

  <asset>
    <!-- Tori in their xy-plane (axis z); radii 0.20, 0.16, 0.12 m, tube radius 0.006 m. -->
    <mesh name="ring_outer" builtin="supertorus" params="48 0.03 1 1" scale="0.2 0.2 0.2"/>
    <mesh name="ring_middle" builtin="supertorus" params="48 0.0375 1 1" scale="0.16 0.16 0.16"/>
    <mesh name="ring_inner" builtin="supertorus" params="48 0.05 1 1" scale="0.12 0.12 0.12"/>
    <material name="stand" rgba="0.3 0.3 0.33 1"/>
    <material name="outer" rgba="0.85 0.25 0.2 1"/>
    <material name="middle" rgba="0.2 0.7 0.3 1"/>
    <material name="inner" rgba="0.2 0.35 0.85 1"/>
    <material name="payload" rgba="0.9 0.85 0.8 1"/>
  </asset>

  <worldbody>
    <!-- Base: a fork holding the outer ring's yaw pivots (top and bottom). -->
    <geom name="stand_post" class="visual" type="cylinder" size="0.012 0.17" pos="0 0 0.17" material="stand"/>
    <geom name="stand_foot" class="visual" type="cylinder" size="0.12 0.01" pos="0 0 0.01" material="stand"/>
    <geom name="stand_fork" class="visual" type="capsule" size="0.008" fromto="0 0 0.34 -0.24 0 0.34" material="stand"/>
    <geom name="stand_arm" class="visual" type="capsule" size="0.008" fromto="-0.24 0 0.34 -0.24 0 0.76" material="stand"/>
    <geom name="stand_top" class="visual" type="capsule" size="0.008" fromto="-0.24 0 0.76 0 0 0.76" material="stand"/>
    <site name="base" pos="0 0 0.55"/>

    <!-- Outer ring: turns about world z (yaw); it lies in its yz-plane, pivots at +-z. -->
    <body name="outer" pos="0 0 0.55" childclass="gimbal">
      <joint name="yaw" axis="0 0 1"/>
      <!-- Thin ring m = 0.3 kg, r = 0.2 m, normal x: I = (m r^2, m r^2 / 2, m r^2 / 2). -->
      <inertial pos="0 0 0" mass="0.3" diaginertia="0.012 0.006 0.006"/>
      <geom name="outer_ring" class="visual" type="mesh" mesh="ring_outer" zaxis="1 0 0" material="outer"/>
      <geom name="yaw_pivot" class="visual" type="capsule" size="0.006" fromto="0 0 0.19 0 0 0.21" material="stand"/>
      <site name="outer_frame"/>

      <!-- Middle ring: turns about the outer ring's y (pitch); lies in its xy-plane. -->
      <body name="middle">
        <joint name="pitch" axis="0 1 0"/>
        <!-- m = 0.2 kg, r = 0.16 m, normal z. -->
        <inertial pos="0 0 0" mass="0.2" diaginertia="0.00256 0.00256 0.00512"/>
        <geom name="middle_ring" class="visual" type="mesh" mesh="ring_middle" material="middle"/>
        <geom name="pitch_pivots" class="visual" type="capsule" size="0.005" fromto="0 -0.2 0 0 0.2 0" material="middle"/>
        <site name="middle_frame"/>

        <!-- Inner ring: turns about the middle ring's x (roll); lies in its xz-plane. -->
        <body name="inner">
          <joint name="roll" axis="1 0 0"/>
          <!--
            Ring m = 0.1 kg, r = 0.12 m, normal y, plus a 0.2 kg payload box
            0.10 x 0.05 x 0.05 m: I = (0.00072 + 8.3e-5, 0.00144 + 2.1e-4, 0.00072 + 2.1e-4).
          -->
          <inertial pos="0 0 0" mass="0.3" diaginertia="0.000803 0.00165 0.00093"/>
          <geom name="inner_ring" class="visual" type="mesh" mesh="ring_inner" zaxis="0 1 0" material="inner"/>
          <geom name="roll_pivots" class="visual" type="capsule" size="0.004" fromto="-0.16 0 0 0.16 0 0" material="inner"/>
          <geom name="payload" class="visual" type="box" size="0.05 0.025 0.025" material="payload"/>
          <!-- Pointer along inner x (the roll axis) and a fin along inner z, so roll shows. -->
          <geom name="pointer" class="visual" type="capsule" size="0.006" fromto="0.05 0 0 0.1 0 0" rgba="0.9 0.1 0.1 1"/>
          <geom name="fin" class="visual" type="box" size="0.02 0.003 0.02" pos="-0.02 0 0.045" rgba="0.1 0.2 0.9 1"/>
          <site name="payload" pos="0 0 0"/>
          <site name="pointer_tip" pos="0.1 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="yaw_servo" class="gimbal" joint="yaw"/>
    <position name="pitch_servo" class="gimbal" joint="pitch"/>
    <position name="roll_servo" class="gimbal" joint="roll"/>
  </actuator>

  <sensor>
    <jointpos name="yaw_angle" joint="yaw"/>
    <jointpos name="pitch_angle" joint="pitch"/>
    <jointpos name="roll_angle" joint="roll"/>
    <framequat name="payload_quat" objtype="site" objname="payload"/>
    <framequat name="inner_quat" objtype="xbody" objname="inner"/>
  </sensor>

  <!-- qpos = ctrl = (yaw, pitch, roll) in rad. -->
  <keyframe>
    <key name="level" qpos="0 0 0" ctrl="0 0 0"/>
    <key name="locked" qpos="0 1.5707963267948966 0" ctrl="0 1.5707963267948966 0"/>
    <key name="tilted" qpos="0.6 -0.4 0.9" ctrl="0.6 -0.4 0.9"/>
  </keyframe>
</mujoco>
