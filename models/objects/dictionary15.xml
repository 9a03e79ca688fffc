<mujoco model="dictionary15">
  <!-- The fifteen dictionary objects of paper 001 (Fig. 3 shapes; includes a water bottle and a flask of similar shape, and a book)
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
    <!-- book standing: 120 x 34 x 180 mm, 0.35 kg -->
    <body name="book" pos="0.000 0 0" childclass="object">
      <geom type="box" size="0.0600 0.0170 0.0900" pos="0.0000 0.0000 0.0900" mass="0.3500" rgba="0.55 0.35 0.2 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- water bottle: d 66 mm h 212 mm, 0.515 kg -->
    <body name="water_bottle" pos="0.150 0 0" childclass="object">
      <geom type="cylinder" size="0.0330 0.0800" pos="0.0000 0.0000 0.0800" mass="0.5000" rgba="0.2 0.75 0.8 1" friction="0.80 0.005 0.0001"/>
      <geom type="cylinder" size="0.0140 0.0200" pos="0.0000 0.0000 0.1800" mass="0.0100" rgba="0.2 0.75 0.8 1" friction="0.80 0.005 0.0001"/>
      <geom type="cylinder" size="0.0160 0.0060" pos="0.0000 0.0000 0.2060" mass="0.0050" rgba="0.15 0.3 0.8 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- vacuum flask: d 68 mm h 214 mm, 0.50 kg (shape and mass close to the water bottle, paper 001) -->
    <body name="flask" pos="0.300 0 0" childclass="object">
      <geom type="cylinder" size="0.0340 0.0850" pos="0.0000 0.0000 0.0850" mass="0.4600" rgba="0.5 0.5 0.52 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0220 0.0120" pos="0.0000 0.0000 0.1820" mass="0.0200" rgba="0.5 0.5 0.52 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0240 0.0100" pos="0.0000 0.0000 0.2040" mass="0.0200" rgba="0.1 0.1 0.1 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- mug: d 70 mm h 96 mm, handle on +x, 0.32 kg -->
    <body name="mug" pos="0.450 0 0" childclass="object">
      <geom type="cylinder" size="0.0350 0.0480" pos="0.0000 0.0000 0.0480" mass="0.3000" rgba="0.92 0.92 0.9 1" friction="0.80 0.005 0.0001"/>
      <geom type="box" size="0.0060 0.0180 0.0300" pos="0.0410 0.0000 0.0520" mass="0.0200" rgba="0.92 0.92 0.9 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- apple: sphere d 74 mm 0.18 kg -->
    <body name="apple" pos="0.600 0 0" childclass="object">
      <geom type="sphere" size="0.0370" pos="0.0000 0.0000 0.0370" mass="0.1800" rgba="0.8 0.15 0.1 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- soda can: d 66 mm h 122 mm 0.35 kg -->
    <body name="can" pos="0.750 0 0" childclass="object">
      <geom type="cylinder" size="0.0330 0.0610" pos="0.0000 0.0000 0.0610" mass="0.3500" rgba="0.8 0.15 0.1 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- tea box: 90 (deep) x 55 x 130 mm 0.10 kg -->
    <body name="tea_box" pos="0.900 0 0" childclass="object">
      <geom type="box" size="0.0450 0.0275 0.0650" pos="0.0000 0.0000 0.0650" mass="0.1000" rgba="0.2 0.65 0.25 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- tennis ball: d 67 mm 0.058 kg -->
    <body name="tennis_ball" pos="1.050 0 0" childclass="object">
      <geom type="sphere" size="0.0335" pos="0.0000 0.0000 0.0335" mass="0.0580" rgba="0.8 0.9 0.2 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- paper cup: d 72 mm h 90 mm 0.012 kg, soft -->
    <body name="paper_cup" pos="1.200 0 0" childclass="object">
      <geom type="cylinder" size="0.0360 0.0450" pos="0.0000 0.0000 0.0450" mass="0.0120" rgba="0.92 0.92 0.9 1" friction="0.80 0.005 0.0001" solref="0.02 1" solimp="0.7 0.95 0.004"/>
    </body>
    <!-- phone standing on its end: 76 x 9 x 150 mm 0.17 kg -->
    <body name="phone" pos="1.350 0 0" childclass="object">
      <geom type="box" size="0.0380 0.0045 0.0750" pos="0.0000 0.0000 0.0750" mass="0.1700" rgba="0.1 0.1 0.1 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- remote control standing: 50 x 22 x 180 mm 0.12 kg -->
    <body name="remote" pos="1.500 0 0" childclass="object">
      <geom type="box" size="0.0250 0.0110 0.0900" pos="0.0000 0.0000 0.0900" mass="0.1200" rgba="0.5 0.5 0.52 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- glass jar with lid: d 74 mm h 116 mm 0.42 kg -->
    <body name="jar" pos="1.650 0 0" childclass="object">
      <geom type="cylinder" size="0.0370 0.0500" pos="0.0000 0.0000 0.0500" mass="0.4000" rgba="0.9 0.9 0.7 0.8" friction="0.80 0.005 0.0001"/>
      <geom type="cylinder" size="0.0380 0.0080" pos="0.0000 0.0000 0.1080" mass="0.0200" rgba="0.9 0.8 0.15 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- spray bottle: 60 x 40 x 150 mm body, 0.33 kg -->
    <body name="spray" pos="1.800 0 0" childclass="object">
      <geom type="box" size="0.0300 0.0200 0.0750" pos="0.0000 0.0000 0.0750" mass="0.3000" rgba="0.92 0.92 0.9 1" friction="0.80 0.005 0.0001"/>
      <geom type="cylinder" size="0.0120 0.0200" pos="0.0000 0.0000 0.1700" mass="0.0100" rgba="0.92 0.92 0.9 1" friction="0.80 0.005 0.0001"/>
      <geom type="box" size="0.0350 0.0120 0.0150" pos="-0.0100 0.0000 0.2050" mass="0.0200" rgba="0.15 0.3 0.8 1" friction="0.80 0.005 0.0001"/>
    </body>
    <!-- sponge: 90 x 60 x 80 mm 0.02 kg, soft -->
    <body name="sponge" pos="1.950 0 0" childclass="object">
      <geom type="box" size="0.0450 0.0300 0.0400" pos="0.0000 0.0000 0.0400" mass="0.0200" rgba="0.9 0.8 0.15 1" friction="0.80 0.005 0.0001" solref="0.03 1" solimp="0.5 0.9 0.01"/>
    </body>
    <!-- glue stick: d 30 mm h 110 mm 0.04 kg -->
    <body name="glue_stick" pos="2.100 0 0" childclass="object">
      <geom type="cylinder" size="0.0150 0.0550" pos="0.0000 0.0000 0.0550" mass="0.0400" rgba="0.9 0.9 0.2 1" friction="0.80 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
