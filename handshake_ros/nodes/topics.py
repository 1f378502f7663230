"""The graph's topics (DESIGN.md sections 1 and 10): one table for nodes, runtimes,
launch files, recording and docs. Camera input topics are node parameters."""
from handshake_ros.core.messages import (ArmTrajectory, CameraBodies, HandPoint,
                                         JointAngles, JointStates, Skeleton)
from handshake_ros.runtimes.port import QOS_RELIABLE, QOS_SENSOR, QOS_STREAM, Topic

POSE_ARRAY = 'geometry_msgs/msg/PoseArray'
MARKER_ARRAY = 'visualization_msgs/msg/MarkerArray'
POINT_STAMPED = 'geometry_msgs/msg/PointStamped'
JOINT_STATE = 'sensor_msgs/msg/JointState'
JOINT_TRAJECTORY = 'trajectory_msgs/msg/JointTrajectory'
JOINT_ANGLES_WITH_SPEED = 'naoqi_bridge_msgs/msg/JointAnglesWithSpeed'

#: The partner's 15 upper-body joints in the robot base frame (UPPER_BODY_JOINTS order).
SKELETON = Topic('/handshake/skeleton', Skeleton, POSE_ARRAY, QOS_STREAM)
SKELETON_MARKERS = Topic('/handshake/skeleton_markers', Skeleton, MARKER_ARRAY, QOS_STREAM)
PREDICTION = Topic('/handshake/prediction', HandPoint, POINT_STAMPED, QOS_STREAM)
TARGET = Topic('/handshake/target', HandPoint, POINT_STAMPED, QOS_STREAM)
ARM_COMMAND = Topic('/handshake/arm_command', ArmTrajectory, JOINT_TRAJECTORY, QOS_RELIABLE)
JOINT_STATES = Topic('/joint_states', JointStates, JOINT_STATE, QOS_STREAM)
NAOQI_JOINT_ANGLES = Topic('/joint_angles', JointAngles, JOINT_ANGLES_WITH_SPEED,
                           QOS_RELIABLE)


def camera_topic(name, ros_type):
    """The tracker's output: PoseArray (25 or 15 joints per body) or K4ABT MarkerArray."""
    if ros_type not in (POSE_ARRAY, MARKER_ARRAY):
        raise ValueError(f'camera input must be {POSE_ARRAY} or {MARKER_ARRAY}, '
                         f'got {ros_type!r}')
    return Topic(name, CameraBodies, ros_type, QOS_SENSOR)


def trajectory_topic(name):
    return Topic(name, ArmTrajectory, JOINT_TRAJECTORY, QOS_RELIABLE)


GRAPH_TOPICS = (SKELETON, SKELETON_MARKERS, PREDICTION, TARGET, ARM_COMMAND, JOINT_STATES)
