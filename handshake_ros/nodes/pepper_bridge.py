"""`pepper_bridge`: arm commands to Pepper's driver.

mode `joint_angles`: naoqi_driver2's `naoqi_bridge_msgs/JointAnglesWithSpeed` on
/joint_angles (absolute angles, speed as a fraction of each joint's maximum);
mode `joint_trajectory`: a one-point JointTrajectory for ros2_control-style drivers.
Only the wire layer knows the naoqi message; nothing here imports it.
"""
import numpy as np

from handshake_ros.core.messages import JointAngles
from handshake_ros.nodes import shared_parameters as shared
from handshake_ros.nodes import topics
from handshake_ros.nodes.robot_bridge import BRIDGE_PARAMETERS, RobotBridge
from handshake_ros.runtimes.port import ParameterSpec, QOS_RELIABLE, Topic

MODES = ('joint_angles', 'joint_trajectory')


def float32_within(values, lower, upper):
    """The float32 values (naoqi's angles are float32) nearest to `values` that still lie
    within the limits: plain rounding can land a hair outside a limit."""
    out = np.asarray(values, dtype=np.float32)
    high, low = out > upper, out < lower
    out[high] = np.nextafter(np.float32(np.asarray(upper)[high]), np.float32(-np.inf))
    out[low] = np.nextafter(np.float32(np.asarray(lower)[low]), np.float32(np.inf))
    return out.astype(float)


class PepperBridge(RobotBridge):
    NAME = 'pepper_bridge'
    PARAMETERS = (
        shared.ROBOT,
        ParameterSpec('mode', 'joint_angles', 'joint_angles (naoqi_driver2) or '
                      'joint_trajectory (ros2_control-style drivers).', choices=MODES),
        ParameterSpec('output_topic', '', 'Driver topic; empty: /joint_angles or '
                      '/joint_trajectory by mode.'),
        ParameterSpec('speed_fraction', 0.3, 'naoqi speed, a fraction of the maximum.',
                      minimum=0.01, maximum=1.0),
        *BRIDGE_PARAMETERS,
    )

    def __init__(self, port):
        super().__init__(port)
        self.mode = port.parameter('mode')
        self._last_sent = None
        name = port.parameter('output_topic') or (
            topics.NAOQI_JOINT_ANGLES.name if self.mode == 'joint_angles'
            else '/joint_trajectory')
        if self.mode == 'joint_angles':
            self._publish = port.publisher(Topic(name, JointAngles,
                                                 topics.JOINT_ANGLES_WITH_SPEED,
                                                 QOS_RELIABLE))
        else:
            self._publish = port.publisher(topics.trajectory_topic(name))

    def _send(self, setpoint, now):
        if self.mode == 'joint_angles':
            angles = float32_within(setpoint, self.profile.lower, self.profile.upper)
            self._publish(JointAngles(now, self.profile.joints, angles,
                                      self.port.parameter('speed_fraction'), False))
        else:
            start = self.measured if self._last_sent is None else self._last_sent
            self._publish(self.trajectory(now, start, setpoint))
            self._last_sent = setpoint
