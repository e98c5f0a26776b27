<mujoco model="free_body scene">
  <include file="free_body.xml"/>

  <statistic center="0 0 0" extent="0.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="130" elevation="-20"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
  </asset>

  <!-- Light only: the body floats in vacuum, there is no floor to hit. -->
  <worldbody>
    <light name="sun" pos="0 0 2" dir="0 0 -1" directional="true"/>
  </worldbody>
</mujoco>
