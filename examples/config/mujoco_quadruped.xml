<!-- A 16 kg quadruped written for MuJoCo by hand for mcts_gait (not produced
     by its generator): capsule legs carrying 37.5 % of the mass, joint
     damping, armature, friction loss and limits, its own joint names (the
     right legs' ab/adduction axes mirrored, the knees turning about -y),
     ranges in degrees (MJCF's default), motors with a gear, an IMU (a gyro
     and an accelerometer on a trunk site). Each thigh
     carries its knee motor at the hip (a 0.5 kg cylinder) and a 0.3 kg
     capsule, as Go1, A1 and the Mini Cheetah put the knee's actuator at the
     hip; a thigh whose 0.8 kg spread along its length swung too much mass
     for the controller (docs/design-notes.md, "Simulator and engines").
     No floor: the simulator adds one when the world has none. Walked by
     examples/config/mujoco_quadruped.ini. -->
<mujoco model="handwritten quadruped">
  <compiler angle="degree" autolimits="true"/>
  <!-- Elliptic friction cones with impratio 100, as MuJoCo Menagerie's
       legged robots have them (and the simulator's generated model): MuJoCo's
       default pyramidal cone lets a loaded foot slide a little. -->
  <option timestep="0.002" cone="elliptic" impratio="100"/>
  <default>
    <joint type="hinge" damping="0.1" armature="0.01" frictionloss="0.05" limited="true"/>
    <!-- The robot's geoms touch the floor, never each other. -->
    <geom contype="1" conaffinity="0" friction="0.8 0.005 0.0001"/>
    <motor ctrllimited="true" gear="10"/>
    <default class="abduction"><joint axis="1 0 0" range="-40 40"/></default>
    <default class="abduction_mirrored"><joint axis="-1 0 0" range="-40 40"/></default>
    <default class="hip"><joint axis="0 1 0" range="-95 95"/></default>
    <default class="knee"><joint axis="0 -1 0" range="-155 -8"/></default>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 0.4">
      <freejoint name="floating_base"/>
      <inertial pos="0 0 0" mass="10" diaginertia="0.07 0.22 0.26"/>
      <geom name="torso_box" type="box" size="0.25 0.12 0.06"/>
      <!-- The IMU: off the centre and turned half a turn about z (its x
           axis points back), as a board may be mounted; the simulator reads
           these two sensors as the robot's IMU. -->
      <site name="imu" pos="-0.06 0.03 0.04" euler="0 0 180" size="0.01"/>

      <body name="front_left_shoulder" pos="0.24 0.08 0">
        <joint name="front_left_abduction" class="abduction"/>
        <geom type="cylinder" size="0.035 0.025" euler="90 0 0" mass="0.5"/>
        <body name="front_left_upper" pos="0 0.06 0">
          <joint name="front_left_hip" class="hip"/>
          <geom type="cylinder" size="0.04 0.03" euler="90 0 0" mass="0.5"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
          <body name="front_left_lower" pos="0 0 -0.2">
            <joint name="front_left_knee" class="knee"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.16" size="0.015" mass="0.18"/>
            <geom name="front_left_toe" type="sphere" pos="0 0 -0.2" size="0.02" mass="0.02"/>
          </body>
        </body>
      </body>

      <body name="front_right_shoulder" pos="0.24 -0.08 0">
        <joint name="front_right_abduction" class="abduction_mirrored"/>
        <geom type="cylinder" size="0.035 0.025" euler="90 0 0" mass="0.5"/>
        <body name="front_right_upper" pos="0 -0.06 0">
          <joint name="front_right_hip" class="hip"/>
          <geom type="cylinder" size="0.04 0.03" euler="90 0 0" mass="0.5"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
          <body name="front_right_lower" pos="0 0 -0.2">
            <joint name="front_right_knee" class="knee"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.16" size="0.015" mass="0.18"/>
            <geom name="front_right_toe" type="sphere" pos="0 0 -0.2" size="0.02" mass="0.02"/>
          </body>
        </body>
      </body>

      <body name="rear_left_shoulder" pos="-0.24 0.08 0">
        <joint name="rear_left_abduction" class="abduction"/>
        <geom type="cylinder" size="0.035 0.025" euler="90 0 0" mass="0.5"/>
        <body name="rear_left_upper" pos="0 0.06 0">
          <joint name="rear_left_hip" class="hip"/>
          <geom type="cylinder" size="0.04 0.03" euler="90 0 0" mass="0.5"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
          <body name="rear_left_lower" pos="0 0 -0.2">
            <joint name="rear_left_knee" class="knee"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.16" size="0.015" mass="0.18"/>
            <geom name="rear_left_toe" type="sphere" pos="0 0 -0.2" size="0.02" mass="0.02"/>
          </body>
        </body>
      </body>

      <body name="rear_right_shoulder" pos="-0.24 -0.08 0">
        <joint name="rear_right_abduction" class="abduction_mirrored"/>
        <geom type="cylinder" size="0.035 0.025" euler="90 0 0" mass="0.5"/>
        <body name="rear_right_upper" pos="0 -0.06 0">
          <joint name="rear_right_hip" class="hip"/>
          <geom type="cylinder" size="0.04 0.03" euler="90 0 0" mass="0.5"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
          <body name="rear_right_lower" pos="0 0 -0.2">
            <joint name="rear_right_knee" class="knee"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.16" size="0.015" mass="0.18"/>
            <geom name="rear_right_toe" type="sphere" pos="0 0 -0.2" size="0.02" mass="0.02"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <!-- Torque motors, gear 10: the joints' torque limits are 25, 30 and 35 N m. -->
  <actuator>
    <motor name="m_fl_abd" joint="front_left_abduction" ctrlrange="-2.5 2.5"/>
    <motor name="m_fl_hip" joint="front_left_hip" ctrlrange="-3 3"/>
    <motor name="m_fl_knee" joint="front_left_knee" ctrlrange="-3.5 3.5"/>
    <motor name="m_fr_abd" joint="front_right_abduction" ctrlrange="-2.5 2.5"/>
    <motor name="m_fr_hip" joint="front_right_hip" ctrlrange="-3 3"/>
    <motor name="m_fr_knee" joint="front_right_knee" ctrlrange="-3.5 3.5"/>
    <motor name="m_rl_abd" joint="rear_left_abduction" ctrlrange="-2.5 2.5"/>
    <motor name="m_rl_hip" joint="rear_left_hip" ctrlrange="-3 3"/>
    <motor name="m_rl_knee" joint="rear_left_knee" ctrlrange="-3.5 3.5"/>
    <motor name="m_rr_abd" joint="rear_right_abduction" ctrlrange="-2.5 2.5"/>
    <motor name="m_rr_hip" joint="rear_right_hip" ctrlrange="-3 3"/>
    <motor name="m_rr_knee" joint="rear_right_knee" ctrlrange="-3.5 3.5"/>
  </actuator>
  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
  </sensor>
</mujoco>
