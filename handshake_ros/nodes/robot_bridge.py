"""What every hardware bridge shares: arm commands in, the CommandGuard, a control timer.

A bridge subscribes /handshake/arm_command and the robot's /joint_states, and on each
tick sends the guarded setpoint (limits and velocity enforced again, stale commands
held) in the driver's own message. Nothing is sent before the first command: starting
a bridge never moves the robot.
"""
import numpy as np

from handshake_ros.control.command_guard import CommandGuard
from handshake_ros.core.messages import ArmTrajectory
from handshake_ros.core.throttled_log import DropCounter
from handshake_ros.nodes import shared_parameters as shared
from handshake_ros.nodes import topics
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.port import ParameterSpec

BRIDGE_PARAMETERS = (
    ParameterSpec('command_topic', topics.ARM_COMMAND.name, 'JointTrajectory commands from '
                  'promp_conditioner.'),
    ParameterSpec('rate_hz', 0.0, "Command rate; 0 takes the profile's control rate.",
                  minimum=0.0, maximum=1000.0),
    ParameterSpec('stale_after_s', 0.0, 'Hold the last safe posture when no command came '
                  "for this long; 0 takes the profile's bridge.stale_after_s.",
                  minimum=0.0, maximum=10.0),
    ParameterSpec('send_held_joints', False, "Also name the profile's held joints (wrist, "
                  'extra shoulder axes) at their held positions in every trajectory: a '
                  'joint_trajectory_controller that owns them refuses goals without them '
                  'unless allow_partial_joints_goal is set.'),
    shared.WARN_PERIOD,
)


class RobotBridge:
    """Base of the hardware bridges; subclasses implement `_send(setpoint, stamp)`."""

    def __init__(self, port):
        self.port = port
        self.profile = load_profile(port.parameter('robot'))
        rate = port.parameter('rate_hz') or self.profile.control_rate
        self.period = 1.0 / rate
        stale = port.parameter('stale_after_s') or float(
            self.profile.bridge.get('stale_after_s', 0.2))
        p = self.profile
        self.guard = CommandGuard(p.joints, p.lower, p.upper, p.max_velocity, stale)
        self.drops = DropCounter(port.log, port.now, port.parameter('warn_period_s'))
        self.sent = 0
        self._state = None
        self._state_time = None
        self._commanded = False
        port.subscribe(topics.trajectory_topic(port.parameter('command_topic')),
                       self._on_command)
        port.subscribe(topics.JOINT_STATES, self._on_joint_states)
        port.timer(self.period, self._tick)

    def _on_command(self, trajectory):
        reason = self.guard.accept(trajectory, self.port.now())
        if reason is not None:
            self.drops.drop('refused', f'{self.port.parameter("command_topic")}: {reason}')
            return
        self._commanded = True

    def _on_joint_states(self, states):
        index = {name: i for i, name in enumerate(states.names)}
        if all(name in index for name in self.profile.joints):
            positions = np.asarray(states.positions, dtype=float)[
                [index[name] for name in self.profile.joints]]
            if np.isfinite(positions).all():
                self._state = positions
                self._state_time = self.port.now()

    def _tick(self):
        if not self._commanded:
            return
        first = self.sent == 0
        if self._state is None or (first and self.port.now() - self._state_time >
                                   self.guard.stale_after_s):
            # The first step starts from the measured arm: it must be where the arm is.
            self.drops.drop('no_joint_state', f'no fresh {topics.JOINT_STATES.name} for '
                            f'{list(self.profile.joints)}: not commanding')
            return
        now = self.port.now()    # one time for the setpoint and the stamp it is sent with
        setpoint = self.guard.setpoint(now, self._state, self.period)
        if setpoint is None:
            self.drops.drop('bad_posture', f'{topics.JOINT_STATES.name}: '
                            f'{self.guard.why_no_setpoint(self._state)}: not commanding')
            return
        self._send(setpoint, now)
        self.sent += 1

    def trajectory(self, now, start, setpoint):
        """The one-point trajectory to `setpoint`, timed from `start` within the velocity
        limits; with `send_held_joints`, the held joints ride along at their positions."""
        duration = [self.duration(start, setpoint)]
        if not self.port.parameter('send_held_joints') or not self.profile.held:
            return ArmTrajectory(now, self.profile.joints, duration, setpoint[None])
        held = self.profile.held
        return ArmTrajectory(now, (*self.profile.joints, *held), duration,
                             np.concatenate([setpoint, list(held.values())])[None])

    def duration(self, start, end):
        """Time for a move from `start` to `end` (at least one period) within the velocity
        limits: the time_from_start a driver must be given so it never goes faster."""
        needed = np.max(np.abs(np.asarray(end) - start) / self.profile.max_velocity)
        return max(self.period, float(needed))

    @property
    def measured(self):
        return self._state
