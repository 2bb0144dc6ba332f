<!--
  Kondo KHR-2HV, a 17-DOF hobby humanoid, written from scratch from the measured facts in
  shared/khr2hv/FACTS.md (joint tree, anchors, axes, masses, inertias, collision extents).
  See README.md in this folder for how each number was derived and what is approximate.

  Frame: +x forward (face and toes), +y to the robot's left, +z up.  At q = 0 every body frame is
  parallel to the torso frame; each child body sits at its joint anchor.  Angles are radians.
-->
<mujoco model="khr2hv">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <custom>
    <!-- KRS-788HV servo: 60 deg / 0.14 s. MJCF has no speed cap for position actuators, so
         imitlab.sim limits the rate of each servo target to this value (as Webots' maxVelocity). -->
    <numeric name="servo_max_velocity" data="7.48"/>
    <numeric name="servo_max_torque" data="2.0"/>
  </custom>

  <default>
    <default class="khr2hv">
      <joint type="hinge" damping="0.05" armature="0.004" frictionloss="0.005"/>
      <position kp="12" kv="0.1" forcerange="-2 2" inheritrange="1"/>
      <default class="visual">
        <geom type="box" contype="0" conaffinity="0" group="2" density="0" material="shell"/>
        <default class="servo">
          <geom type="cylinder" material="servo"/>
        </default>
      </default>
      <default class="collision">
        <geom type="box" contype="1" conaffinity="0" group="3" density="0" rgba="0.9 0.4 0.1 0.4"
              friction="0.995 0.005 0.0001" condim="3"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.16 0.28 0.62 1"/>
    <material name="metal" rgba="0.72 0.74 0.78 1"/>
    <material name="servo" rgba="0.12 0.12 0.14 1"/>
    <material name="eye" rgba="0.95 0.55 0.1 1"/>
  </asset>

  <worldbody>
    <body name="torso" pos="0 0 0.209" childclass="khr2hv">
      <freejoint name="root"/>
      <inertial pos="0.002944 0 0.038" mass="0.520"
                fullinertia="9.73016e-4 9.94242e-4 8.8622e-4 -1.50411e-7 1.38619e-4 -1.94996e-7"/>
      <geom name="torso_col" class="collision" pos="-0.00735 0 0.05385" size="0.05375 0.0583 0.05385"/>
      <geom name="torso_vis" class="visual" pos="-0.00735 0 0.05385" size="0.052 0.044 0.052"/>
      <geom name="backpack_vis" class="visual" material="servo" pos="-0.052 0 0.058" size="0.008 0.036 0.036"/>
      <geom name="chest_vis" class="visual" material="metal" pos="0.046 0 0.06" size="0.002 0.03 0.03"/>
      <site name="imu" pos="0 0 0"/>
      <site name="head_top" pos="0.0184 0 0.1385"/>

      <body name="head" pos="0.008 0 0.0802">
        <joint name="neck_yaw" axis="0 0 -1" range="-1.19206 1.19206"/>  <!-- -68.3 .. 68.3 deg -->
        <inertial pos="0.0126 0.0001 0.0381" mass="0.090"
                  fullinertia="1.3769e-5 2.54171e-5 1.82631e-5 0 3.6432e-7 0"/>
        <geom name="head_col" class="collision" pos="0.0104 0.0001 0.0399" size="0.022 0.0105 0.0184"/>
        <geom name="head_vis" class="visual" pos="0.0104 0.0001 0.0399" size="0.021 0.018 0.018"/>
        <geom name="neck_vis" class="servo" pos="0 0 0.01" size="0.008 0.01"/>
        <geom name="eyes_vis" class="visual" material="eye" pos="0.032 0 0.045" size="0.002 0.013 0.004"/>
      </body>

      <!-- left arm -->
      <body name="l_shoulder" pos="0 0.0606 0.08">
        <joint name="l_shoulder_pitch" axis="0 -1 0" range="-0.08727 3.32660"/>  <!-- -5 .. 190.6 deg -->
        <inertial pos="-0.008527 0.006719 0.00034" mass="0.010"
                  fullinertia="1.0658e-6 4.2864e-6 4.70437e-6 2.8544e-7 3.04706e-8 -1.07954e-8"/>
        <geom name="l_shoulder_col" class="collision" pos="-0.0075 0.0067 0" size="0.0285 0.0155 0.011"/>
        <geom name="l_shoulder_vis" class="servo" pos="0 0.008 0" zaxis="0 1 0" size="0.011 0.008"/>
        <body name="l_upper_arm" pos="0 0.0217 0">
          <joint name="l_shoulder_roll" axis="1 0 0" range="-0.08727 3.28995"/>  <!-- -5 .. 188.5 deg -->
          <inertial pos="-0.007386 4e-5 -0.021023" mass="0.059"
                    fullinertia="2.43977e-5 3.34066e-5 1.43276e-5 5.47598e-8 -1.82113e-6 7.39883e-8"/>
          <geom name="l_upper_arm_col" class="collision" pos="-0.00735 0 -0.0267" size="0.02825 0.012 0.03915"/>
          <geom name="l_upper_arm_vis" class="visual" material="metal" pos="-0.00735 0 -0.0267" size="0.02 0.011 0.036"/>
          <body name="l_forearm" pos="0 0 -0.0593">
            <joint name="l_elbow" axis="1 0 0" range="-2.17293 1.68948"/>  <!-- -124.5 .. 96.8 deg -->
            <inertial pos="-0.005644 0.000663 -0.017259" mass="0.060"
                      fullinertia="2.05986e-5 2.42223e-5 9.66478e-6 -9.71938e-8 1.2928e-6 1.0114e-6"/>
            <geom name="l_forearm_col" class="collision" pos="-0.00645 0 -0.03085" size="0.01845 0.012 0.04285"/>
            <geom name="l_forearm_vis" class="visual" pos="-0.00645 0 -0.028" size="0.016 0.011 0.03"/>
            <geom name="l_hand_vis" class="visual" material="metal" pos="-0.004 0 -0.064" size="0.012 0.008 0.009"/>
            <geom name="l_elbow_vis" class="servo" pos="0 0 0" zaxis="1 0 0" size="0.01 0.012"/>
            <site name="l_hand_tip" pos="0 0 -0.07"/>
          </body>
        </body>
      </body>

      <!-- right arm: mirror of the left; axes as FACTS gives them -->
      <body name="r_shoulder" pos="0 -0.0606 0.08">
        <joint name="r_shoulder_pitch" axis="0 1 0" range="-3.32660 0.08727"/>  <!-- -190.6 .. 5 deg -->
        <inertial pos="-0.008527 -0.006719 0.00034" mass="0.010"
                  fullinertia="1.0658e-6 4.2864e-6 4.70437e-6 -2.8544e-7 3.04706e-8 1.07954e-8"/>
        <geom name="r_shoulder_col" class="collision" pos="-0.0075 -0.0067 0" size="0.0285 0.0155 0.011"/>
        <geom name="r_shoulder_vis" class="servo" pos="0 -0.008 0" zaxis="0 1 0" size="0.011 0.008"/>
        <body name="r_upper_arm" pos="0 -0.0217 0">
          <joint name="r_shoulder_roll" axis="1 0 0" range="-3.28995 0.08727"/>  <!-- -188.5 .. 5 deg -->
          <inertial pos="-0.00738 -4e-5 -0.020941" mass="0.059"
                    fullinertia="2.45053e-5 3.34757e-5 1.42917e-5 -5.43654e-8 1.81175e-6 7.36287e-8"/>
          <geom name="r_upper_arm_col" class="collision" pos="-0.00735 0 -0.0267" size="0.02825 0.012 0.03915"/>
          <geom name="r_upper_arm_vis" class="visual" material="metal" pos="-0.00735 0 -0.0267" size="0.02 0.011 0.036"/>
          <body name="r_forearm" pos="0 0 -0.0593">
            <joint name="r_elbow" axis="1 0 0" range="-1.68948 2.17293"/>  <!-- -96.8 .. 124.5 deg -->
            <inertial pos="-0.005629 -0.000675 -0.017378" mass="0.060"
                      fullinertia="2.03338e-5 2.39518e-5 9.66407e-6 9.85891e-8 -1.31239e-6 -1.0281e-6"/>
            <geom name="r_forearm_col" class="collision" pos="-0.00645 0 -0.03085" size="0.01845 0.012 0.04285"/>
            <geom name="r_forearm_vis" class="visual" pos="-0.00645 0 -0.028" size="0.016 0.011 0.03"/>
            <geom name="r_hand_vis" class="visual" material="metal" pos="-0.004 0 -0.064" size="0.012 0.008 0.009"/>
            <geom name="r_elbow_vis" class="servo" pos="0 0 0" zaxis="1 0 0" size="0.01 0.012"/>
            <site name="r_hand_tip" pos="0 0 -0.07"/>
          </body>
        </body>
      </body>

      <!-- left leg -->
      <body name="l_hip" pos="0 0.023 0.014">
        <joint name="l_hip_roll" axis="-1 0 0" range="-1.68948 0.33336"/>  <!-- -96.8 .. 19.1 deg -->
        <inertial pos="0.002342 0.004949 -0.021901" mass="0.010"
                  fullinertia="3.56787e-6 3.55807e-6 4.66035e-6 -2.61591e-7 4.93299e-7 5.42561e-7"/>
        <geom name="l_hip_col" class="collision" pos="-0.001 0.005 -0.022" size="0.028 0.0285 0.028"/>
        <geom name="l_hip_vis" class="servo" pos="0 0.008 -0.022" size="0.018 0.012 0.018"/>
        <body name="l_thigh" pos="0.0064 0 -0.045">
          <joint name="l_hip_pitch" axis="0 -1 0" range="-1.96524 1.68948"/>  <!-- -112.6 .. 96.8 deg -->
          <inertial pos="3.7e-5 0.008875 -0.020866" mass="0.096"
                    fullinertia="5.57465e-5 3.99267e-5 2.44378e-5 -8.39696e-8 1.09262e-7 1.78229e-6"/>
          <geom name="l_thigh_col" class="collision" pos="0 0.00735 -0.02575" size="0.012 0.02825 0.03875"/>
          <geom name="l_thigh_vis" class="visual" material="metal" pos="0 0.00735 -0.028" size="0.011 0.02 0.033"/>
          <body name="l_shank" pos="0 0 -0.059">
            <joint name="l_knee" axis="0 -1 0" range="-2.29685 0.94597"/>  <!-- -131.6 .. 54.2 deg -->
            <inertial pos="0.007016 0.00834 -0.03388" mass="0.170"
                      fullinertia="1.30058e-4 1.43687e-4 5.31506e-5 7.48218e-7 -1.76766e-6 1.35974e-6"/>
            <geom name="l_shank_col" class="collision" pos="0.0094 0.0065 -0.0295" size="0.0239 0.0184 0.0435"/>
            <geom name="l_shank_vis" class="visual" pos="0.0094 0.0065 -0.0295" size="0.021 0.017 0.038"/>
            <geom name="l_knee_vis" class="servo" pos="0 0.006 0" zaxis="0 1 0" size="0.011 0.016"/>
            <body name="l_ankle" pos="0 0 -0.0583">
              <joint name="l_ankle_pitch" axis="0 1 0" range="-1.40674 1.74358"/>  <!-- -80.6 .. 99.9 deg -->
              <inertial pos="0.00259 0.004257 -0.019681" mass="0.012"
                        fullinertia="5.11243e-6 4.48398e-6 5.61436e-6 8.8618e-8 2.99851e-7 -7.06933e-7"/>
              <geom name="l_ankle_col" class="collision" pos="0.0046 0.00645 -0.0222" size="0.0255 0.02735 0.028"/>
              <geom name="l_ankle_vis" class="servo" pos="0.0046 0.00645 -0.024" size="0.018 0.016 0.018"/>
              <body name="l_foot" pos="-0.0064 0 -0.0442">
                <joint name="l_ankle_roll" axis="-1 0 0" range="-0.45553 0.57770"/>  <!-- -26.1 .. 33.1 deg -->
                <inertial pos="0.011881 0.016436 -0.002142" mass="0.090"
                          fullinertia="3.66769e-5 4.9611e-5 7.16245e-5 1.69478e-7 4.49318e-7 -1.90379e-6"/>
                <geom name="l_sole_col" class="collision" pos="0.0128 0.010 -0.0125" size="0.05 0.0305 0.0039"/>
                <geom name="l_sole_vis" class="visual" material="metal" pos="0.0128 0.010 -0.0125" size="0.05 0.0305 0.0039"/>
                <site name="l_sole" pos="0.0128 0.010 -0.0164"/>
                <geom name="l_foot_vis" class="visual" pos="0.004 0.006 0.0" size="0.022 0.018 0.0086"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg -->
      <body name="r_hip" pos="0 -0.023 0.014">
        <joint name="r_hip_roll" axis="-1 0 0" range="-0.33336 1.68948"/>  <!-- -19.1 .. 96.8 deg -->
        <inertial pos="0.002342 -0.004949 -0.021901" mass="0.010"
                  fullinertia="3.56787e-6 3.55807e-6 4.66035e-6 2.61591e-7 4.93299e-7 -5.42561e-7"/>
        <geom name="r_hip_col" class="collision" pos="-0.001 -0.005 -0.022" size="0.028 0.0285 0.028"/>
        <geom name="r_hip_vis" class="servo" pos="0 -0.008 -0.022" size="0.018 0.012 0.018"/>
        <body name="r_thigh" pos="0.0064 0 -0.045">
          <joint name="r_hip_pitch" axis="0 1 0" range="-1.68948 1.96524"/>  <!-- -96.8 .. 112.6 deg -->
          <inertial pos="0 -0.0089 -0.021" mass="0.096"
                    fullinertia="5.61397e-5 4.03198e-5 2.44378e-5 8.39696e-8 1.08804e-7 -1.77151e-6"/>
          <geom name="r_thigh_col" class="collision" pos="0 -0.00735 -0.02575" size="0.012 0.02825 0.03875"/>
          <geom name="r_thigh_vis" class="visual" material="metal" pos="0 -0.00735 -0.028" size="0.011 0.02 0.033"/>
          <body name="r_shank" pos="0 0 -0.059">
            <joint name="r_knee" axis="0 1 0" range="-0.94597 2.29685"/>  <!-- -54.2 .. 131.6 deg -->
            <inertial pos="0.007016 -0.00835 -0.03388" mass="0.170"
                      fullinertia="1.30273e-4 1.43687e-4 5.3366e-5 -7.52284e-7 -1.76766e-6 -1.36713e-6"/>
            <geom name="r_shank_col" class="collision" pos="0.0094 -0.0065 -0.0295" size="0.0239 0.0184 0.0435"/>
            <geom name="r_shank_vis" class="visual" pos="0.0094 -0.0065 -0.0295" size="0.021 0.017 0.038"/>
            <geom name="r_knee_vis" class="servo" pos="0 -0.006 0" zaxis="0 1 0" size="0.011 0.016"/>
            <body name="r_ankle" pos="0 0 -0.0583">
              <joint name="r_ankle_pitch" axis="0 -1 0" range="-1.74358 1.40674"/>  <!-- -99.9 .. 80.6 deg -->
              <inertial pos="0.002661 -0.005324 -0.019955" mass="0.012"
                        fullinertia="5.29755e-6 4.53765e-6 5.86413e-6 -1.22323e-7 2.99327e-7 8.70152e-7"/>
              <geom name="r_ankle_col" class="collision" pos="0.0046 -0.00645 -0.0222" size="0.0255 0.02735 0.028"/>
              <geom name="r_ankle_vis" class="servo" pos="0.0046 -0.00645 -0.024" size="0.018 0.016 0.018"/>
              <body name="r_foot" pos="-0.0064 0 -0.0442">
                <joint name="r_ankle_roll" axis="-1 0 0" range="-0.57770 0.45553"/>  <!-- -33.1 .. 26.1 deg -->
                <inertial pos="0.011881 -0.016436 -0.002142" mass="0.090"
                          fullinertia="3.66769e-5 4.9611e-5 7.16245e-5 -1.69478e-7 4.49318e-7 1.90379e-6"/>
                <geom name="r_sole_col" class="collision" pos="0.0128 -0.010 -0.0125" size="0.05 0.0305 0.0039"/>
                <geom name="r_sole_vis" class="visual" material="metal" pos="0.0128 -0.010 -0.0125" size="0.05 0.0305 0.0039"/>
                <site name="r_sole" pos="0.0128 -0.010 -0.0164"/>
                <geom name="r_foot_vis" class="visual" pos="0.004 -0.006 0.0" size="0.022 0.018 0.0086"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="khr2hv" name="neck_yaw" joint="neck_yaw"/>
    <position class="khr2hv" name="l_shoulder_pitch" joint="l_shoulder_pitch"/>
    <position class="khr2hv" name="l_shoulder_roll" joint="l_shoulder_roll"/>
    <position class="khr2hv" name="l_elbow" joint="l_elbow"/>
    <position class="khr2hv" name="r_shoulder_pitch" joint="r_shoulder_pitch"/>
    <position class="khr2hv" name="r_shoulder_roll" joint="r_shoulder_roll"/>
    <position class="khr2hv" name="r_elbow" joint="r_elbow"/>
    <position class="khr2hv" name="l_hip_roll" joint="l_hip_roll"/>
    <position class="khr2hv" name="l_hip_pitch" joint="l_hip_pitch"/>
    <position class="khr2hv" name="l_knee" joint="l_knee"/>
    <position class="khr2hv" name="l_ankle_pitch" joint="l_ankle_pitch"/>
    <position class="khr2hv" name="l_ankle_roll" joint="l_ankle_roll"/>
    <position class="khr2hv" name="r_hip_roll" joint="r_hip_roll"/>
    <position class="khr2hv" name="r_hip_pitch" joint="r_hip_pitch"/>
    <position class="khr2hv" name="r_knee" joint="r_knee"/>
    <position class="khr2hv" name="r_ankle_pitch" joint="r_ankle_pitch"/>
    <position class="khr2hv" name="r_ankle_roll" joint="r_ankle_roll"/>
  </actuator>

  <sensor>
    <jointpos name="neck_yaw_pos" joint="neck_yaw"/>
    <jointpos name="l_shoulder_pitch_pos" joint="l_shoulder_pitch"/>
    <jointpos name="l_shoulder_roll_pos" joint="l_shoulder_roll"/>
    <jointpos name="l_elbow_pos" joint="l_elbow"/>
    <jointpos name="r_shoulder_pitch_pos" joint="r_shoulder_pitch"/>
    <jointpos name="r_shoulder_roll_pos" joint="r_shoulder_roll"/>
    <jointpos name="r_elbow_pos" joint="r_elbow"/>
    <jointpos name="l_hip_roll_pos" joint="l_hip_roll"/>
    <jointpos name="l_hip_pitch_pos" joint="l_hip_pitch"/>
    <jointpos name="l_knee_pos" joint="l_knee"/>
    <jointpos name="l_ankle_pitch_pos" joint="l_ankle_pitch"/>
    <jointpos name="l_ankle_roll_pos" joint="l_ankle_roll"/>
    <jointpos name="r_hip_roll_pos" joint="r_hip_roll"/>
    <jointpos name="r_hip_pitch_pos" joint="r_hip_pitch"/>
    <jointpos name="r_knee_pos" joint="r_knee"/>
    <jointpos name="r_ankle_pitch_pos" joint="r_ankle_pitch"/>
    <jointpos name="r_ankle_roll_pos" joint="r_ankle_roll"/>
    <accelerometer name="RCB3_K_ACCELEROMETER" site="imu"/>
    <gyro name="RCB3_K_GYRO" site="imu"/>
    <framequat name="torso_quat" objtype="body" objname="torso"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.2089 1 0 0 0  0 0 0 0 0 0 0  0 0 0 0 0  0 0 0 0 0"
         ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
