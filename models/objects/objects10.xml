<mujoco model="objects10">
  <!-- Ten object classes with three instances each (size x0.9/1.0/1.1, mass x0.85/1/1.2, friction 0.7/0.9/1.1)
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
    <!-- can: soda can d 66 mm h 122 mm 0.35 kg, scaled 0.9, mass x0.85 -->
    <body name="can_0" pos="0.000 0 0" childclass="object">
      <geom type="cylinder" size="0.0297 0.0549" pos="0.0000 0.0000 0.0549" mass="0.2975" rgba="0.8 0.15 0.1 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- can: soda can d 66 mm h 122 mm 0.35 kg, scaled 1.0, mass x1.0 -->
    <body name="can_1" pos="0.150 0 0" childclass="object">
      <geom type="cylinder" size="0.0330 0.0610" pos="0.0000 0.0000 0.0610" mass="0.3500" rgba="0.8 0.15 0.1 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- can: soda can d 66 mm h 122 mm 0.35 kg, scaled 1.1, mass x1.2 -->
    <body name="can_2" pos="0.300 0 0" childclass="object">
      <geom type="cylinder" size="0.0363 0.0671" pos="0.0000 0.0000 0.0671" mass="0.4200" rgba="0.8 0.15 0.1 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- bottle: body d 60 mm h 150 mm, neck d 26 mm, cap; 0.265 kg; scaled 0.9 -->
    <body name="bottle_0" pos="0.450 0 0" childclass="object">
      <geom type="cylinder" size="0.0270 0.0675" pos="0.0000 0.0000 0.0675" mass="0.2125" rgba="0.2 0.65 0.25 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0117 0.0225" pos="0.0000 0.0000 0.1575" mass="0.0100" rgba="0.2 0.65 0.25 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0135 0.0080" pos="0.0000 0.0000 0.1880" mass="0.0050" rgba="0.92 0.92 0.9 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- bottle: body d 60 mm h 150 mm, neck d 26 mm, cap; 0.265 kg; scaled 1.0 -->
    <body name="bottle_1" pos="0.600 0 0" childclass="object">
      <geom type="cylinder" size="0.0300 0.0750" pos="0.0000 0.0000 0.0750" mass="0.2500" rgba="0.2 0.65 0.25 1" friction="0.90 0.005 0.0001"/>
      <geom type="cylinder" size="0.0130 0.0250" pos="0.0000 0.0000 0.1750" mass="0.0100" rgba="0.2 0.65 0.25 1" friction="0.90 0.005 0.0001"/>
      <geom type="cylinder" size="0.0150 0.0080" pos="0.0000 0.0000 0.2080" mass="0.0050" rgba="0.92 0.92 0.9 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- bottle: body d 60 mm h 150 mm, neck d 26 mm, cap; 0.265 kg; scaled 1.1 -->
    <body name="bottle_2" pos="0.750 0 0" childclass="object">
      <geom type="cylinder" size="0.0330 0.0825" pos="0.0000 0.0000 0.0825" mass="0.3000" rgba="0.2 0.65 0.25 1" friction="1.10 0.005 0.0001"/>
      <geom type="cylinder" size="0.0143 0.0275" pos="0.0000 0.0000 0.1925" mass="0.0100" rgba="0.2 0.65 0.25 1" friction="1.10 0.005 0.0001"/>
      <geom type="cylinder" size="0.0165 0.0080" pos="0.0000 0.0000 0.2280" mass="0.0050" rgba="0.92 0.92 0.9 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- box: 100 (deep) x 44 x 120 mm carton 0.15 kg, scaled 0.9 -->
    <body name="box_0" pos="0.900 0 0" childclass="object">
      <geom type="box" size="0.0450 0.0198 0.0540" pos="0.0000 0.0000 0.0540" mass="0.1275" rgba="0.9 0.8 0.15 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- box: 100 (deep) x 44 x 120 mm carton 0.15 kg, scaled 1.0 -->
    <body name="box_1" pos="1.050 0 0" childclass="object">
      <geom type="box" size="0.0500 0.0220 0.0600" pos="0.0000 0.0000 0.0600" mass="0.1500" rgba="0.9 0.8 0.15 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- box: 100 (deep) x 44 x 120 mm carton 0.15 kg, scaled 1.1 -->
    <body name="box_2" pos="1.200 0 0" childclass="object">
      <geom type="box" size="0.0550 0.0242 0.0660" pos="0.0000 0.0000 0.0660" mass="0.1800" rgba="0.9 0.8 0.15 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- ball: tennis-ball-like d 68 mm 0.06 kg, scaled 0.9 -->
    <body name="ball_0" pos="1.350 0 0" childclass="object">
      <geom type="sphere" size="0.0306" pos="0.0000 0.0000 0.0306" mass="0.0510" rgba="0.8 0.9 0.2 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- ball: tennis-ball-like d 68 mm 0.06 kg, scaled 1.0 -->
    <body name="ball_1" pos="1.500 0 0" childclass="object">
      <geom type="sphere" size="0.0340" pos="0.0000 0.0000 0.0340" mass="0.0600" rgba="0.8 0.9 0.2 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- ball: tennis-ball-like d 68 mm 0.06 kg, scaled 1.1 -->
    <body name="ball_2" pos="1.650 0 0" childclass="object">
      <geom type="sphere" size="0.0374" pos="0.0000 0.0000 0.0374" mass="0.0720" rgba="0.8 0.9 0.2 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- mug: d 68 mm h 95 mm, handle on +x (away from the hand); 0.30 kg; scaled 0.9 -->
    <body name="mug_0" pos="1.800 0 0" childclass="object">
      <geom type="cylinder" size="0.0306 0.0428" pos="0.0000 0.0000 0.0428" mass="0.2380" rgba="0.15 0.3 0.8 1" friction="0.70 0.005 0.0001"/>
      <geom type="box" size="0.0060 0.0162 0.0270" pos="0.0366 0.0000 0.0470" mass="0.0170" rgba="0.15 0.3 0.8 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- mug: d 68 mm h 95 mm, handle on +x (away from the hand); 0.30 kg; scaled 1.0 -->
    <body name="mug_1" pos="1.950 0 0" childclass="object">
      <geom type="cylinder" size="0.0340 0.0475" pos="0.0000 0.0000 0.0475" mass="0.2800" rgba="0.15 0.3 0.8 1" friction="0.90 0.005 0.0001"/>
      <geom type="box" size="0.0060 0.0180 0.0300" pos="0.0400 0.0000 0.0523" mass="0.0200" rgba="0.15 0.3 0.8 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- mug: d 68 mm h 95 mm, handle on +x (away from the hand); 0.30 kg; scaled 1.1 -->
    <body name="mug_2" pos="2.100 0 0" childclass="object">
      <geom type="cylinder" size="0.0374 0.0523" pos="0.0000 0.0000 0.0523" mass="0.3360" rgba="0.15 0.3 0.8 1" friction="1.10 0.005 0.0001"/>
      <geom type="box" size="0.0060 0.0198 0.0330" pos="0.0434 0.0000 0.0575" mass="0.0240" rgba="0.15 0.3 0.8 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- cone: stepped traffic-cone-like, base d 68 mm h 120 mm, 0.12 kg, scaled 0.9 -->
    <body name="cone_0" pos="2.250 0 0" childclass="object">
      <geom type="cylinder" size="0.0306 0.0135" pos="0.0000 0.0000 0.0135" mass="0.0255" rgba="0.95 0.5 0.1 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0234 0.0135" pos="0.0000 0.0000 0.0405" mass="0.0255" rgba="0.95 0.5 0.1 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0162 0.0135" pos="0.0000 0.0000 0.0675" mass="0.0255" rgba="0.95 0.5 0.1 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0090 0.0135" pos="0.0000 0.0000 0.0945" mass="0.0255" rgba="0.95 0.5 0.1 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- cone: stepped traffic-cone-like, base d 68 mm h 120 mm, 0.12 kg, scaled 1.0 -->
    <body name="cone_1" pos="2.400 0 0" childclass="object">
      <geom type="cylinder" size="0.0340 0.0150" pos="0.0000 0.0000 0.0150" mass="0.0300" rgba="0.95 0.5 0.1 1" friction="0.90 0.005 0.0001"/>
      <geom type="cylinder" size="0.0260 0.0150" pos="0.0000 0.0000 0.0450" mass="0.0300" rgba="0.95 0.5 0.1 1" friction="0.90 0.005 0.0001"/>
      <geom type="cylinder" size="0.0180 0.0150" pos="0.0000 0.0000 0.0750" mass="0.0300" rgba="0.95 0.5 0.1 1" friction="0.90 0.005 0.0001"/>
      <geom type="cylinder" size="0.0100 0.0150" pos="0.0000 0.0000 0.1050" mass="0.0300" rgba="0.95 0.5 0.1 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- cone: stepped traffic-cone-like, base d 68 mm h 120 mm, 0.12 kg, scaled 1.1 -->
    <body name="cone_2" pos="2.550 0 0" childclass="object">
      <geom type="cylinder" size="0.0374 0.0165" pos="0.0000 0.0000 0.0165" mass="0.0360" rgba="0.95 0.5 0.1 1" friction="1.10 0.005 0.0001"/>
      <geom type="cylinder" size="0.0286 0.0165" pos="0.0000 0.0000 0.0495" mass="0.0360" rgba="0.95 0.5 0.1 1" friction="1.10 0.005 0.0001"/>
      <geom type="cylinder" size="0.0198 0.0165" pos="0.0000 0.0000 0.0825" mass="0.0360" rgba="0.95 0.5 0.1 1" friction="1.10 0.005 0.0001"/>
      <geom type="cylinder" size="0.0110 0.0165" pos="0.0000 0.0000 0.1155" mass="0.0360" rgba="0.95 0.5 0.1 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- spray bottle: flat body 60 x 40 x 150 mm, neck, trigger head; 0.33 kg; scaled 0.9 -->
    <body name="spray_0" pos="2.700 0 0" childclass="object">
      <geom type="box" size="0.0270 0.0180 0.0675" pos="0.0000 0.0000 0.0675" mass="0.2550" rgba="0.92 0.92 0.9 1" friction="0.70 0.005 0.0001"/>
      <geom type="cylinder" size="0.0108 0.0180" pos="0.0000 0.0000 0.1530" mass="0.0100" rgba="0.92 0.92 0.9 1" friction="0.70 0.005 0.0001"/>
      <geom type="box" size="0.0315 0.0108 0.0135" pos="-0.0090 0.0000 0.1845" mass="0.0200" rgba="0.15 0.3 0.8 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- spray bottle: flat body 60 x 40 x 150 mm, neck, trigger head; 0.33 kg; scaled 1.0 -->
    <body name="spray_1" pos="2.850 0 0" childclass="object">
      <geom type="box" size="0.0300 0.0200 0.0750" pos="0.0000 0.0000 0.0750" mass="0.3000" rgba="0.92 0.92 0.9 1" friction="0.90 0.005 0.0001"/>
      <geom type="cylinder" size="0.0120 0.0200" pos="0.0000 0.0000 0.1700" mass="0.0100" rgba="0.92 0.92 0.9 1" friction="0.90 0.005 0.0001"/>
      <geom type="box" size="0.0350 0.0120 0.0150" pos="-0.0100 0.0000 0.2050" mass="0.0200" rgba="0.15 0.3 0.8 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- spray bottle: flat body 60 x 40 x 150 mm, neck, trigger head; 0.33 kg; scaled 1.1 -->
    <body name="spray_2" pos="3.000 0 0" childclass="object">
      <geom type="box" size="0.0330 0.0220 0.0825" pos="0.0000 0.0000 0.0825" mass="0.3600" rgba="0.92 0.92 0.9 1" friction="1.10 0.005 0.0001"/>
      <geom type="cylinder" size="0.0132 0.0220" pos="0.0000 0.0000 0.1870" mass="0.0100" rgba="0.92 0.92 0.9 1" friction="1.10 0.005 0.0001"/>
      <geom type="box" size="0.0385 0.0132 0.0165" pos="-0.0110 0.0000 0.2255" mass="0.0200" rgba="0.15 0.3 0.8 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- block: wooden block 56 x 56 x 80 mm 0.13 kg, scaled 0.9 -->
    <body name="block_0" pos="3.150 0 0" childclass="object">
      <geom type="box" size="0.0252 0.0252 0.0360" pos="0.0000 0.0000 0.0360" mass="0.1105" rgba="0.55 0.35 0.2 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- block: wooden block 56 x 56 x 80 mm 0.13 kg, scaled 1.0 -->
    <body name="block_1" pos="3.300 0 0" childclass="object">
      <geom type="box" size="0.0280 0.0280 0.0400" pos="0.0000 0.0000 0.0400" mass="0.1300" rgba="0.55 0.35 0.2 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- block: wooden block 56 x 56 x 80 mm 0.13 kg, scaled 1.1 -->
    <body name="block_2" pos="3.450 0 0" childclass="object">
      <geom type="box" size="0.0308 0.0308 0.0440" pos="0.0000 0.0000 0.0440" mass="0.1560" rgba="0.55 0.35 0.2 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- tube: standing tube d 32 mm h 160 mm 0.12 kg, scaled 0.9 -->
    <body name="tube_0" pos="3.600 0 0" childclass="object">
      <geom type="cylinder" size="0.0144 0.0720" pos="0.0000 0.0000 0.0720" mass="0.1020" rgba="0.9 0.5 0.6 1" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- tube: standing tube d 32 mm h 160 mm 0.12 kg, scaled 1.0 -->
    <body name="tube_1" pos="3.750 0 0" childclass="object">
      <geom type="cylinder" size="0.0160 0.0800" pos="0.0000 0.0000 0.0800" mass="0.1200" rgba="0.9 0.5 0.6 1" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- tube: standing tube d 32 mm h 160 mm 0.12 kg, scaled 1.1 -->
    <body name="tube_2" pos="3.900 0 0" childclass="object">
      <geom type="cylinder" size="0.0176 0.0880" pos="0.0000 0.0000 0.0880" mass="0.1440" rgba="0.9 0.5 0.6 1" friction="1.10 0.005 0.0001"/>
    </body>
    <!-- sponge: foam 90 x 60 x 80 mm 0.02 kg, soft contact (solref 0.03 s), scaled 0.9 -->
    <body name="sponge_0" pos="4.050 0 0" childclass="object">
      <geom type="box" size="0.0405 0.0270 0.0360" pos="0.0000 0.0000 0.0360" mass="0.0170" rgba="0.9 0.8 0.15 1" solref="0.03 1" solimp="0.5 0.9 0.01" friction="0.70 0.005 0.0001"/>
    </body>
    <!-- sponge: foam 90 x 60 x 80 mm 0.02 kg, soft contact (solref 0.03 s), scaled 1.0 -->
    <body name="sponge_1" pos="4.200 0 0" childclass="object">
      <geom type="box" size="0.0450 0.0300 0.0400" pos="0.0000 0.0000 0.0400" mass="0.0200" rgba="0.9 0.8 0.15 1" solref="0.03 1" solimp="0.5 0.9 0.01" friction="0.90 0.005 0.0001"/>
    </body>
    <!-- sponge: foam 90 x 60 x 80 mm 0.02 kg, soft contact (solref 0.03 s), scaled 1.1 -->
    <body name="sponge_2" pos="4.350 0 0" childclass="object">
      <geom type="box" size="0.0495 0.0330 0.0440" pos="0.0000 0.0000 0.0440" mass="0.0240" rgba="0.9 0.8 0.15 1" solref="0.03 1" solimp="0.5 0.9 0.01" friction="1.10 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
