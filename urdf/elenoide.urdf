<?xml version="1.0"?>
<!--
  ======================================================================================
  Elenoide (TU Darmstadt pneumatic android): APPROXIMATE description.
  No public description of the real robot exists. This file is a stand-in of human
  proportions and MUST BE REPLACED by the real robot's description (measured link
  lengths, joint axes, offsets, limits and masses) before it is used on the robot.
  ======================================================================================

  * Proportions: a 1.70 m adult with female-ish proportions, standing. Shoulder joints
    1.400 m above the floor and 0.180 m either side of the midline; upper arm 0.290 m
    (shoulder to elbow), forearm 0.240 m (elbow to wrist), palm centre `R_palm` /
    `L_palm` 0.080 m beyond the wrist: shoulder to palm 0.610 m with the arm straight.
  * Frames: REP-103 (x forward, y left, z up). Root `base_footprint` is on the floor
    between the feet. `base_link` is the PELVIS (Kinect SpineBase, the origin of the
    handshake_ros body frame), 0.900 m above the floor. `torso` is fixed to base_link
    (same origin); the legs are fixed; the neck has 2 DoF (head_yaw, head_pitch).
  * Arms: joints chosen to match the canonical human arm of
    handshake_ros/core/arm_chain.py. The first four joints ARE that chain: shoulder pitch
    about y, shoulder roll about z, upper-arm twist (shoulder yaw) about the upper-arm
    axis x, elbow flexion about z; then forearm twist (pronation/supination) about the
    forearm axis x at the elbow, and wrist flexion (about z) and deviation (about y).
    At zero the arm points straight forward (+x), palm facing the body midline, thumb up
    (a handshake hand). Right arm, positive angles: pitch lowers the arm, roll swings it
    towards the midline (negative = abduction), twist turns the forearm of a bent elbow
    up (0 = forearm across the chest, about pi/2 = neutral rotation), elbow flexes,
    forearm twist supinates, wrist flexes towards the palm, deviation is ulnar.
  * Left arm: the mirror image in the x-z plane with the SAME axes (like Pepper), so a
    mirrored posture has the right arm's values with roll, twist, elbow, forearm twist and
    wrist flexion negated (pitch and wrist deviation unchanged); limits mirrored the same
    way.
  * Limits: human ranges of motion; velocity limits low (pneumatic muscles: 1.5 rad/s at
    the shoulder, 2.0 at elbow and forearm, 2.5 at the wrist). Efforts, masses (about
    52 kg in total) and inertias are rough solid-shape estimates. PRIMITIVE shapes only.
