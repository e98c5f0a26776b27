<!-- Nested hinge chain placed with intrinsic xyz Euler angles in degrees, rotated sites,
     <frame> elements and rotated inertial frames. -->
<mujoco model="nested_euler_degrees">
  <compiler angle="degree" eulerseq="xyz"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.8 1"/>
    <joint damping="0.01"/>
  </default>
  <worldbody>
    <site name="world_site" pos="0.1 0.2 0.3" euler="10 20 30"/>
    <body name="base" pos="0 0 1" euler="15 -30 45">
      <joint name="base_hinge" type="hinge" axis="0 0 1"/>
      <inertial pos="0.01 0.02 0.03" mass="1" diaginertia="0.01 0.02 0.03" euler="20 10 5"/>
      <geom type="box" size="0.05 0.1 0.02"/>
      <frame pos="0.1 0 0" euler="0 90 0">
        <body name="arm" pos="0 0.05 0" euler="30 0 -60">
          <joint name="arm_hinge" type="hinge" axis="1 1 0" pos="0 0 0.05"/>
          <inertial pos="0 0 0.1" mass="0.5" fullinertia="0.02 0.03 0.04 0.001 -0.002 0.003"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.02"/>
          <site name="arm_tip" pos="0 0 0.2" euler="45 45 45"/>
          <frame euler="90 0 0">
            <body name="hand" pos="0 0.1 0.2" euler="-10 70 25">
              <joint name="hand_hinge" type="hinge" axis="0 1 0" pos="0.01 0 0" ref="20"/>
              <joint name="hand_slide" type="slide" axis="0.3 0.4 0.5" ref="0.02"/>
              <geom type="sphere" size="0.03" mass="0.2"/>
              <site name="hand_site" pos="0.02 -0.01 0.03" euler="5 -80 170"/>
            </body>
          </frame>
        </body>
      </frame>
    </body>
  </worldbody>
  <actuator>
    <motor name="base_motor" joint="base_hinge" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="arm_motor" joint="arm_hinge" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
  <sensor>
    <framequat name="hand_quat" objtype="body" objname="hand"/>
    <jointpos name="arm_pos" joint="arm_hinge"/>
  </sensor>
  <keyframe>
    <key name="bent" qpos="0.3 -0.7 1.2 0.01" qvel="1 -2 3 0.1" ctrl="0.5 -0.5"/>
  </keyframe>
</mujoco>
