<!--
  arm4: the left arm of the iCub humanoid reduced to its four proximal joints (shoulder pitch, roll,
  yaw, elbow), with the six-axis force/torque sensor between shoulder and upper arm.

  Kinematics, joint limits, efforts, damping, masses, centres of mass and inertia tensors are those of
  example-robot-data's icub_description/robots/icub.urdf (left arm); the wrist and hand are lumped into
  the forearm at the wrist-zero pose. Geometry is primitive (the URDF meshes are .dae). Every number is
  traced in README.md. Units: metres, kilograms, seconds, radians, newtons.
-->
<mujoco model="arm4">
  <!-- autolimits: a range/forcerange given means limited, as in Menagerie models -->
  <compiler angle="radian" autolimits="true"/>

  <!-- 1 ms step = 1 kHz, the rate at which the arm's boards sample joints and F/T sensor in the
       F/T paper (Delta T = 1 ms, eq. 1.1). implicitfast integrates the position actuators' and the
       joints' damping implicitly, so the light wrist-side links stay stable at this step. -->
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="arm4">
      <!-- damping 1 N m s/rad: URDF <dynamics damping="1"> of every arm joint; no armature in the URDF -->
      <joint type="hinge" damping="1"/>
      <!-- dampratio 1: critically damped servo about qpos0 (gains per actuator below) -->
      <position dampratio="1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" material="arm_grey"/>
      </default>
      <default class="collision">
        <geom group="3" material="collision"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="arm_grey" rgba="0.62 0.64 0.68 1"/>
    <material name="joint_dark" rgba="0.25 0.26 0.28 1"/>
    <material name="ft_black" rgba="0.08 0.08 0.09 1"/>
    <material name="hand_skin" rgba="0.92 0.86 0.78 1"/>
    <material name="collision" rgba="0.2 0.6 0.9 0.4"/>
  </asset>

  <worldbody>
    <!-- URDF link "chest", placed where it is when the iCub stands at its zero pose: root_link 0.5975 m
         above the soles, chest frame at (-0.0055, 0, 0.032) m in root_link, the robot turned by pi about
         z so that it faces +x (its left arm on +y) and the chest frame's y axis (URDF "up") along +z. -->
    <body name="chest" childclass="arm4" pos="0.0055 0 0.6295" quat="0.70710678118654757 0.70710678118654746 0 0">
      <!-- URDF joint l_shoulder_pitch: origin xyz="0.00525 0.1433 -0.11026" rpy="1.309 5.55112e-17 1.5708" -->
      <body name="shoulder_1" pos="0.00525 0.1433 -0.11026"
            quat="0.56098383767016102 0.4304594025809016 0.43046098374947994 0.56098589828264078">
        <!-- URDF link l_shoulder_1 -->
        <inertial pos="-5e-06 0.0187 -0.00119" mass="0.189"
                  fullinertia="5.4421e-05 9.331e-06 5.4862e-05 9e-09 0 -1.7e-08"/>
        <joint name="shoulder_pitch" axis="0 -1 0" range="-1.65806 0.0872665"/>
        <geom name="shoulder_1_visual" class="visual" type="sphere" size="0.03" material="joint_dark"/>

        <!-- URDF joint l_shoulder_roll: origin xyz="0 0 0" rpy="1.5708 -1.11022e-16 -1.5708" -->
        <body name="shoulder_2"
              quat="-0.49999816339744835 -0.49999999999662686 0.5000018366025516 0.49999999999662686">
          <!-- URDF link l_shoulder_2 -->
          <inertial pos="9.4e-05 -0.00627 0.0166" mass="0.179"
                    fullinertia="0.0001372 8.2927e-05 9.9274e-05 4.66e-07 3.65e-07 -2.0524e-05"/>
          <joint name="shoulder_roll" axis="0 1 0" range="0 2.80649"/>
          <geom name="shoulder_2_visual" class="visual" type="cylinder" size="0.024 0.022"
                zaxis="0 1 0" material="joint_dark"/>

          <!-- URDF joint l_shoulder_yaw: origin xyz="4.33681e-19 1.73472e-18 0" rpy="6.12323e-17 -0 1.309"
               (sub-attometre offsets written as 0) -->
          <body name="shoulder_3" quat="0.7933524085796444 0 0 0.60876264323698204">
            <!-- URDF link l_shoulder_3 -->
            <inertial pos="0.00559398 9.77357e-05 0.0501346" mass="0.156157"
                      fullinertia="4.84118e-05 5.79067e-05 6.7103e-05 -5.662e-08 -4.3618e-06 -7.42844e-07"/>
            <joint name="shoulder_yaw" axis="0 0 1" range="-0.645772 1.74533"/>
            <geom name="shoulder_3_visual" class="visual" type="capsule" size="0.026"
                  fromto="0 0 0.015 0.015 0 0.06"/>

            <!-- URDF fixed joint l_arm_ft_sensor: origin xyz="0.015 9.36797e-18 0.068" rpy="0 0 0".
                 No joint: upper_arm is welded to shoulder_3 through the sensor. -->
            <body name="upper_arm" pos="0.015 0 0.068">
              <!-- URDF link l_upper_arm -->
              <inertial pos="-0.000156 -9.87e-05 0.0298" mass="0.727843"
                        fullinertia="0.000408 0.00038 0.00026 -1.08e-06 -2.29e-06 3.57e-06"/>
              <!-- F/T sensor frame = URDF l_upper_arm frame (the sensor's child side); the sensor
                   reads the wrench shoulder_3 exerts on upper_arm and everything after it. -->
              <site name="ft_sensor" size="0.01" rgba="1 0.3 0.1 1" group="4"/>
              <!-- ATI Mini45 body: 45 mm diameter, 15.7 mm thick (ATI datasheet), centred on the frame -->
              <geom name="ft_sensor_visual" class="visual" type="cylinder" size="0.0225 0.00785"
                    material="ft_black"/>
              <geom name="upper_arm_visual" class="visual" type="capsule" size="0.028" fromto="0 0 0.02 0 0 0.066"/>
              <geom name="upper_arm_collision" class="collision" type="capsule" size="0.028"
                    fromto="0 0 0.02 0 0 0.066"/>

              <!-- URDF joint l_elbow: origin xyz="0 0 0.08428" rpy="-6.12323e-17 0 0" (written as identity) -->
              <body name="forearm" pos="0 0 0.08428">
                <!-- URDF links l_elbow_1 + l_forearm + l_wrist_1 + l_hand lumped at wrist_prosup =
                     wrist_pitch = wrist_yaw = 0 (README.md gives the sum); frame = URDF l_elbow_1 -->
                <inertial pos="-0.014748783715503576 0.0017362161491428958 0.1014322167120658" mass="0.912"
                          fullinertia="0.0049458505261409892 0.0051573361857116069 0.00039998742558962737 -3.4696190184822441e-05 -0.00019912140590279732 -0.00014604852004238716"/>
                <joint name="elbow" axis="0 1 0" range="0.0959931 1.85005"/>
                <geom name="elbow_visual" class="visual" type="cylinder" size="0.026 0.024" zaxis="0 1 0"
                      material="joint_dark"/>
                <geom name="forearm_visual" class="visual" type="capsule" size="0.024"
                      fromto="-0.012 0 0.03 -0.015 0 0.125"/>
                <geom name="forearm_collision" class="collision" type="capsule" size="0.024"
                      fromto="-0.012 0 0.03 -0.015 0 0.125"/>
                <!-- the hand: palm and closed fingers, in the URDF l_hand frame at the wrist
                     (x distal, palm facing -z), which is (-0.015, 0, 0.1373) m here -->
                <geom name="hand_palm_visual" class="visual" type="box" size="0.028 0.012 0.035"
                      pos="-0.015 0.01 0.1823" material="hand_skin"/>
                <geom name="hand_fingers_visual" class="visual" type="box" size="0.025 0.009 0.03"
                      pos="-0.015 0.012 0.2473" material="hand_skin"/>
                <geom name="hand_palm_collision" class="collision" type="box" size="0.028 0.012 0.035"
                      pos="-0.015 0.01 0.1823"/>
                <geom name="hand_fingers_collision" class="collision" type="box" size="0.025 0.009 0.03"
                      pos="-0.015 0.012 0.2473"/>
                <!-- palm centre: URDF l_gripper frame, (0.0625, 0, -0.016) m in l_hand -->
                <site name="hand" size="0.008" rgba="0.1 0.9 0.2 1" group="4"
                      pos="-0.015000733905320468 0.016000229577906814 0.19979994122673289"
                      quat="0.50000000000674616 0.49999816339407527 -0.49999999999325367 0.50000183659917852"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>

  <!-- Position servos. ctrlrange = joint range; forcerange = URDF effort limit (N m).
       kp (N m/rad) chosen for a closed-loop bandwidth of a few hertz with the arm's inertia about each
       axis, and a gravity sag below about 0.05 rad: see README.md. -->
  <actuator>
    <position class="arm4" name="shoulder_pitch" joint="shoulder_pitch" kp="100"
              ctrlrange="-1.65806 0.0872665" forcerange="-84 84"/>
    <position class="arm4" name="shoulder_roll" joint="shoulder_roll" kp="100"
              ctrlrange="0 2.80649" forcerange="-84 84"/>
    <position class="arm4" name="shoulder_yaw" joint="shoulder_yaw" kp="50"
              ctrlrange="-0.645772 1.74533" forcerange="-34 34"/>
    <position class="arm4" name="elbow" joint="elbow" kp="30"
              ctrlrange="0.0959931 1.85005" forcerange="-20 20"/>
  </actuator>

  <keyframe>
    <!-- arm hanging relaxed beside the body: slight abduction (clears the torso) and elbow flexion -->
    <key name="home" qpos="0 0.15 0 0.35" ctrl="0 0.15 0 0.35"/>
  </keyframe>
</mujoco>