-->
<robot name="elenoide">
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="skin"><color rgba="0.93 0.78 0.68 1"/></material>
  <material name="cloth"><color rgba="0.25 0.3 0.45 1"/></material>
  <!-- Root: the floor, between the feet. Frame links (no shapes) carry a
       negligible inertial so that pybullet does not give them 1 kg. -->
  <link name="base_footprint">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- Pelvis (SpineBase) 0.900 m above the floor. -->
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.900" rpy="0 0 0"/>
  </joint>
  <!-- Pelvis. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="9"/>
      <inertia ixx="0.096" ixy="0" ixz="0" iyy="0.0492" iyz="0" izz="0.1068"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.2 0.32 0.16"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.2 0.32 0.16"/></geometry>
    </collision>
  </link>
  <!-- Torso, fixed to the pelvis (same origin). -->
  <joint name="torso_joint" type="fixed">
    <parent link="base_link"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Abdomen and chest (z 0.06 to 0.48) and neck. -->
  <link name="torso">
    <inertial>
      <origin xyz="-0.01 0 0.27" rpy="0 0 0"/>
      <mass value="16"/>
      <inertia ixx="0.3552" ixy="0" ixz="0" iyy="0.2997" iyz="0" izz="0.1845"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0.27" rpy="0 0 0"/>
      <geometry><box size="0.22 0.3 0.42"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0.27" rpy="0 0 0"/>
      <geometry><box size="0.22 0.3 0.42"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.525" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.525" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <!-- ===================== Head (2 DoF) ===================== -->
  <joint name="head_yaw" type="revolute">
    <parent link="torso"/>
    <child link="neck"/>
    <origin xyz="0 0 0.57" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="5" velocity="2"/>
  </joint>
  <link name="neck">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="head_pitch" type="revolute">
    <parent link="neck"/>
    <child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.6" effort="5" velocity="2"/>
  </joint>
  <!-- Head: top 1.69 m above the floor. -->
  <link name="head">
    <inertial>
      <origin xyz="0.01 0 0.11" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.01936" ixy="0" ixz="0" iyy="0.01936" iyz="0" izz="0.01936"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
    </collision>
  </link>
  <!-- ===================== Legs (fixed) ===================== -->
  <!-- Right leg, fixed: hip 0.85 m above the floor. -->
  <joint name="R_leg_joint" type="fixed">
    <parent link="base_link"/>
    <child link="R_leg"/>
    <origin xyz="0 -0.09 -0.05" rpy="0 0 0"/>
  </joint>
  <link name="R_leg">
    <inertial>
      <origin xyz="0 0 -0.33" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.4915" ixy="0" ixz="0" iyy="0.4915" iyz="0" izz="0.0196"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.42"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.42"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.61" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.38"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.61" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.38"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.05 0 -0.825" rpy="0 0 0"/>
      <geometry><box size="0.24 0.09 0.05"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 -0.825" rpy="0 0 0"/>
      <geometry><box size="0.24 0.09 0.05"/></geometry>
    </collision>
  </link>
  <!-- Left leg, fixed: hip 0.85 m above the floor. -->
  <joint name="L_leg_joint" type="fixed">
    <parent link="base_link"/>
    <child link="L_leg"/>
    <origin xyz="0 0.09 -0.05" rpy="0 0 0"/>
  </joint>
  <link name="L_leg">
    <inertial>
      <origin xyz="0 0 -0.33" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.4915" ixy="0" ixz="0" iyy="0.4915" iyz="0" izz="0.0196"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.42"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.42"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.61" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.38"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.61" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.38"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.05 0 -0.825" rpy="0 0 0"/>
      <geometry><box size="0.24 0.09 0.05"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 -0.825" rpy="0 0 0"/>
      <geometry><box size="0.24 0.09 0.05"/></geometry>
    </collision>
  </link>
  <!-- ===================== Right arm ===================== -->
  <!-- Shoulder joint centre: 1.40 m above the floor. -->
  <joint name="R_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="R_shoulder"/>
    <origin xyz="0 -0.18 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="2.44" effort="40" velocity="1.5"/>
  </joint>
  <link name="R_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="R_shoulder_roll" type="revolute">
    <parent link="R_shoulder"/>
    <child link="R_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="0.7" effort="40" velocity="1.5"/>
  </joint>
  <link name="R_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- Upper-arm twist about the upper-arm axis (x). -->
  <joint name="R_shoulder_yaw" type="revolute">
    <parent link="R_shoulder_roll_link"/>
    <child link="R_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="2.8" effort="20" velocity="1.5"/>
  </joint>
  <link name="R_upper_arm">
    <inertial>
      <origin xyz="0.145 0 0" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.001721" ixy="0" ixz="0" iyy="0.009021" iyz="0" izz="0.009021"/>
    </inertial>
    <visual>
      <origin xyz="0.145 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045" length="0.24"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0.145 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045" length="0.24"/></geometry>
    </collision>
  </link>
  <!-- Elbow: 0.29 m along the upper arm. -->
  <joint name="R_elbow_flexion" type="revolute">
    <parent link="R_upper_arm"/>
    <child link="R_elbow"/>
    <origin xyz="0.29 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="2.44" effort="20" velocity="2"/>
  </joint>
  <link name="R_elbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="9.6e-05" ixy="0" ixz="0" iyy="9.6e-05" iyz="0" izz="9.6e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <!-- Pronation / supination about the forearm axis (x). -->
  <joint name="R_forearm_twist" type="revolute">
    <parent link="R_elbow"/>
    <child link="R_forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.4" upper="1.4" effort="5" velocity="2"/>
  </joint>
  <link name="R_forearm">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.0006738" ixy="0" ixz="0" iyy="0.004004" iyz="0" izz="0.004004"/>
    </inertial>
    <visual>
      <origin xyz="0.12 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0.12 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
    </collision>
  </link>
  <!-- Wrist: 0.24 m along the forearm. -->
  <joint name="R_wrist_flexion" type="revolute">
    <parent link="R_forearm"/>
    <child link="R_wrist"/>
    <origin xyz="0.24 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.4" effort="5" velocity="2.5"/>
  </joint>
  <link name="R_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.8e-05" ixy="0" ixz="0" iyy="1.8e-05" iyz="0" izz="1.8e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="R_wrist_deviation" type="revolute">
    <parent link="R_wrist"/>
    <child link="R_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.35" upper="0.52" effort="5" velocity="2.5"/>
  </joint>
  <!-- Hand (palm and fingers) as one flat box, palm normal along y. -->
  <link name="R_hand">
    <inertial>
      <origin xyz="0.085 0 0" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.0003047" ixy="0" ixz="0" iyy="0.001355" iyz="0" izz="0.001118"/>
    </inertial>
    <visual>
      <origin xyz="0.085 0 0" rpy="0 0 0"/>
      <geometry><box size="0.17 0.03 0.085"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0.085 0 0" rpy="0 0 0"/>
      <geometry><box size="0.17 0.03 0.085"/></geometry>
    </collision>
  </link>
  <!-- End effector: palm centre, 0.08 m beyond the wrist. -->
  <joint name="R_palm_joint" type="fixed">
    <parent link="R_hand"/>
    <child link="R_palm"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
  <link name="R_palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- ===================== Left arm ===================== -->
  <!-- Shoulder joint centre: 1.40 m above the floor. -->
  <joint name="L_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="L_shoulder"/>
    <origin xyz="0 0.18 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="2.44" effort="40" velocity="1.5"/>
  </joint>
  <link name="L_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="L_shoulder_roll" type="revolute">
    <parent link="L_shoulder"/>
    <child link="L_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="1.57" effort="40" velocity="1.5"/>
  </joint>
  <link name="L_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- Upper-arm twist about the upper-arm axis (x). -->
  <joint name="L_shoulder_yaw" type="revolute">
    <parent link="L_shoulder_roll_link"/>
    <child link="L_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="0.4" effort="20" velocity="1.5"/>
  </joint>
  <link name="L_upper_arm">
    <inertial>
      <origin xyz="0.145 0 0" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.001721" ixy="0" ixz="0" iyy="0.009021" iyz="0" izz="0.009021"/>
    </inertial>
    <visual>
      <origin xyz="0.145 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045" length="0.24"/></geometry>
      <material name="cloth"/>
    </visual>
    <collision>
      <origin xyz="0.145 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045" length="0.24"/></geometry>
    </collision>
  </link>
  <!-- Elbow: 0.29 m along the upper arm. -->
  <joint name="L_elbow_flexion" type="revolute">
    <parent link="L_upper_arm"/>
    <child link="L_elbow"/>
    <origin xyz="0.29 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.44" upper="0" effort="20" velocity="2"/>
  </joint>
  <link name="L_elbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="9.6e-05" ixy="0" ixz="0" iyy="9.6e-05" iyz="0" izz="9.6e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <!-- Pronation / supination about the forearm axis (x). -->
  <joint name="L_forearm_twist" type="revolute">
    <parent link="L_elbow"/>
    <child link="L_forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.4" upper="1.4" effort="5" velocity="2"/>
  </joint>
  <link name="L_forearm">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.0006738" ixy="0" ixz="0" iyy="0.004004" iyz="0" izz="0.004004"/>
    </inertial>
    <visual>
      <origin xyz="0.12 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0.12 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
    </collision>
  </link>
  <!-- Wrist: 0.24 m along the forearm. -->
  <joint name="L_wrist_flexion" type="revolute">
    <parent link="L_forearm"/>
    <child link="L_wrist"/>
    <origin xyz="0.24 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4" upper="1.2" effort="5" velocity="2.5"/>
  </joint>
  <link name="L_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.8e-05" ixy="0" ixz="0" iyy="1.8e-05" iyz="0" izz="1.8e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="L_wrist_deviation" type="revolute">
    <parent link="L_wrist"/>
    <child link="L_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.35" upper="0.52" effort="5" velocity="2.5"/>
  </joint>
  <!-- Hand (palm and fingers) as one flat box, palm normal along y. -->
  <link name="L_hand">
    <inertial>
      <origin xyz="0.085 0 0" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.0003047" ixy="0" ixz="0" iyy="0.001355" iyz="0" izz="0.001118"/>
    </inertial>
    <visual>
      <origin xyz="0.085 0 0" rpy="0 0 0"/>
      <geometry><box size="0.17 0.03 0.085"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0.085 0 0" rpy="0 0 0"/>
      <geometry><box size="0.17 0.03 0.085"/></geometry>
    </collision>
  </link>
  <!-- End effector: palm centre, 0.08 m beyond the wrist. -->
  <joint name="L_palm_joint" type="fixed">
    <parent link="L_hand"/>
    <child link="L_palm"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L_palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
</robot>
