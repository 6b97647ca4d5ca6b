<!--
  Unitree Aliengo with a front-mounted passive 3-DoF arm (yaw-pitch-pitch) and a payload at the hook.
  Written for MuJoCo 2.2.2 from the physical facts in the project's robot-model specification:
  primitive geoms only, explicit inertials everywhere (geoms carry no mass).

  Conventions: x forward, y left, z up; SI units; angles in radian.

  Choices documented here (keep them fixed across all runs):
  - Leg joints use the uniform parameter set (armature 0.01 kg m^2, damping 0.6 N m s/rad,
    frictionloss 0.2 N m) instead of the per-joint identified values.
  - Thigh range -1.0 .. 3.5 rad (the source model leaves it unlimited).
  - Arm joint ranges: joint 1 +-1.5 rad, joints 2 and 3 +-2.0 rad (never reached while carrying;
    they only stop a runaway arm).
  - Arm stiffness/damping defaults are the damped (D) configuration with k2 = 5 N m/rad:
    k = (10, 5, 10) N m/rad, d = (1, 1.5, 1) N m s/rad. The scenario edits them after loading.
  - Spring reference (springref) of every arm joint is 0: the arm sags under the payload to its
    static equilibrium, whose value is removed before computing oscillation RMS.
  - Distal link (arm_link3) as the lab's arm models give it: 0.25 kg, CoM (0.0194, 0, -0.125),
    principal inertia (0.00205088, 0.0008072, 0.00201255) unscaled; the hook (end effector) 0.04 m
    ahead of and 0.25 m below joint 3, a 0.05 kg near point mass. The arm totals
    0.554 + 0.554 + 0.25 + 0.05 = 1.408 kg.
  - The payload body is shipped with mass 0 (no payload); each scenario sets its mass and inertia
    (solid sphere of radius 0.05 m) after loading. Its CoM is at the hook point.
  - Contact classes: the floor has contype 1 / conaffinity 2, every other geom contype 2 /
    conaffinity 1, so all robot, arm and payload geoms collide with the floor only (no self
    collision, the arm and payload never touch the robot).
  - Friction: elliptic cones with impratio 100, as in the lab's models; floor friction 1.5 (the
    lab's simulator's ground), every other geom 1.0 (a contact uses the larger of its two geoms'
    coefficients, so feet on the floor have 1.5).
  - Keyframe "stand": trunk z 0.3373 m, legs (0, 0.9, -1.8) rad, arm 0. In this pose the foot
    sphere bottoms are at z = 0 (foot centres at trunk z - 0.3108), so the robot starts with its
    feet just touching the floor and settles by the contact penetration only (no drop). The trunk
    body's default position is the same pose, so qpos0 is the standing pose too.
  - Sensors: hook_force / hook_torque (site hook_site, in the payload body, frame = link 3's frame)
    read the force and torque the arm exerts on the payload, in the hook_site frame (at rest:
    +m g upwards); the force acting on the robot at the hook is their negative.
  - Test fixtures, inactive by default: equality "trunk_hold" welds the trunk to the world in the
    qpos0 (standing) pose (fixed-base variant); "arm_hold1..3" fix one arm joint each at the value
    eq_data[0] (relative to qpos0 = 0) so single-joint oscillations can be measured.
-->
<mujoco model="aliengo_arm">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 -9.81" cone="elliptic"
          impratio="100"/>
  <size njmax="600" nconmax="150"/>

  <default>
    <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" rgba="0.6 0.6 0.65 1"/>
    <site rgba="1 0 0 1" group="4"/>
    <default class="hip">
      <joint axis="1 0 0" range="-1.22173 1.22173" armature="0.01" damping="0.6" frictionloss="0.2"/>
      <motor gear="1" ctrlrange="-35.278 35.278"/>
    </default>
    <default class="thigh">
      <joint axis="0 1 0" range="-1.0 3.5" armature="0.01" damping="0.6" frictionloss="0.2"/>
      <motor gear="1" ctrlrange="-35.278 35.278"/>
    </default>
    <default class="calf">
      <joint axis="0 1 0" range="-2.77507 -0.645772" armature="0.01" damping="0.6" frictionloss="0.2"/>
      <motor gear="1" ctrlrange="-44.4 44.4"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.0265" rgba="0.2 0.2 0.2 1"/>
    </default>
    <default class="arm">
      <joint type="hinge" armature="0.01" frictionloss="0" springref="0"/>
      <geom type="capsule" rgba="0.9 0.5 0.1 1"/>
    </default>
    <default class="hold">
      <equality solref="0.004 1" solimp="0.99 0.99 0.001"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid"
          contype="1" conaffinity="2" friction="1.5 0.005 0.0001"/>

    <body name="trunk" pos="0 0 0.3373">
      <freejoint name="root"/>
      <inertial pos="0.00846406 0.00404455 -0.000762916" mass="13.042"
                diaginertia="0.174706 0.161175 0.033357"
                quat="-3.12625e-05 0.708321 0.00247254 0.705886"/>
      <geom name="trunk_geom" type="box" size="0.18 0.075 0.056"/>
      <site name="imu" pos="0 0 0"/>

      <body name="FL_hip" pos="0.2399 0.051 0">
        <inertial pos="-0.022191 0.015144 -1.5e-05" mass="1.993"
                  diaginertia="0.00558695 0.00491009 0.00290132" quat="-0.0135493 0.706835 0.0117635 0.707151"/>
        <joint name="FL_hip_joint" class="hip"/>
        <geom name="FL_hip_geom" type="capsule" size="0.046 0.0209" pos="0 0.083 0"
              quat="0.7071068 0.7071068 0 0"/>
        <body name="FL_thigh" pos="0 0.083 0">
          <inertial pos="-0.005607 -0.003877 -0.048199" mass="0.639"
                    diaginertia="0.0058474 0.00571186 0.000324584" quat="0.717987 -0.031246 -0.0335669 0.694544"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom name="FL_thigh_geom" type="box" size="0.125 0.0187 0.0215" pos="0 0 -0.125"
                quat="0.7071068 0 0.7071068 0"/>
          <body name="FL_calf" pos="0 0 -0.25">
            <inertial pos="0.00215606 4.88427e-05 -0.166671" mass="0.267"
                      diaginertia="0.00690975 0.00689712 5.4885e-05"
                      quat="0.707462 0.00517582 0.00535172 0.706712"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom name="FL_calf_geom" type="box" size="0.125 0.0104 0.008" pos="0 0 -0.125"
                  quat="0.7071068 0 0.7071068 0"/>
            <geom name="FL_foot" class="foot" pos="0 0 -0.25"/>
            <site name="FL_foot_site" pos="0 0 -0.25" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="FR_hip" pos="0.2399 -0.051 0">
        <inertial pos="-0.022191 -0.015144 -1.5e-05" mass="1.993"
                  diaginertia="0.00558695 0.00491009 0.00290132" quat="0.0135493 0.706835 -0.0117635 0.707151"/>
        <joint name="FR_hip_joint" class="hip"/>
        <geom name="FR_hip_geom" type="capsule" size="0.046 0.0209" pos="0 -0.083 0"
              quat="0.7071068 0.7071068 0 0"/>
        <body name="FR_thigh" pos="0 -0.083 0">
          <inertial pos="-0.005607 0.003877 -0.048199" mass="0.639"
                    diaginertia="0.0058474 0.00571186 0.000324584" quat="0.694544 -0.0335669 -0.031246 0.717987"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom name="FR_thigh_geom" type="box" size="0.125 0.0187 0.0215" pos="0 0 -0.125"
                quat="0.7071068 0 0.7071068 0"/>
          <body name="FR_calf" pos="0 0 -0.25">
            <inertial pos="0.00215606 4.88427e-05 -0.166671" mass="0.267"
                      diaginertia="0.00690975 0.00689712 5.4885e-05"
                      quat="0.707462 0.00517582 0.00535172 0.706712"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom name="FR_calf_geom" type="box" size="0.125 0.0104 0.008" pos="0 0 -0.125"
                  quat="0.7071068 0 0.7071068 0"/>
            <geom name="FR_foot" class="foot" pos="0 0 -0.25"/>
            <site name="FR_foot_site" pos="0 0 -0.25" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.2399 0.051 0">
        <inertial pos="0.022191 0.015144 -1.5e-05" mass="1.993"
                  diaginertia="0.00558695 0.00491009 0.00290132" quat="0.0117635 0.707151 -0.0135493 0.706835"/>
        <joint name="RL_hip_joint" class="hip"/>
        <geom name="RL_hip_geom" type="capsule" size="0.046 0.0209" pos="0 0.083 0"
              quat="0.7071068 0.7071068 0 0"/>
        <body name="RL_thigh" pos="0 0.083 0">
          <inertial pos="-0.005607 -0.003877 -0.048199" mass="0.639"
                    diaginertia="0.0058474 0.00571186 0.000324584" quat="0.717987 -0.031246 -0.0335669 0.694544"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom name="RL_thigh_geom" type="box" size="0.125 0.0187 0.0215" pos="0 0 -0.125"
                quat="0.7071068 0 0.7071068 0"/>
          <body name="RL_calf" pos="0 0 -0.25">
            <inertial pos="0.00215606 4.88427e-05 -0.166671" mass="0.267"
                      diaginertia="0.00690975 0.00689712 5.4885e-05"
                      quat="0.707462 0.00517582 0.00535172 0.706712"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom name="RL_calf_geom" type="box" size="0.125 0.0104 0.008" pos="0 0 -0.125"
                  quat="0.7071068 0 0.7071068 0"/>
            <geom name="RL_foot" class="foot" pos="0 0 -0.25"/>
            <site name="RL_foot_site" pos="0 0 -0.25" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.2399 -0.051 0">
        <inertial pos="0.022191 -0.015144 -1.5e-05" mass="1.993"
                  diaginertia="0.00558695 0.00491009 0.00290132" quat="-0.0117635 0.707151 0.0135493 0.706835"/>
        <joint name="RR_hip_joint" class="hip"/>
        <geom name="RR_hip_geom" type="capsule" size="0.046 0.0209" pos="0 -0.083 0"
              quat="0.7071068 0.7071068 0 0"/>
        <body name="RR_thigh" pos="0 -0.083 0">
          <inertial pos="-0.005607 0.003877 -0.048199" mass="0.639"
                    diaginertia="0.0058474 0.00571186 0.000324584" quat="0.694544 -0.0335669 -0.031246 0.717987"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom name="RR_thigh_geom" type="box" size="0.125 0.0187 0.0215" pos="0 0 -0.125"
                quat="0.7071068 0 0.7071068 0"/>
          <body name="RR_calf" pos="0 0 -0.25">
            <inertial pos="0.00215606 4.88427e-05 -0.166671" mass="0.267"
                      diaginertia="0.00690975 0.00689712 5.4885e-05"
                      quat="0.707462 0.00517582 0.00535172 0.706712"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom name="RR_calf_geom" type="box" size="0.125 0.0104 0.008" pos="0 0 -0.125"
                  quat="0.7071068 0 0.7071068 0"/>
            <geom name="RR_foot" class="foot" pos="0 0 -0.25"/>
            <site name="RR_foot_site" pos="0 0 -0.25" size="0.01"/>
          </body>
        </body>
      </body>

      <!-- passive arm: trunk -> link1 (yaw) -> link2 (pitch) -> link3 (pitch) -> hook -->
      <body name="arm_link1" pos="0.285 0 0.13" childclass="arm">
        <inertial pos="0.0248 0 0.0169" mass="0.554"
                  diaginertia="0.001586944 0.001907517 0.001903894"/>
        <joint name="arm_joint1" axis="0 0 1" range="-1.5 1.5" stiffness="10" damping="1"/>
        <geom name="arm_link1_geom" size="0.02" fromto="0 0 0 0.0498 0 0.034"/>
        <body name="arm_link2" pos="0.0498 0 0.034">
          <inertial pos="0.08 0 0.12" mass="0.554" diaginertia="0.00457 0.003831 0.001409"
                    quat="0.9238983 0 0.3826381 0"/>
          <joint name="arm_joint2" pos="0.01 0 0" axis="0 1 0" range="-2.0 2.0"
                 stiffness="5" damping="1.5"/>
          <geom name="arm_link2_geom" size="0.015" fromto="0.01 0 0 0.1817 0 0.1845"/>
          <body name="arm_link3" pos="0.1817 0 0.1845">
            <inertial pos="0.0194 0 -0.125" mass="0.25"
                      diaginertia="0.00205088 0.0008072 0.00201255"
                      quat="0.7160634 0.6980353 0 0"/>
            <joint name="arm_joint3" axis="0 1 0" range="-2.0 2.0" stiffness="10" damping="1"/>
            <geom name="arm_link3_geom" size="0.012" fromto="0 0 0 0.04 0 -0.25"/>
            <body name="hook" pos="0.04 0 -0.25">
              <inertial pos="0 0 0" mass="0.05" diaginertia="2e-06 2e-06 2e-06"/>
              <body name="payload" pos="0 0 0">
                <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                <geom name="payload_geom" type="sphere" size="0.05" rgba="0.2 0.5 0.9 1"/>
                <site name="hook_site" pos="0 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <weld name="trunk_hold" class="hold" body1="trunk" active="false"/>
    <joint name="arm_hold1" class="hold" joint1="arm_joint1" polycoef="0 0 0 0 0" active="false"/>
    <joint name="arm_hold2" class="hold" joint1="arm_joint2" polycoef="0 0 0 0 0" active="false"/>
    <joint name="arm_hold3" class="hold" joint1="arm_joint3" polycoef="0 0 0 0 0" active="false"/>
  </equality>

  <actuator>
    <motor name="FL_hip_motor" joint="FL_hip_joint" class="hip"/>
    <motor name="FL_thigh_motor" joint="FL_thigh_joint" class="thigh"/>
    <motor name="FL_calf_motor" joint="FL_calf_joint" class="calf"/>
    <motor name="FR_hip_motor" joint="FR_hip_joint" class="hip"/>
    <motor name="FR_thigh_motor" joint="FR_thigh_joint" class="thigh"/>
    <motor name="FR_calf_motor" joint="FR_calf_joint" class="calf"/>
    <motor name="RL_hip_motor" joint="RL_hip_joint" class="hip"/>
    <motor name="RL_thigh_motor" joint="RL_thigh_joint" class="thigh"/>
    <motor name="RL_calf_motor" joint="RL_calf_joint" class="calf"/>
    <motor name="RR_hip_motor" joint="RR_hip_joint" class="hip"/>
    <motor name="RR_thigh_motor" joint="RR_thigh_joint" class="thigh"/>
    <motor name="RR_calf_motor" joint="RR_calf_joint" class="calf"/>
  </actuator>

  <sensor>
    <accelerometer name="imu_acc" site="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <framepos name="trunk_pos" objtype="site" objname="imu"/>
    <framequat name="trunk_quat" objtype="site" objname="imu"/>
    <framelinvel name="trunk_linvel" objtype="site" objname="imu"/>
    <jointpos name="arm_q1" joint="arm_joint1"/>
    <jointpos name="arm_q2" joint="arm_joint2"/>
    <jointpos name="arm_q3" joint="arm_joint3"/>
    <jointvel name="arm_dq1" joint="arm_joint1"/>
    <jointvel name="arm_dq2" joint="arm_joint2"/>
    <jointvel name="arm_dq3" joint="arm_joint3"/>
    <force name="hook_force" site="hook_site"/>
    <torque name="hook_torque" site="hook_site"/>
  </sensor>

  <keyframe>
    <key name="stand" qpos="0 0 0.3373 1 0 0 0
                            0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8
                            0 0 0"/>
  </keyframe>
</mujoco>
