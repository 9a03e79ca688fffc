<mujoco model="bhand">
  <!-- Barrett BH8-280 style three-finger hand with 3 x 8 tactile pads on each distal link and a
       24-taxel palm pad. Primitive geoms only. Every number's source is in README.md. -->
  <compiler angle="radian" autolimits="true"/>
  <!-- 2 ms step, implicitfast: stiff position servos and many small taxel contacts stay stable;
       elliptic cones give isotropic friction for lifting. -->
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="bhand">
      <!-- hand geoms collide with the world but not with each other: contype 2, conaffinity 1;
           objects and the table use contype 1 conaffinity 3 -->
      <geom contype="2" conaffinity="1" friction="1.0 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="collision">
        <geom group="3" density="0"/>
      </default>
      <default class="taxel_finger">
        <!-- elastomer-covered taxel cap: rubber-like friction 1.2 (estimate); caps tile the link face,
             standing 1.5 mm above it and filling a 3 mm skin layer over the recessed link box -->
        <geom type="box" size="0.00225 0.00390 0.00315" group="3" density="0" friction="1.2 0.005 0.0001" rgba="0.9 0.6 0.1 1"/>
      </default>
      <default class="taxel_palm">
        <geom type="box" size="0.00740 0.01157 0.00225" group="3" density="0" friction="1.2 0.005 0.0001" rgba="0.9 0.6 0.1 1"/>
      </default>
      <default class="pad_frame">
        <site type="sphere" size="0.002" group="4" rgba="1 0 0 1"/>
      </default>
      <default class="spread">
        <!-- 0 to 180 deg (BH8-280 figure) -->
        <joint type="hinge" range="0 3.14159" damping="0.5" armature="0.005"/>
      </default>
      <default class="flex">
        <!-- proximal flexion 0 to 140 deg (BH8-280 figure) -->
        <joint type="hinge" axis="0 1 0" range="0 2.44346" damping="0.2" armature="0.002"/>
      </default>
      <default class="distal">
        <!-- distal flexion 0 to 48 deg (BH8-280 figure: about 1/3 of the proximal range) -->
        <joint type="hinge" axis="0 1 0" range="0 0.83776" damping="0.05" armature="0.001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="bhand">
      <!-- palm housing 0.5 kg (BH8-280 figure), 120 x 70 x 80 mm box (estimate); origin at the centre
           of the palm face, +z the palm normal (the side the fingers extend to). The palm pad's 24
           cells tile the whole palm face. -->
      <inertial pos="0 0 -0.04" mass="0.5" diaginertia="6.0e-4 8.7e-4 9.4e-4"/>
      <site name="palm_pad" class="pad_frame" pos="0 0 0"/>
      <site name="hand_root" class="pad_frame" pos="0 0 -0.08"/>
      <geom name="palm" class="collision" type="box" size="0.06 0.035 0.03850" pos="0 0 -0.04150"/>
      <geom class="visual" type="box" size="0.06 0.035 0.04" pos="0 0 -0.04"/>
      <geom name="palm_tax_0_0" class="taxel_palm" pos="-0.05250 -0.02333 -0.00075"/>
      <geom name="palm_tax_0_1" class="taxel_palm" pos="-0.03750 -0.02333 -0.00075"/>
      <geom name="palm_tax_0_2" class="taxel_palm" pos="-0.02250 -0.02333 -0.00075"/>
      <geom name="palm_tax_0_3" class="taxel_palm" pos="-0.00750 -0.02333 -0.00075"/>
      <geom name="palm_tax_0_4" class="taxel_palm" pos="0.00750 -0.02333 -0.00075"/>
      <geom name="palm_tax_0_5" class="taxel_palm" pos="0.02250 -0.02333 -0.00075"/>
      <geom name="palm_tax_0_6" class="taxel_palm" pos="0.03750 -0.02333 -0.00075"/>
      <geom name="palm_tax_0_7" class="taxel_palm" pos="0.05250 -0.02333 -0.00075"/>
      <geom name="palm_tax_1_0" class="taxel_palm" pos="-0.05250 0.00000 -0.00075"/>
      <geom name="palm_tax_1_1" class="taxel_palm" pos="-0.03750 0.00000 -0.00075"/>
      <geom name="palm_tax_1_2" class="taxel_palm" pos="-0.02250 0.00000 -0.00075"/>
      <geom name="palm_tax_1_3" class="taxel_palm" pos="-0.00750 0.00000 -0.00075"/>
      <geom name="palm_tax_1_4" class="taxel_palm" pos="0.00750 0.00000 -0.00075"/>
      <geom name="palm_tax_1_5" class="taxel_palm" pos="0.02250 0.00000 -0.00075"/>
      <geom name="palm_tax_1_6" class="taxel_palm" pos="0.03750 0.00000 -0.00075"/>
      <geom name="palm_tax_1_7" class="taxel_palm" pos="0.05250 0.00000 -0.00075"/>
      <geom name="palm_tax_2_0" class="taxel_palm" pos="-0.05250 0.02333 -0.00075"/>
      <geom name="palm_tax_2_1" class="taxel_palm" pos="-0.03750 0.02333 -0.00075"/>
      <geom name="palm_tax_2_2" class="taxel_palm" pos="-0.02250 0.02333 -0.00075"/>
      <geom name="palm_tax_2_3" class="taxel_palm" pos="-0.00750 0.02333 -0.00075"/>
      <geom name="palm_tax_2_4" class="taxel_palm" pos="0.00750 0.02333 -0.00075"/>
      <geom name="palm_tax_2_5" class="taxel_palm" pos="0.02250 0.02333 -0.00075"/>
      <geom name="palm_tax_2_6" class="taxel_palm" pos="0.03750 0.02333 -0.00075"/>
      <geom name="palm_tax_2_7" class="taxel_palm" pos="0.05250 0.02333 -0.00075"/>
      <body name="f1_base" pos="0 0.025 0">
        <!-- spread link: 50 mm from the spread axis (25 mm from the palm centre) to the knuckle,
             BH8-280 figures (Aw, A1 of the D-H table, README); its mass is part of the knuckle housing -->
        <inertial pos="0.025 0 -0.01" mass="0.01" diaginertia="2.0e-6 4.0e-6 4.0e-6"/>
        <joint name="f1_spread" class="spread" axis="0 0 1"/>
        <geom class="visual" type="box" size="0.025 0.008 0.006" pos="0.025 0 -0.006"/>
        <body name="f1_knuckle" pos="0.05 0 0" quat="0 0 0 1">
          <!-- knuckle housing: 0.14 kg with its spread link ("proximal" mass of the BH8-280 figures) -->
          <inertial pos="0 0 -0.01" mass="0.13" diaginertia="3.0e-5 4.0e-5 4.5e-5"/>
          <geom name="f1_knuckle" class="visual" type="box" size="0.015 0.013 0.010" pos="0 0 -0.008"/>
          <!-- flexion 0: the finger lies 2.46 deg above the palm plane, pointing radially out (BH8-280
               figures: Phi2 = 2.46 deg, README); 87.5 deg: perpendicular to the palm -->
          <body name="f1_prox" pos="0 0 0.004" quat="0.722123 0 -0.691765 0">
            <!-- proximal phalanx: 70 mm long (BH8-280 figure, A2), 0.06 kg ("medial" mass) -->
            <inertial pos="0 0 0.035" mass="0.06" diaginertia="2.7e-5 2.7e-5 4.0e-6"/>
            <joint name="f1_flex" class="flex"/>
            <geom name="f1_prox" class="collision" type="box" size="0.009 0.012 0.033" pos="0 0 0.035"/>
            <geom class="visual" type="box" size="0.009 0.012 0.033" pos="0 0 0.035"/>
            <!-- distal link pre-bent 42 deg toward closing (BH8-280 figures: Phi3, README) -->
            <body name="f1_dist" pos="0 0 0.070" quat="0.933580 0 0.358368 0">
              <!-- distal phalanx: 56 mm long (estimate, see README), 0.04 kg; the 3 x 8 pad tiles its whole inner face -->
              <inertial pos="0 0 0.026" mass="0.04" diaginertia="1.1e-5 1.1e-5 2.5e-6"/>
              <joint name="f1_dist" class="distal"/>
              <!-- collision box recessed 3 mm under the pad (the caps fill the skin layer) -->
              <geom name="f1_dist" class="collision" type="box" size="0.00650 0.01200 0.02600" pos="-0.00150 0 0.02800"/>
              <geom class="visual" type="box" size="0.00800 0.01200 0.02600" pos="0 0 0.02800"/>
              <site name="f1_pad" class="pad_frame" pos="0.00800 0 0"/>
            <geom name="f1_tax_0_0" class="taxel_finger" pos="0.00725 -0.00800 0.00525"/>
            <geom name="f1_tax_0_1" class="taxel_finger" pos="0.00725 -0.00800 0.01175"/>
            <geom name="f1_tax_0_2" class="taxel_finger" pos="0.00725 -0.00800 0.01825"/>
            <geom name="f1_tax_0_3" class="taxel_finger" pos="0.00725 -0.00800 0.02475"/>
            <geom name="f1_tax_0_4" class="taxel_finger" pos="0.00725 -0.00800 0.03125"/>
            <geom name="f1_tax_0_5" class="taxel_finger" pos="0.00725 -0.00800 0.03775"/>
            <geom name="f1_tax_0_6" class="taxel_finger" pos="0.00725 -0.00800 0.04425"/>
            <geom name="f1_tax_0_7" class="taxel_finger" pos="0.00725 -0.00800 0.05075"/>
            <geom name="f1_tax_1_0" class="taxel_finger" pos="0.00725 0.00000 0.00525"/>
            <geom name="f1_tax_1_1" class="taxel_finger" pos="0.00725 0.00000 0.01175"/>
            <geom name="f1_tax_1_2" class="taxel_finger" pos="0.00725 0.00000 0.01825"/>
            <geom name="f1_tax_1_3" class="taxel_finger" pos="0.00725 0.00000 0.02475"/>
            <geom name="f1_tax_1_4" class="taxel_finger" pos="0.00725 0.00000 0.03125"/>
            <geom name="f1_tax_1_5" class="taxel_finger" pos="0.00725 0.00000 0.03775"/>
            <geom name="f1_tax_1_6" class="taxel_finger" pos="0.00725 0.00000 0.04425"/>
            <geom name="f1_tax_1_7" class="taxel_finger" pos="0.00725 0.00000 0.05075"/>
            <geom name="f1_tax_2_0" class="taxel_finger" pos="0.00725 0.00800 0.00525"/>
            <geom name="f1_tax_2_1" class="taxel_finger" pos="0.00725 0.00800 0.01175"/>
            <geom name="f1_tax_2_2" class="taxel_finger" pos="0.00725 0.00800 0.01825"/>
            <geom name="f1_tax_2_3" class="taxel_finger" pos="0.00725 0.00800 0.02475"/>
            <geom name="f1_tax_2_4" class="taxel_finger" pos="0.00725 0.00800 0.03125"/>
            <geom name="f1_tax_2_5" class="taxel_finger" pos="0.00725 0.00800 0.03775"/>
            <geom name="f1_tax_2_6" class="taxel_finger" pos="0.00725 0.00800 0.04425"/>
            <geom name="f1_tax_2_7" class="taxel_finger" pos="0.00725 0.00800 0.05075"/>
            </body>
          </body>
        </body>
      </body>
      <body name="f2_base" pos="0 -0.025 0">
        <!-- spread link: 50 mm from the spread axis (25 mm from the palm centre) to the knuckle,
             BH8-280 figures (Aw, A1 of the D-H table, README); its mass is part of the knuckle housing -->
        <inertial pos="0.025 0 -0.01" mass="0.01" diaginertia="2.0e-6 4.0e-6 4.0e-6"/>
        <joint name="f2_spread" class="spread" axis="0 0 -1"/>
        <geom class="visual" type="box" size="0.025 0.008 0.006" pos="0.025 0 -0.006"/>
        <body name="f2_knuckle" pos="0.05 0 0" quat="0 0 0 1">
          <!-- knuckle housing: 0.14 kg with its spread link ("proximal" mass of the BH8-280 figures) -->
          <inertial pos="0 0 -0.01" mass="0.13" diaginertia="3.0e-5 4.0e-5 4.5e-5"/>
          <geom name="f2_knuckle" class="visual" type="box" size="0.015 0.013 0.010" pos="0 0 -0.008"/>
          <!-- flexion 0: the finger lies 2.46 deg above the palm plane, pointing radially out (BH8-280
               figures: Phi2 = 2.46 deg, README); 87.5 deg: perpendicular to the palm -->
          <body name="f2_prox" pos="0 0 0.004" quat="0.722123 0 -0.691765 0">
            <!-- proximal phalanx: 70 mm long (BH8-280 figure, A2), 0.06 kg ("medial" mass) -->
            <inertial pos="0 0 0.035" mass="0.06" diaginertia="2.7e-5 2.7e-5 4.0e-6"/>
            <joint name="f2_flex" class="flex"/>
            <geom name="f2_prox" class="collision" type="box" size="0.009 0.012 0.033" pos="0 0 0.035"/>
            <geom class="visual" type="box" size="0.009 0.012 0.033" pos="0 0 0.035"/>
            <!-- distal link pre-bent 42 deg toward closing (BH8-280 figures: Phi3, README) -->
            <body name="f2_dist" pos="0 0 0.070" quat="0.933580 0 0.358368 0">
              <!-- distal phalanx: 56 mm long (estimate, see README), 0.04 kg; the 3 x 8 pad tiles its whole inner face -->
              <inertial pos="0 0 0.026" mass="0.04" diaginertia="1.1e-5 1.1e-5 2.5e-6"/>
              <joint name="f2_dist" class="distal"/>
              <!-- collision box recessed 3 mm under the pad (the caps fill the skin layer) -->
              <geom name="f2_dist" class="collision" type="box" size="0.00650 0.01200 0.02600" pos="-0.00150 0 0.02800"/>
              <geom class="visual" type="box" size="0.00800 0.01200 0.02600" pos="0 0 0.02800"/>
              <site name="f2_pad" class="pad_frame" pos="0.00800 0 0"/>
            <geom name="f2_tax_0_0" class="taxel_finger" pos="0.00725 -0.00800 0.00525"/>
            <geom name="f2_tax_0_1" class="taxel_finger" pos="0.00725 -0.00800 0.01175"/>
            <geom name="f2_tax_0_2" class="taxel_finger" pos="0.00725 -0.00800 0.01825"/>
            <geom name="f2_tax_0_3" class="taxel_finger" pos="0.00725 -0.00800 0.02475"/>
            <geom name="f2_tax_0_4" class="taxel_finger" pos="0.00725 -0.00800 0.03125"/>
            <geom name="f2_tax_0_5" class="taxel_finger" pos="0.00725 -0.00800 0.03775"/>
            <geom name="f2_tax_0_6" class="taxel_finger" pos="0.00725 -0.00800 0.04425"/>
            <geom name="f2_tax_0_7" class="taxel_finger" pos="0.00725 -0.00800 0.05075"/>
            <geom name="f2_tax_1_0" class="taxel_finger" pos="0.00725 0.00000 0.00525"/>
            <geom name="f2_tax_1_1" class="taxel_finger" pos="0.00725 0.00000 0.01175"/>
            <geom name="f2_tax_1_2" class="taxel_finger" pos="0.00725 0.00000 0.01825"/>
            <geom name="f2_tax_1_3" class="taxel_finger" pos="0.00725 0.00000 0.02475"/>
            <geom name="f2_tax_1_4" class="taxel_finger" pos="0.00725 0.00000 0.03125"/>
            <geom name="f2_tax_1_5" class="taxel_finger" pos="0.00725 0.00000 0.03775"/>
            <geom name="f2_tax_1_6" class="taxel_finger" pos="0.00725 0.00000 0.04425"/>
            <geom name="f2_tax_1_7" class="taxel_finger" pos="0.00725 0.00000 0.05075"/>
            <geom name="f2_tax_2_0" class="taxel_finger" pos="0.00725 0.00800 0.00525"/>
            <geom name="f2_tax_2_1" class="taxel_finger" pos="0.00725 0.00800 0.01175"/>
            <geom name="f2_tax_2_2" class="taxel_finger" pos="0.00725 0.00800 0.01825"/>
            <geom name="f2_tax_2_3" class="taxel_finger" pos="0.00725 0.00800 0.02475"/>
            <geom name="f2_tax_2_4" class="taxel_finger" pos="0.00725 0.00800 0.03125"/>
            <geom name="f2_tax_2_5" class="taxel_finger" pos="0.00725 0.00800 0.03775"/>
            <geom name="f2_tax_2_6" class="taxel_finger" pos="0.00725 0.00800 0.04425"/>
            <geom name="f2_tax_2_7" class="taxel_finger" pos="0.00725 0.00800 0.05075"/>
            </body>
          </body>
        </body>
      </body>
      <body name="f3_knuckle" pos="-0.05 0 0" quat="1 0 0 0">
        <!-- knuckle housing: 0.14 kg with its spread link ("proximal" mass of the BH8-280 figures) -->
        <inertial pos="0 0 -0.01" mass="0.14" diaginertia="3.0e-5 4.0e-5 4.5e-5"/>
        <geom name="f3_knuckle" class="visual" type="box" size="0.015 0.013 0.010" pos="0 0 -0.008"/>
        <!-- flexion 0: the finger lies 2.46 deg above the palm plane, pointing radially out (BH8-280
             figures: Phi2 = 2.46 deg, README); 87.5 deg: perpendicular to the palm -->
        <body name="f3_prox" pos="0 0 0.004" quat="0.722123 0 -0.691765 0">
          <!-- proximal phalanx: 70 mm long (BH8-280 figure, A2), 0.06 kg ("medial" mass) -->
          <inertial pos="0 0 0.035" mass="0.06" diaginertia="2.7e-5 2.7e-5 4.0e-6"/>
          <joint name="f3_flex" class="flex"/>
          <geom name="f3_prox" class="collision" type="box" size="0.009 0.012 0.033" pos="0 0 0.035"/>
          <geom class="visual" type="box" size="0.009 0.012 0.033" pos="0 0 0.035"/>
          <!-- distal link pre-bent 42 deg toward closing (BH8-280 figures: Phi3, README) -->
          <body name="f3_dist" pos="0 0 0.070" quat="0.933580 0 0.358368 0">
            <!-- distal phalanx: 56 mm long (estimate, see README), 0.04 kg; the 3 x 8 pad tiles its whole inner face -->
            <inertial pos="0 0 0.026" mass="0.04" diaginertia="1.1e-5 1.1e-5 2.5e-6"/>
            <joint name="f3_dist" class="distal"/>
            <!-- collision box recessed 3 mm under the pad (the caps fill the skin layer) -->
            <geom name="f3_dist" class="collision" type="box" size="0.00650 0.01200 0.02600" pos="-0.00150 0 0.02800"/>
            <geom class="visual" type="box" size="0.00800 0.01200 0.02600" pos="0 0 0.02800"/>
            <site name="f3_pad" class="pad_frame" pos="0.00800 0 0"/>
          <geom name="f3_tax_0_0" class="taxel_finger" pos="0.00725 -0.00800 0.00525"/>
          <geom name="f3_tax_0_1" class="taxel_finger" pos="0.00725 -0.00800 0.01175"/>
          <geom name="f3_tax_0_2" class="taxel_finger" pos="0.00725 -0.00800 0.01825"/>
          <geom name="f3_tax_0_3" class="taxel_finger" pos="0.00725 -0.00800 0.02475"/>
          <geom name="f3_tax_0_4" class="taxel_finger" pos="0.00725 -0.00800 0.03125"/>
          <geom name="f3_tax_0_5" class="taxel_finger" pos="0.00725 -0.00800 0.03775"/>
          <geom name="f3_tax_0_6" class="taxel_finger" pos="0.00725 -0.00800 0.04425"/>
          <geom name="f3_tax_0_7" class="taxel_finger" pos="0.00725 -0.00800 0.05075"/>
          <geom name="f3_tax_1_0" class="taxel_finger" pos="0.00725 0.00000 0.00525"/>
          <geom name="f3_tax_1_1" class="taxel_finger" pos="0.00725 0.00000 0.01175"/>
          <geom name="f3_tax_1_2" class="taxel_finger" pos="0.00725 0.00000 0.01825"/>
          <geom name="f3_tax_1_3" class="taxel_finger" pos="0.00725 0.00000 0.02475"/>
          <geom name="f3_tax_1_4" class="taxel_finger" pos="0.00725 0.00000 0.03125"/>
          <geom name="f3_tax_1_5" class="taxel_finger" pos="0.00725 0.00000 0.03775"/>
          <geom name="f3_tax_1_6" class="taxel_finger" pos="0.00725 0.00000 0.04425"/>
          <geom name="f3_tax_1_7" class="taxel_finger" pos="0.00725 0.00000 0.05075"/>
          <geom name="f3_tax_2_0" class="taxel_finger" pos="0.00725 0.00800 0.00525"/>
          <geom name="f3_tax_2_1" class="taxel_finger" pos="0.00725 0.00800 0.01175"/>
          <geom name="f3_tax_2_2" class="taxel_finger" pos="0.00725 0.00800 0.01825"/>
          <geom name="f3_tax_2_3" class="taxel_finger" pos="0.00725 0.00800 0.02475"/>
          <geom name="f3_tax_2_4" class="taxel_finger" pos="0.00725 0.00800 0.03125"/>
          <geom name="f3_tax_2_5" class="taxel_finger" pos="0.00725 0.00800 0.03775"/>
          <geom name="f3_tax_2_6" class="taxel_finger" pos="0.00725 0.00800 0.04425"/>
          <geom name="f3_tax_2_7" class="taxel_finger" pos="0.00725 0.00800 0.05075"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- one spread motor drives fingers 1 and 2 symmetrically (mirrored axes, equal angles) -->
    <joint name="spread_coupling" joint1="f2_spread" joint2="f1_spread" polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>

  <actuator>
    <!-- TorqueSwitch emulation (README): each finger motor drives its proximal joint through a servo
         whose force range is the breakaway torque (the clutch slips: the blocked proximal link stops
         and holds) and its distal joint through a servo that the hand's drive sends to 1/3 of the
         motor angle (agents.grasp.bh8_transmission), so the distal link keeps closing after breakaway -->
    <position name="spread" joint="f1_spread" kp="5" kv="0.3" ctrlrange="0 3.14159" forcerange="-1.5 1.5"/>
    <position name="f1_flex" joint="f1_flex" kp="8" kv="0.1" ctrlrange="0 2.44346" forcerange="-1.5 1.5"/>
    <position name="f2_flex" joint="f2_flex" kp="8" kv="0.1" ctrlrange="0 2.44346" forcerange="-1.5 1.5"/>
    <position name="f3_flex" joint="f3_flex" kp="8" kv="0.1" ctrlrange="0 2.44346" forcerange="-1.5 1.5"/>
    <position name="f1_dist" joint="f1_dist" kp="4" kv="0.04" ctrlrange="0 0.83776" forcerange="-1.0 1.0"/>
    <position name="f2_dist" joint="f2_dist" kp="4" kv="0.04" ctrlrange="0 0.83776" forcerange="-1.0 1.0"/>
    <position name="f3_dist" joint="f3_dist" kp="4" kv="0.04" ctrlrange="0 0.83776" forcerange="-1.0 1.0"/>
  </actuator>

  <sensor>
    <!-- one contact sensor per taxel cap: the contact-frame force of up to 8 contacts on the cap (normal
         first), so the taxel's normal force (sum of the first components) reaches sensordata and every
         recorded trace; a contact belongs to one cap, so each is counted by exactly one taxel -->
    <contact name="f1_tax_0_0" geom1="f1_tax_0_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_0_1" geom1="f1_tax_0_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_0_2" geom1="f1_tax_0_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_0_3" geom1="f1_tax_0_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_0_4" geom1="f1_tax_0_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_0_5" geom1="f1_tax_0_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_0_6" geom1="f1_tax_0_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_0_7" geom1="f1_tax_0_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_0" geom1="f1_tax_1_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_1" geom1="f1_tax_1_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_2" geom1="f1_tax_1_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_3" geom1="f1_tax_1_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_4" geom1="f1_tax_1_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_5" geom1="f1_tax_1_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_6" geom1="f1_tax_1_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_1_7" geom1="f1_tax_1_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_0" geom1="f1_tax_2_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_1" geom1="f1_tax_2_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_2" geom1="f1_tax_2_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_3" geom1="f1_tax_2_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_4" geom1="f1_tax_2_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_5" geom1="f1_tax_2_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_6" geom1="f1_tax_2_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f1_tax_2_7" geom1="f1_tax_2_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_0" geom1="f2_tax_0_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_1" geom1="f2_tax_0_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_2" geom1="f2_tax_0_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_3" geom1="f2_tax_0_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_4" geom1="f2_tax_0_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_5" geom1="f2_tax_0_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_6" geom1="f2_tax_0_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_0_7" geom1="f2_tax_0_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_0" geom1="f2_tax_1_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_1" geom1="f2_tax_1_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_2" geom1="f2_tax_1_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_3" geom1="f2_tax_1_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_4" geom1="f2_tax_1_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_5" geom1="f2_tax_1_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_6" geom1="f2_tax_1_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_1_7" geom1="f2_tax_1_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_0" geom1="f2_tax_2_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_1" geom1="f2_tax_2_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_2" geom1="f2_tax_2_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_3" geom1="f2_tax_2_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_4" geom1="f2_tax_2_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_5" geom1="f2_tax_2_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_6" geom1="f2_tax_2_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f2_tax_2_7" geom1="f2_tax_2_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_0" geom1="f3_tax_0_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_1" geom1="f3_tax_0_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_2" geom1="f3_tax_0_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_3" geom1="f3_tax_0_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_4" geom1="f3_tax_0_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_5" geom1="f3_tax_0_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_6" geom1="f3_tax_0_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_0_7" geom1="f3_tax_0_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_0" geom1="f3_tax_1_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_1" geom1="f3_tax_1_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_2" geom1="f3_tax_1_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_3" geom1="f3_tax_1_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_4" geom1="f3_tax_1_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_5" geom1="f3_tax_1_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_6" geom1="f3_tax_1_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_1_7" geom1="f3_tax_1_7" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_0" geom1="f3_tax_2_0" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_1" geom1="f3_tax_2_1" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_2" geom1="f3_tax_2_2" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_3" geom1="f3_tax_2_3" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_4" geom1="f3_tax_2_4" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_5" geom1="f3_tax_2_5" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_6" geom1="f3_tax_2_6" num="8" data="force" reduce="maxforce"/>
    <contact name="f3_tax_2_7" geom1="f3_tax_2_7" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_0" geom1="palm_tax_0_0" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_1" geom1="palm_tax_0_1" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_2" geom1="palm_tax_0_2" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_3" geom1="palm_tax_0_3" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_4" geom1="palm_tax_0_4" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_5" geom1="palm_tax_0_5" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_6" geom1="palm_tax_0_6" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_0_7" geom1="palm_tax_0_7" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_0" geom1="palm_tax_1_0" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_1" geom1="palm_tax_1_1" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_2" geom1="palm_tax_1_2" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_3" geom1="palm_tax_1_3" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_4" geom1="palm_tax_1_4" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_5" geom1="palm_tax_1_5" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_6" geom1="palm_tax_1_6" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_1_7" geom1="palm_tax_1_7" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_0" geom1="palm_tax_2_0" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_1" geom1="palm_tax_2_1" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_2" geom1="palm_tax_2_2" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_3" geom1="palm_tax_2_3" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_4" geom1="palm_tax_2_4" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_5" geom1="palm_tax_2_5" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_6" geom1="palm_tax_2_6" num="8" data="force" reduce="maxforce"/>
    <contact name="palm_tax_2_7" geom1="palm_tax_2_7" num="8" data="force" reduce="maxforce"/>
  </sensor>

  <keyframe>
    <!-- fingers open flat (distal links at their 42 deg pre-bend), spread closed (fingers 1 and 2 side
         by side opposite finger 3) -->
    <key name="home" qpos="0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
