<mujoco model="bottles5">
  <!-- Five PET bottles of similar look, each empty or filled with water (mass and contact softness change, appearance does not)
       One body per object instance, each standing on z = 0 at its origin; a grasp scene attaches one
       of them. Sizes in m, masses in kg: typical household items (estimates, see README.md). -->
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="object">
      <!-- objects collide with the hand (contype 2) and the table: contype 1, conaffinity 3 -->
      <geom contype="1" conaffinity="3" condim="4" friction="0.8 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <default class="ballast">
        <!-- hidden mass (contents): no collision, not rendered in the camera groups -->
        <geom contype="0" conaffinity="0" group="3" rgba="0.3 0.5 1 0.3"/>
      </default>
    </default>
  </default>
  <worldbody>
    <!-- bottle 1 empty: d 62 mm h 190 mm shell 25 g -->
    <body name="bottle1_empty" pos="0.000 0 0" childclass="object">
      <geom type="cylinder" size="0.0310 0.0725" pos="0.0000 0.0000 0.0725" mass="0.0213" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1625" mass="0.0025" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1850" mass="0.0013" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
    </body>
    <!-- bottle 1 full: d 62 mm h 190 mm shell 25 g + water 369 g -->
    <body name="bottle1_full" pos="0.150 0 0" childclass="object">
      <geom type="cylinder" size="0.0310 0.0725" pos="0.0000 0.0000 0.0725" mass="0.0213" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1625" mass="0.0025" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1850" mass="0.0013" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom class="ballast" type="cylinder" size="0.0300 0.0653" pos="0 0 0.0663" mass="0.3690"/>
    </body>
    <!-- bottle 2 empty: d 64 mm h 195 mm shell 28 g -->
    <body name="bottle2_empty" pos="0.300 0 0" childclass="object">
      <geom type="cylinder" size="0.0320 0.0750" pos="0.0000 0.0000 0.0750" mass="0.0238" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1675" mass="0.0028" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1900" mass="0.0014" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
    </body>
    <!-- bottle 2 full: d 64 mm h 195 mm shell 28 g + water 408 g -->
    <body name="bottle2_full" pos="0.450 0 0" childclass="object">
      <geom type="cylinder" size="0.0320 0.0750" pos="0.0000 0.0000 0.0750" mass="0.0238" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1675" mass="0.0028" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1900" mass="0.0014" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom class="ballast" type="cylinder" size="0.0310 0.0675" pos="0 0 0.0685" mass="0.4076"/>
    </body>
    <!-- bottle 3 empty: d 66 mm h 200 mm shell 30 g -->
    <body name="bottle3_empty" pos="0.600 0 0" childclass="object">
      <geom type="cylinder" size="0.0330 0.0775" pos="0.0000 0.0000 0.0775" mass="0.0255" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1725" mass="0.0030" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1950" mass="0.0015" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
    </body>
    <!-- bottle 3 full: d 66 mm h 200 mm shell 30 g + water 449 g -->
    <body name="bottle3_full" pos="0.750 0 0" childclass="object">
      <geom type="cylinder" size="0.0330 0.0775" pos="0.0000 0.0000 0.0775" mass="0.0255" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1725" mass="0.0030" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1950" mass="0.0015" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom class="ballast" type="cylinder" size="0.0320 0.0698" pos="0 0 0.0708" mass="0.4488"/>
    </body>
    <!-- bottle 4 empty: d 63 mm h 205 mm shell 32 g -->
    <body name="bottle4_empty" pos="0.900 0 0" childclass="object">
      <geom type="cylinder" size="0.0315 0.0800" pos="0.0000 0.0000 0.0800" mass="0.0272" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1775" mass="0.0032" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.2000" mass="0.0016" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
    </body>
    <!-- bottle 4 full: d 63 mm h 205 mm shell 32 g + water 421 g -->
    <body name="bottle4_full" pos="1.050 0 0" childclass="object">
      <geom type="cylinder" size="0.0315 0.0800" pos="0.0000 0.0000 0.0800" mass="0.0272" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1775" mass="0.0032" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.2000" mass="0.0016" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom class="ballast" type="cylinder" size="0.0305 0.0720" pos="0 0 0.0730" mass="0.4208"/>
    </body>
    <!-- bottle 5 empty: d 65 mm h 185 mm shell 27 g -->
    <body name="bottle5_empty" pos="1.200 0 0" childclass="object">
      <geom type="cylinder" size="0.0325 0.0700" pos="0.0000 0.0000 0.0700" mass="0.0229" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1575" mass="0.0027" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1800" mass="0.0014" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
    </body>
    <!-- bottle 5 full: d 65 mm h 185 mm shell 27 g + water 393 g -->
    <body name="bottle5_full" pos="1.350 0 0" childclass="object">
      <geom type="cylinder" size="0.0325 0.0700" pos="0.0000 0.0000 0.0700" mass="0.0229" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0135 0.0175" pos="0.0000 0.0000 0.1575" mass="0.0027" rgba="0.75 0.85 0.9 0.9" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="cylinder" size="0.0150 0.0050" pos="0.0000 0.0000 0.1800" mass="0.0014" rgba="0.1 0.3 0.8 1" friction="0.60 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom class="ballast" type="cylinder" size="0.0315 0.0630" pos="0 0 0.0640" mass="0.3928"/>
    </body>
  </worldbody>
</mujoco>
