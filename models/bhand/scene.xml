<mujoco model="bhand scene">
  <!-- the hand alone, palm up above a floor, for the viewer -->
  <include file="bhand.xml"/>
  <statistic center="0 0 0.05" extent="0.3"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.05" pos="0 0 -0.1" rgba="0.5 0.5 0.55 1"/>
  </worldbody>
</mujoco>
