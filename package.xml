<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>handshake_ros</name>
  <version>0.1.0</version>
  <description>
    Human-like hand reaching for robot handshakes, learnt from human-human skeleton
    recordings: an online LSTM predicts the partner's final hand, a ProMP of human arm
    motion is conditioned in task space (Pinocchio IK) and joint space each frame.
  </description>
  <maintainer email="handshake-ros@example.org">handshake_ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- skeleton_ingest with use_tf: the Python tf2_ros module is in tf2_ros_py. -->
  <exec_depend>tf2_ros_py</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- handshake.launch.py recording:=PATH runs ros2 bag record -s mcap. -->
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>
  <!-- pepper_bridge in its default mode (joint_angles, naoqi_driver2). -->
  <exec_depend>naoqi_bridge_msgs</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- example-robot-data (Romeo's URDF) has no rosdep key: pip install example-robot-data,
       see README "On a ROS 2 machine". The nodes run the LSTM in numpy: torch is for
       training and the tests only (python3-torch is Ubuntu's build; the README's pip line
       installs the CPU wheel the models were trained with). -->

  <test_depend>python3-torch</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>ament_flake8</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
