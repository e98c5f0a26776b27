<!-- A branching tree on world-fixed hinges with intrinsic zyz (classic) Euler placements in
     degrees, nested <frame>s, several sites per body and a rotated inertia on every body. -->
<mujoco model="intrinsic_zyz_branching">
  <compiler angle="degree" eulerseq="zyz"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="implicit"/>
  <default>
    <geom contype="0" conaffinity="0" type="box" size="0.02 0.03 0.04"/>
    <joint type="hinge" damping="0.05"/>
  </default>
  <worldbody>
    <frame pos="0 0 0.5" euler="30 60 -45">
      <body name="trunk" euler="10 20 30">
        <joint name="trunk_z" axis="0 0 1"/>
        <joint name="trunk_x" axis="1 0 0" pos="0 0 0.02"/>
        <inertial pos="0 0 0.05" mass="1" diaginertia="0.01 0.015 0.02" euler="45 30 15"/>
        <geom/>
        <body name="left" pos="0.1 0.05 0" euler="90 45 0">
          <joint name="left_j" axis="0 1 1" pos="0 -0.02 0"/>
          <inertial pos="0.02 0 0" mass="0.2" diaginertia="0.001 0.002 0.0015" euler="-30 80 10"/>
          <geom/>
          <site name="left_a" pos="0.03 0 0" euler="0 90 0"/>
          <site name="left_b" pos="0 0.03 0" euler="120 -60 30"/>
        </body>
        <frame pos="-0.1 0 0" euler="180 30 0">
          <body name="right" pos="0 0 0.05" euler="0 0 170">
            <joint name="right_j" axis="1 0 0"/>
            <joint name="right_s" type="slide" axis="0 0 1" range="-0.05 0.05" limited="true"/>
            <inertial pos="0 0.01 0" mass="0.3" diaginertia="0.002 0.003 0.004" euler="10 170 -20"/>
            <geom/>
            <site name="right_a" pos="0.01 0.02 0.03" euler="15 25 35"/>
          </body>
        </frame>
      </body>
    </frame>
  </worldbody>
  <actuator>
    <motor name="m_trunk" joint="trunk_z" ctrlrange="-2 2" ctrllimited="true"/>
    <motor name="m_right" joint="right_s" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
