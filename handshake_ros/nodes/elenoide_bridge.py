"""`elenoide_bridge`: arm commands to the pneumatic Elenoide android.

Its valves ignore changes below a deadband and take commands at a coarse resolution.
The first command is the guarded setpoint rounded to the resolution grid; later ones
move from the last sent command by whole resolution steps, never further than the
guarded setpoint nor than the velocity limits allow since that command, and are sent
only when they differ from it by at least the deadband. The joint speed limits in
its profile are the slow pneumatic ones.
"""
import numpy as np

from handshake_ros.nodes import shared_parameters as shared
from handshake_ros.nodes import topics
from handshake_ros.nodes.robot_bridge import BRIDGE_PARAMETERS, RobotBridge
from handshake_ros.runtimes.port import ParameterSpec


class ElenoideBridge(RobotBridge):
    NAME = 'elenoide_bridge'
    PARAMETERS = (
        ParameterSpec('robot', 'elenoide', shared.ROBOT.description),
        ParameterSpec('output_topic', '/elenoide/arm_controller/joint_trajectory',
                      "The driver's JointTrajectory topic."),
        ParameterSpec('resolution_rad', 0.0, "Command quantisation; 0 takes the profile's "
                      'bridge.resolution_rad.', minimum=0.0, maximum=0.5),
        ParameterSpec('deadband_rad', 0.0, "Smallest change sent; 0 takes the profile's "
                      'bridge.deadband_rad.', minimum=0.0, maximum=0.5),
        *BRIDGE_PARAMETERS,
    )

    def __init__(self, port):
        super().__init__(port)
        bridge = self.profile.bridge
        self.resolution = port.parameter('resolution_rad') or float(
            bridge.get('resolution_rad', 0.0))
        self.deadband = port.parameter('deadband_rad') or float(bridge.get('deadband_rad', 0.0))
        self._last_sent = None
        self._last_sent_time = None
        self._publish = port.publisher(topics.trajectory_topic(port.parameter('output_topic')))

    def _send(self, setpoint, now):
        if self.resolution > 0:
            if self._last_sent is None:
                # On the grid, but never beyond the guarded setpoint seen from the arm.
                current = self.measured
                grid = np.round(setpoint / self.resolution) * self.resolution
                over = np.abs(grid - current) > np.abs(setpoint - current) + 1e-12
                grid[over] -= np.sign(grid - setpoint)[over] * self.resolution
                setpoint = np.clip(grid, self.profile.lower, self.profile.upper)
            else:
                allowed = self.profile.max_velocity * (now - self._last_sent_time)
                change = np.clip(setpoint - self._last_sent, -allowed, allowed)
                steps = np.trunc(change / self.resolution)
                setpoint = self._last_sent + steps * self.resolution
        if self._last_sent is not None and \
                np.max(np.abs(setpoint - self._last_sent)) < max(self.deadband, 1e-12):
            return
        start = self.measured if self._last_sent is None else self._last_sent
        self._last_sent, self._last_sent_time = setpoint, now
        self._publish(self.trajectory(now, start, setpoint))
