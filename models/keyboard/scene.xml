<!--
  keyboard scene: the keyboard alone on a table, for viewing and for the model tests. The arm scene
  that plays it is built in code (sim/scenes/keyboard.py), which places the keyboard where the arm reaches.
-->
<mujoco model="keyboard scene">
  <include file="keyboard.xml"/>

  <statistic center="-0.08 -0.16 0" extent="0.5"/>

  <worldbody>
    <light pos="0 -0.2 1.0" dir="0 0 -1" directional="true"/>
    <!-- table top 3.5 cm below the key tops, under the keyboard's case -->
    <geom name="table_top" type="box" size="0.2 0.3 0.015" pos="-0.07 -0.16 -0.055" rgba="0.55 0.45 0.35 1"/>
  </worldbody>
</mujoco>
