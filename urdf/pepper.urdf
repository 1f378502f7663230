<?xml version="1.0"?>
<!--
  Pepper (SoftBank Robotics / Aldebaran), simplified description for handshake_ros.

  * Kinematics: the right-arm joint origins, axes, limits and maximum velocities are the
    numbers of SoftBank's generated Pepper URDF (pepper_description / pepper_robot,
    Apache-2.0), as listed in the table below; the left arm is their mirror image in the
    x-z plane (origins with y negated, roll limits negated, same axes). The source's
    values are rounded to the table's digits (0.00872665 -> 0.00873, 7.33998 -> 7.34,
    9.22756 -> 9.23, 17.3835 -> 17.38). Head and leg joints (HeadYaw, HeadPitch, HipRoll,
    HipPitch, KneePitch) use the same source's origins, axes and position limits; the
    head velocity limits are rounded down (7.0 and 9.0 rad/s).
  * Shapes: PRIMITIVES ONLY (boxes, cylinders, spheres), placed by eye. Pepper's meshes are
    CC BY-NC-ND and are deliberately not used or referenced. Masses (about 28 kg in total)
    and inertias are rough solid-shape estimates, good enough for simulation and gravity
    terms, not identified values.
  * Frames: REP-103 (x forward, y left, z up). `base_link` is Pepper's torso frame (the
    "torso" link of SoftBank's URDF); every arm position used by handshake_ros is expressed
    in it. The root link is `base_footprint`, on the floor below the torso: the fixed
    joint base_footprint_joint puts base_link 0.820 m above it. The legs hang from the
    torso, so base_footprint is exactly on the floor only with HipRoll = HipPitch =
    KneePitch = 0 (the bottom of the wheel base box then touches it).
  * End effector: `r_palm` / `l_palm`, the palm centre, 0.045 m beyond the wrist joint
    along the hand axis (x of r_wrist), i.e. 0.020 m beyond SoftBank's `r_gripper`
    frame (which is 0.025 m beyond the wrist). Orientation as r_wrist.

  Right arm (metres, radians, rad/s; every joint revolute unless fixed):
    joint           parent -> child         origin xyz, rpy           axis   limits           vel
    RShoulderPitch  base_link -> RShoulder  -0.057 -0.14974 0.08682   0 1 0  +-2.08567        7.34
    RShoulderRoll   RShoulder -> RBicep     0 0 0                     0 0 1  -1.56207 -0.00873 9.23
    RElbowYaw       RBicep -> RElbow        0.1812 -0.015 0.00013,
                                            rpy 0 -0.157079 0         1 0 0  +-2.08567        7.34
    RElbowRoll      RElbow -> RForeArm      0 0 0                     0 0 1  0.00873 1.56207  9.23
    RWristYaw       RForeArm -> r_wrist     0.15 0 0                  1 0 0  +-1.82387        17.38
    r_gripper_joint r_wrist -> r_gripper    0.025 0 0                 fixed
    r_palm_joint    r_gripper -> r_palm     0.02 0 0                  fixed (palm centre)
