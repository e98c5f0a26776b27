<!--
  X-configuration quadrotor (~0.77 kg) with a two-axis camera gimbal.

  Airframe parameters from the AscTec Hummingbird model of RotorS (ethz-asl/rotors_simulator,
  rotors_description/urdf/hummingbird.xacro), arms turned from "+" to "X"; gimbal and camera
  are this project's own. Every number and its derivation: README.md. Made for MuJoCo 4.0.1.

  Frames: body x forward, y left, z up (FLU). Rotors numbered counter-clockwise seen from
  above, starting front-left: rotor1 front-left (+45 deg), rotor2 rear-left (+135 deg),
  rotor3 rear-right (-135 deg), rotor4 front-right (-45 deg). Rotors 1 and 3 spin clockwise
  seen from above (reaction torque on the body +z), rotors 2 and 4 counter-clockwise (-z):
  the PX4 "Quad X" spin pattern.
-->
<mujoco model="quadrotor">
  <compiler angle="degree" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast" density="0" viscosity="0"/>

  <default>
    <default class="quadrotor">
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
        <default class="prop">
          <geom type="cylinder" size="0.1 0.002" rgba="0.2 0.2 0.2 0.35"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3" density="0" condim="3" friction="0.8 0.01 0.001"/>
      </default>
      <!-- Thrust along the rotor site z plus the reaction (yaw) torque k_yaw * thrust. -->
      <default class="rotor">
        <motor ctrlrange="0 6.0"/>
        <default class="rotor_cw">
          <motor gear="0 0 1 0 0 0.016"/>
        </default>
        <default class="rotor_ccw">
          <motor gear="0 0 1 0 0 -0.016"/>
        </default>
      </default>
      <default class="gimbal">
        <joint type="hinge" armature="1e-5" damping="1e-5"/>
        <position kp="0.02" dampratio="1" forcerange="-0.05 0.05"/>
      </default>
      <site group="4" size="0.01" rgba="1 0.3 0.3 1"/>
    </default>
  </default>

  <asset>
    <material name="frame" rgba="0.15 0.15 0.17 1"/>
    <material name="arm_front" rgba="0.85 0.2 0.15 1"/>
    <material name="arm_rear" rgba="0.25 0.25 0.28 1"/>
    <material name="gimbal" rgba="0.55 0.57 0.6 1"/>
    <material name="lens" rgba="0.05 0.1 0.3 1"/>
  </asset>

  <worldbody>
    <body name="quadrotor" pos="0 0 1" childclass="quadrotor">
      <freejoint name="root"/>
      <!--
        Airframe + 4 rotors lumped (0.68 + 4 x 0.009 kg); inertia = RotorS body inertia plus
        the rotors as point masses. The centre of mass is moved 3.7 mm aft (battery placement)
        so that the whole vehicle, gimbal included, has its centre of mass on the body z axis
        through the rotor centroid: equal thrusts then give zero torque.
      -->
      <inertial pos="-0.0037019473311614 0 0" mass="0.716" diaginertia="0.00752 0.00752 0.01304"/>

      <geom name="hull" class="visual" type="box" size="0.05 0.05 0.03" material="frame"/>
      <geom name="arm1" class="visual" type="capsule" size="0.008" fromto="0 0 0 0.120208 0.120208 0" material="arm_front"/>
      <geom name="arm2" class="visual" type="capsule" size="0.008" fromto="0 0 0 -0.120208 0.120208 0" material="arm_rear"/>
      <geom name="arm3" class="visual" type="capsule" size="0.008" fromto="0 0 0 -0.120208 -0.120208 0" material="arm_rear"/>
      <geom name="arm4" class="visual" type="capsule" size="0.008" fromto="0 0 0 0.120208 -0.120208 0" material="arm_front"/>
      <geom name="prop1" class="prop" pos="0.120208 0.120208 0.01"/>
      <geom name="prop2" class="prop" pos="-0.120208 0.120208 0.01"/>
      <geom name="prop3" class="prop" pos="-0.120208 -0.120208 0.01"/>
      <geom name="prop4" class="prop" pos="0.120208 -0.120208 0.01"/>

      <geom name="hull_collision" class="collision" type="box" size="0.05 0.05 0.03"/>
      <geom name="leg1" class="collision" type="capsule" size="0.005" fromto="0.05 0.05 -0.02 0.08 0.08 -0.13"/>
      <geom name="leg2" class="collision" type="capsule" size="0.005" fromto="-0.05 0.05 -0.02 -0.08 0.08 -0.13"/>
      <geom name="leg3" class="collision" type="capsule" size="0.005" fromto="-0.05 -0.05 -0.02 -0.08 -0.08 -0.13"/>
      <geom name="leg4" class="collision" type="capsule" size="0.005" fromto="0.05 -0.05 -0.02 0.08 -0.08 -0.13"/>

      <!-- Thrust points: 0.17 m arms at +-45 deg, 0.01 m above the arms (RotorS). -->
      <site name="rotor1" pos="0.120208 0.120208 0.01"/>
      <site name="rotor2" pos="-0.120208 0.120208 0.01"/>
      <site name="rotor3" pos="-0.120208 -0.120208 0.01"/>
      <site name="rotor4" pos="0.120208 -0.120208 0.01"/>
      <site name="imu" pos="0 0 0"/>

      <!-- Gimbal mount under the nose, tilted 15 deg nose-down about body y. -->
      <body name="gimbal_yaw" pos="0.06 0 -0.04" quat="0.9914448613738104 0 0.13052619222005157 0">
        <joint name="gimbal_yaw" class="gimbal" axis="0 0 1"/>
        <inertial pos="0 0 -0.015" mass="0.02" diaginertia="4e-6 4e-6 2e-6"/>
        <geom name="yaw_motor" class="visual" type="cylinder" size="0.012 0.006" material="gimbal"/>
        <geom name="yaw_bracket" class="visual" type="box" pos="0 0 -0.02" size="0.004 0.02 0.018" material="gimbal"/>
        <site name="gimbal_mount" pos="0 0 0"/>
        <!-- Camera head 35 mm down the yaw axis, set 20 deg further down at zero pitch. -->
        <body name="gimbal_pitch" pos="0 0 -0.035" quat="0.984807753012208 0 0.17364817766693033 0">
          <joint name="gimbal_pitch" class="gimbal" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="0.03" diaginertia="3.1e-6 3.8e-6 3.8e-6"/>
          <geom name="camera_housing" class="visual" type="box" size="0.015 0.0125 0.0125" material="gimbal"/>
          <geom name="camera_lens" class="visual" type="cylinder" size="0.007 0.004" pos="0.017 0 0" zaxis="1 0 0" material="lens"/>
          <!--
            Camera frame (MuJoCo/OpenGL convention): x right, y up, looking along -z; here -z
            points along the head's +x. The site and the camera share this frame.
          -->
          <site name="camera" pos="0.021 0 0" xyaxes="0 -1 0 0 0 1"/>
          <camera name="camera" pos="0.021 0 0" xyaxes="0 -1 0 0 0 1" fovy="70"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" class="rotor_cw" site="rotor1"/>
    <motor name="motor2" class="rotor_ccw" site="rotor2"/>
    <motor name="motor3" class="rotor_cw" site="rotor3"/>
    <motor name="motor4" class="rotor_ccw" site="rotor4"/>
    <position name="gimbal_yaw_servo" class="gimbal" joint="gimbal_yaw" ctrlrange="-3.14159 3.14159"/>
    <position name="gimbal_pitch_servo" class="gimbal" joint="gimbal_pitch" ctrlrange="-1.5708 0.5236"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <framequat name="body_quat" objtype="xbody" objname="quadrotor"/>
    <framepos name="body_pos" objtype="xbody" objname="quadrotor"/>
    <framelinvel name="body_linvel" objtype="xbody" objname="quadrotor"/>
    <framequat name="camera_quat" objtype="site" objname="camera"/>
    <framepos name="camera_pos" objtype="site" objname="camera"/>
    <jointpos name="gimbal_yaw_angle" joint="gimbal_yaw"/>
    <jointpos name="gimbal_pitch_angle" joint="gimbal_pitch"/>
  </sensor>

  <!--
    hover: 1 m up, level, at rest; each rotor carries m g / 4 = 0.766 kg * 9.81 m/s^2 / 4.
    qpos = (x y z, qw qx qy qz, gimbal_yaw, gimbal_pitch); ctrl = (motor1..4 N, servos rad).
  -->
  <keyframe>
    <key name="hover" qpos="0 0 1 1 0 0 0 0 0" ctrl="1.878615 1.878615 1.878615 1.878615 0 0"/>
  </keyframe>
</mujoco>
