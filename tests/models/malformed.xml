<mujoco model="malformed">
  <worldbody>
    <body name="b">
      <joint type="hinge" axis="0 0 1" bogus="1"/>
      <geom type="sphere" size="0.1"/>
    </body>
  </worldbody>
</mujoco>
