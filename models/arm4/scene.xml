<!--
  arm4 scene: the arm mounted on a fixed iCub-sized torso, a floor, lights and the left eye camera.
  The torso, head and stand are static (world) geoms placed around the chest frame of arm4.xml
  (chest origin at (0.0055, 0, 0.6295) m, robot facing +x, left arm on +y). Sizes in metres,
  chosen to the iCub's proportions and to clear the arm at its home pose; see README.md.
-->
<mujoco model="arm4 scene">
  <include file="arm4.xml"/>

  <statistic center="0.15 0.1 0.65" extent="0.8"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-20"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
    <material name="torso_white" rgba="0.85 0.85 0.87 1"/>
    <material name="stand_dark" rgba="0.2 0.2 0.22 1"/>
  </asset>

  <worldbody>
    <light pos="0.3 0 2.0" dir="0 0 -1" directional="true"/>
    <light pos="1.0 -0.8 1.5" dir="-0.6 0.5 -0.6" diffuse="0.4 0.4 0.4"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>

    <!-- Static torso under the chest. Half-widths (y) stay 0.017 m or more inside the arm's collision
         capsules at shoulder_roll = 0 (their inner surface is at |y| = 0.082 m). -->
    <body name="torso">
      <geom name="torso_chest_visual" class="visual" type="box" size="0.055 0.065 0.075" pos="0.0 0 0.70"
            material="torso_white"/>
      <geom name="torso_chest_collision" class="collision" type="box" size="0.055 0.065 0.075" pos="0.0 0 0.70"/>
      <geom name="torso_shoulders_visual" class="visual" type="capsule" size="0.03" fromto="0 -0.08 0.773 0 0.08 0.773"
            material="torso_white"/>
      <geom name="torso_waist_visual" class="visual" type="cylinder" size="0.05 0.04" pos="0 0 0.59"
            material="stand_dark"/>
      <geom name="torso_waist_collision" class="collision" type="cylinder" size="0.05 0.04" pos="0 0 0.59"/>
      <geom name="torso_pelvis_visual" class="visual" type="box" size="0.05 0.07 0.04" pos="0 0 0.51"
            material="torso_white"/>
      <geom name="torso_pelvis_collision" class="collision" type="box" size="0.05 0.07 0.04" pos="0 0 0.51"/>
      <!-- the legs are not modelled: the torso stands on a fixed column, as on a support stand -->
      <geom name="stand_visual" class="visual" type="cylinder" size="0.035 0.235" pos="-0.02 0 0.235"
            material="stand_dark"/>
      <geom name="stand_base_visual" class="visual" type="cylinder" size="0.15 0.01" pos="-0.02 0 0.01"
            material="stand_dark"/>
      <geom name="stand_collision" class="collision" type="cylinder" size="0.035 0.235" pos="-0.02 0 0.235"/>
      <!-- neck and head: URDF neck_pitch axis 0.2028 m above root_link, i.e. 0.8323 m above the floor -->
      <geom name="neck_visual" class="visual" type="cylinder" size="0.02 0.02" pos="0.008 0 0.82"
            material="stand_dark"/>
      <geom name="head_visual" class="visual" type="sphere" size="0.065" pos="0.0 0 0.915" material="torso_white"/>
      <geom name="head_collision" class="collision" type="sphere" size="0.065" pos="0.0 0 0.915"/>
    </body>

    <!-- Left eye camera: about 0.1 m above and 0.062 m ahead of the neck pitch axis (just outside the
         head sphere), 0.034 m to the left (half the iCub's 0.068 m eye baseline), looking down at the
         workspace in front of the left arm (aimed at (0.28, 0.10, 0.58) m). A MuJoCo camera looks along
         its -z axis with y up; fovy in degrees (chosen, see README.md). -->
    <camera name="head_cam" pos="0.07 0.034 0.932" xyaxes="0.2998 -0.9540 0 0.8089 0.2542 0.5302" fovy="60"/>
  </worldbody>
</mujoco>