-->
<robot name="pepper">
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="skin"><color rgba="0.93 0.78 0.68 1"/></material>
  <material name="cloth"><color rgba="0.25 0.3 0.45 1"/></material>
  <!-- Root: the floor below the torso (legs at zero). Frame links (no shapes) carry a
       negligible inertial so that pybullet does not give them 1 kg. -->
  <link name="base_footprint">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- The torso frame is 0.820 m above the floor. -->
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.820" rpy="0 0 0"/>
  </joint>
  <!-- Torso (SoftBank's "torso" frame). -->
  <link name="base_link">
    <inertial>
      <origin xyz="-0.04 0 0" rpy="0 0 0"/>
      <mass value="5.4"/>
      <inertia ixx="0.05634" ixy="0" ixz="0" iyy="0.045" iyz="0" izz="0.0405"/>
    </inertial>
    <visual>
      <origin xyz="-0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.18 0.24 0.26"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.18 0.24 0.26"/></geometry>
    </collision>
  </link>
  <!-- ===================== Head ===================== -->
  <joint name="HeadYaw" type="revolute">
    <parent link="base_link"/>
    <child link="Neck"/>
    <origin xyz="-0.038 0 0.1699" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0857" upper="2.0857" effort="5.428" velocity="7"/>
  </joint>
  <link name="Neck">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001819" ixy="0" ixz="0" iyy="0.0001819" iyz="0" izz="0.0001838"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="HeadPitch" type="revolute">
    <parent link="Neck"/>
    <child link="Head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7068" upper="0.6371" effort="2.666" velocity="9"/>
  </joint>
  <link name="Head">
    <inertial>
      <origin xyz="0.01 0 0.11" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.007938" ixy="0" ixz="0" iyy="0.007938" iyz="0" izz="0.007938"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.105"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.11" rpy="0 0 0"/>
      <geometry><sphere radius="0.105"/></geometry>
    </collision>
  </link>
  <!-- ===================== Legs (hip and knee) and wheel base ===================== -->
  <joint name="HipRoll" type="revolute">
    <parent link="base_link"/>
    <child link="Hip"/>
    <origin xyz="0.00002 0 -0.139" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.514872" upper="0.514872" effort="10.1884" velocity="2.27032"/>
  </joint>
  <link name="Hip">
    <inertial>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.002286" ixy="0" ixz="0" iyy="0.002286" iyz="0" izz="0.003185"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.08"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="HipPitch" type="revolute">
    <parent link="Hip"/>
    <child link="Pelvis"/>
    <origin xyz="0 0 -0.079" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.03847" upper="1.03847" effort="19.787" velocity="2.93276"/>
  </joint>
  <link name="Pelvis">
    <inertial>
      <origin xyz="0 0 -0.134" rpy="0 0 0"/>
      <mass value="2.3"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.017" iyz="0" izz="0.006469"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.134" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.268"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.134" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.268"/></geometry>
    </collision>
  </link>
  <joint name="KneePitch" type="revolute">
    <parent link="Pelvis"/>
    <child link="Tibia"/>
    <origin xyz="0 0 -0.268" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.514872" upper="0.514872" effort="27.702" velocity="2.93276"/>
  </joint>
  <!-- Lower leg and omni-wheel base; its bottom (z = -0.334) is the floor. -->
  <link name="Tibia">
    <inertial>
      <origin xyz="-0.02 0 -0.22" rpy="0 0 0"/>
      <mass value="13.5"/>
      <inertia ixx="0.2812" ixy="0" ixz="0" iyy="0.2997" iyz="0" izz="0.3785"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.18"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.18"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.02 0 -0.259" rpy="0 0 0"/>
      <geometry><box size="0.44 0.4 0.15"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.02 0 -0.259" rpy="0 0 0"/>
      <geometry><box size="0.44 0.4 0.15"/></geometry>
    </collision>
  </link>
  <!-- ===================== Right arm ===================== -->
  <joint name="RShoulderPitch" type="revolute">
    <parent link="base_link"/>
    <child link="RShoulder"/>
    <origin xyz="-0.057 -0.14974 0.08682" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.34"/>
  </joint>
  <link name="RShoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00032" iyz="0" izz="0.00032"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="RShoulderRoll" type="revolute">
    <parent link="RShoulder"/>
    <child link="RBicep"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.56207" upper="-0.00873" effort="2.666" velocity="9.23"/>
  </joint>
  <link name="RBicep">
    <inertial>
      <origin xyz="0.09 -0.0075 0" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.00044" ixy="0" ixz="0" iyy="0.001118" iyz="0" izz="0.001118"/>
    </inertial>
    <visual>
      <origin xyz="0.09 -0.0075 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.04" length="0.14"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.09 -0.0075 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.04" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="RElbowYaw" type="revolute">
    <parent link="RBicep"/>
    <child link="RElbow"/>
    <origin xyz="0.1812 -0.015 0.00013" rpy="0 -0.157079 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.34"/>
  </joint>
  <link name="RElbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.18"/>
      <inertia ixx="8.82e-05" ixy="0" ixz="0" iyy="8.82e-05" iyz="0" izz="8.82e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <joint name="RElbowRoll" type="revolute">
    <parent link="RElbow"/>
    <child link="RForeArm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.00873" upper="1.56207" effort="2.666" velocity="9.23"/>
  </joint>
  <link name="RForeArm">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="0.36"/>
      <inertia ixx="0.000196" ixy="0" ixz="0" iyy="0.00053" iyz="0" izz="0.00053"/>
    </inertial>
    <visual>
      <origin xyz="0.075 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.033" length="0.12"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.033" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="RWristYaw" type="revolute">
    <parent link="RForeArm"/>
    <child link="r_wrist"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" effort="0.2014" velocity="17.38"/>
  </joint>
  <!-- Hand: one box, palm facing the body midline at RWristYaw = 0. -->
  <link name="r_wrist">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.28"/>
      <inertia ixx="0.0001272" ixy="0" ixz="0" iyy="0.0002876" iyz="0" izz="0.0002176"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.065"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.065"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_joint" type="fixed">
    <parent link="r_wrist"/>
    <child link="r_gripper"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- End effector: palm centre, 0.045 m beyond the wrist joint. -->
  <joint name="r_palm_joint" type="fixed">
    <parent link="r_gripper"/>
    <child link="r_palm"/>
    <origin xyz="0.02 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- ===================== Left arm ===================== -->
  <joint name="LShoulderPitch" type="revolute">
    <parent link="base_link"/>
    <child link="LShoulder"/>
    <origin xyz="-0.057 0.14974 0.08682" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.34"/>
  </joint>
  <link name="LShoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00032" iyz="0" izz="0.00032"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="LShoulderRoll" type="revolute">
    <parent link="LShoulder"/>
    <child link="LBicep"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.00873" upper="1.56207" effort="2.666" velocity="9.23"/>
  </joint>
  <link name="LBicep">
    <inertial>
      <origin xyz="0.09 0.0075 0" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.00044" ixy="0" ixz="0" iyy="0.001118" iyz="0" izz="0.001118"/>
    </inertial>
    <visual>
      <origin xyz="0.09 0.0075 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.04" length="0.14"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.09 0.0075 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.04" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="LElbowYaw" type="revolute">
    <parent link="LBicep"/>
    <child link="LElbow"/>
    <origin xyz="0.1812 0.015 0.00013" rpy="0 -0.157079 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.34"/>
  </joint>
  <link name="LElbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.18"/>
      <inertia ixx="8.82e-05" ixy="0" ixz="0" iyy="8.82e-05" iyz="0" izz="8.82e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <joint name="LElbowRoll" type="revolute">
    <parent link="LElbow"/>
    <child link="LForeArm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.56207" upper="-0.00873" effort="2.666" velocity="9.23"/>
  </joint>
  <link name="LForeArm">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="0.36"/>
      <inertia ixx="0.000196" ixy="0" ixz="0" iyy="0.00053" iyz="0" izz="0.00053"/>
    </inertial>
    <visual>
      <origin xyz="0.075 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.033" length="0.12"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.033" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="LWristYaw" type="revolute">
    <parent link="LForeArm"/>
    <child link="l_wrist"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" effort="0.2014" velocity="17.38"/>
  </joint>
  <!-- Hand: one box, palm facing the body midline at RWristYaw = 0. -->
  <link name="l_wrist">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.28"/>
      <inertia ixx="0.0001272" ixy="0" ixz="0" iyy="0.0002876" iyz="0" izz="0.0002176"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.065"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.035 0.065"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_joint" type="fixed">
    <parent link="l_wrist"/>
    <child link="l_gripper"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <!-- End effector: palm centre, 0.045 m beyond the wrist joint. -->
  <joint name="l_palm_joint" type="fixed">
    <parent link="l_gripper"/>
    <child link="l_palm"/>
    <origin xyz="0.02 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
</robot>
