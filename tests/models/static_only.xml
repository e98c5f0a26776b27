<mujoco model="static_only">
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body name="fixed" pos="0 0 1"><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody>
</mujoco>
