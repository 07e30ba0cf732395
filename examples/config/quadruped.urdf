<?xml version="1.0"?>
<!-- The paper's quadruped as a URDF (our own file): 19 kg in all, whole-body
     inertia diag(0.09, 0.60, 0.67) kg m^2 about the centre of mass, a
     0.6 x 0.2 x 0.1 m trunk, hips (thigh joints) at (+-0.3, +-0.1) m level
     with the centre of mass, 0.22 m links, 0.02 m feet, 40 N m joints: the
     model of quadruped.ini. The hips carry the motors (1 kg each, level with
     the centre of mass); the links are light (0.02 kg thigh, 0.005 kg shank,
     0.001 kg foot: the paper's inertia, ixx + iyy only 0.02 above izz, leaves
     room for little mass below the hips); the ab/adduction axes sit 0.025 m
     inboard of the thigh joints. The trunk's mass, centre and inertia are what
     leaves the whole robot with the paper's numbers
     (tests/legged/test_urdf_import.cpp checks it against quadruped.ini). -->
<robot name="quadruped">
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0.00115198711063373"/>
      <mass value="14.896"/>
      <inertia ixx="0.0613061735678482" ixy="0" ixz="0" iyy="0.225486173567848" iyz="0" izz="0.27628055"/>
    </inertial>
    <collision>
      <geometry><box size="0.6 0.2 0.1"/></geometry>
    </collision>
  </link>
  <joint name="FL_hip_joint" type="revolute">
    <origin xyz="0.3 0.075 0"/>
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" lower="-0.8" upper="0.8" velocity="20"/>
  </joint>
  <link name="FL_hip">
    <inertial><mass value="1"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="FL_thigh_joint" type="revolute">
    <origin xyz="0 0.025 0"/>
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="-1.6" upper="1.6" velocity="20"/>
  </joint>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.02"/>
      <inertia ixx="8.26666666666667e-05" ixy="0" ixz="0" iyy="8.26666666666667e-05" iyz="0" izz="4e-06"/>
    </inertial>
  </link>
  <joint name="FL_knee_joint" type="revolute">
    <origin xyz="0 0 -0.22"/>
    <parent link="FL_thigh"/>
    <child link="FL_shank"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="0" upper="2.6" velocity="20"/>
  </joint>
  <link name="FL_shank">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.005"/>
      <inertia ixx="2.04479166666667e-05" ixy="0" ixz="0" iyy="2.04479166666667e-05" iyz="0" izz="5.625e-07"/>
    </inertial>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.22"/>
    <parent link="FL_shank"/>
    <child link="FL_foot"/>
  </joint>
  <link name="FL_foot">
    <inertial><mass value="0.001"/><inertia ixx="3e-07" ixy="0" ixz="0" iyy="3e-07" iyz="0" izz="3e-07"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.3 -0.075 0"/>
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" lower="-0.8" upper="0.8" velocity="20"/>
  </joint>
  <link name="FR_hip">
    <inertial><mass value="1"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.025 0"/>
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="-1.6" upper="1.6" velocity="20"/>
  </joint>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.02"/>
      <inertia ixx="8.26666666666667e-05" ixy="0" ixz="0" iyy="8.26666666666667e-05" iyz="0" izz="4e-06"/>
    </inertial>
  </link>
  <joint name="FR_knee_joint" type="revolute">
    <origin xyz="0 0 -0.22"/>
    <parent link="FR_thigh"/>
    <child link="FR_shank"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="0" upper="2.6" velocity="20"/>
  </joint>
  <link name="FR_shank">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.005"/>
      <inertia ixx="2.04479166666667e-05" ixy="0" ixz="0" iyy="2.04479166666667e-05" iyz="0" izz="5.625e-07"/>
    </inertial>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.22"/>
    <parent link="FR_shank"/>
    <child link="FR_foot"/>
  </joint>
  <link name="FR_foot">
    <inertial><mass value="0.001"/><inertia ixx="3e-07" ixy="0" ixz="0" iyy="3e-07" iyz="0" izz="3e-07"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="RL_hip_joint" type="revolute">
    <origin xyz="-0.3 0.075 0"/>
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" lower="-0.8" upper="0.8" velocity="20"/>
  </joint>
  <link name="RL_hip">
    <inertial><mass value="1"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="RL_thigh_joint" type="revolute">
    <origin xyz="0 0.025 0"/>
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="-1.6" upper="1.6" velocity="20"/>
  </joint>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.02"/>
      <inertia ixx="8.26666666666667e-05" ixy="0" ixz="0" iyy="8.26666666666667e-05" iyz="0" izz="4e-06"/>
    </inertial>
  </link>
  <joint name="RL_knee_joint" type="revolute">
    <origin xyz="0 0 -0.22"/>
    <parent link="RL_thigh"/>
    <child link="RL_shank"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="0" upper="2.6" velocity="20"/>
  </joint>
  <link name="RL_shank">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.005"/>
      <inertia ixx="2.04479166666667e-05" ixy="0" ixz="0" iyy="2.04479166666667e-05" iyz="0" izz="5.625e-07"/>
    </inertial>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.22"/>
    <parent link="RL_shank"/>
    <child link="RL_foot"/>
  </joint>
  <link name="RL_foot">
    <inertial><mass value="0.001"/><inertia ixx="3e-07" ixy="0" ixz="0" iyy="3e-07" iyz="0" izz="3e-07"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="RR_hip_joint" type="revolute">
    <origin xyz="-0.3 -0.075 0"/>
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" lower="-0.8" upper="0.8" velocity="20"/>
  </joint>
  <link name="RR_hip">
    <inertial><mass value="1"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="RR_thigh_joint" type="revolute">
    <origin xyz="0 -0.025 0"/>
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="-1.6" upper="1.6" velocity="20"/>
  </joint>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.02"/>
      <inertia ixx="8.26666666666667e-05" ixy="0" ixz="0" iyy="8.26666666666667e-05" iyz="0" izz="4e-06"/>
    </inertial>
  </link>
  <joint name="RR_knee_joint" type="revolute">
    <origin xyz="0 0 -0.22"/>
    <parent link="RR_thigh"/>
    <child link="RR_shank"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="0" upper="2.6" velocity="20"/>
  </joint>
  <link name="RR_shank">
    <inertial>
      <origin xyz="0 0 -0.11"/>
      <mass value="0.005"/>
      <inertia ixx="2.04479166666667e-05" ixy="0" ixz="0" iyy="2.04479166666667e-05" iyz="0" izz="5.625e-07"/>
    </inertial>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.22"/>
    <parent link="RR_shank"/>
    <child link="RR_foot"/>
  </joint>
  <link name="RR_foot">
    <inertial><mass value="0.001"/><inertia ixx="3e-07" ixy="0" ixz="0" iyy="3e-07" iyz="0" izz="3e-07"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
</robot>
