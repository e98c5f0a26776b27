<!-- Constraints on every step: a box resting on the ground (contacts), a limited hinge
     driven into its stops, a ball pendulum on it, and a free body held by a connect
     equality; rotated sites and an offset, rotated inertia. The RK4 stages of such steps
     depend on the constraint solver's warm start, which the harness keeps. -->
<mujoco model="grounded_contacts">
  <option timestep="0.002"/>
  <worldbody>
    <geom type="plane" size="3 3 0.1"/>
    <body name="box" pos="0 0 0.051" euler="0 0 30">
      <freejoint name="box_free"/>
      <geom type="box" size="0.2 0.1 0.05"/>
      <site name="box_corner" pos="0.2 0.1 0.05" euler="10 20 30"/>
    </body>
    <body name="arm" pos="1 0 0.5">
      <joint name="hinge" axis="0 1 0" range="-15 15"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" contype="0" conaffinity="0"/>
      <body name="bob" pos="0.3 0 0">
        <joint name="ball" type="ball"/>
        <inertial pos="0.01 0 -0.2" quat="0.9 0.1 0.3 0.2" mass="0.3"
                  diaginertia="0.002 0.003 0.004"/>
        <geom type="sphere" size="0.03" pos="0 0 -0.2" contype="0" conaffinity="0"/>
        <site name="bob_tip" pos="0 0 -0.23" quat="0.5 0.5 0.5 0.5"/>
      </body>
    </body>
    <body name="held" pos="-1 0 0.5">
      <freejoint name="held_free"/>
      <geom type="box" size="0.05 0.08 0.1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <equality>
    <connect body1="held" body2="world" anchor="0 0 0.1"/>
  </equality>
  <actuator>
    <motor joint="hinge" gear="2" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
