"""`promp_conditioner`: the reaching controller as a node; the arm command per frame.

It pairs each partner skeleton (the tracked hand) with the prediction stamped the same
(messages may arrive in either order), takes the latest /joint_states of the arm and
runs one ReachingController step (task-space conditioning by IK at the final phase,
joint-space conditioning on the current state, limits and velocity clamps). The
command goes out as a JointTrajectory in the robot's joint names: the posture it starts
from at time 0, then the short horizon.
A frame with no fresh joint state is dropped: without knowing where the arm is, no
command is safe.
"""
import bisect

import numpy as np

from handshake_ros.control.interaction_watch import InteractionWatch, LATE, NEW
from handshake_ros.control.reaching_controller import (ControllerSettings, make_controller,
                                                       METHODS)
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.promp import ProMP
from handshake_ros.core.throttled_log import DropCounter
from handshake_ros.nodes import shared_parameters as shared
from handshake_ros.nodes import topics
from handshake_ros.nodes.skeleton_input import skeleton_joints
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.port import ParameterSpec
from handshake_ros.share_files import default_model_dir, PROMP_FILE

#: Unpaired frames this far (s) from the newest are forgotten.
PAIRING_WINDOW_S = 0.5
#: Unpaired frames kept per topic at most (10 s at 30 Hz), the oldest stamps dropped
#: first: a flood of frames that never pair cannot make each message cost more.
MAX_PENDING = 300


class PendingFrames:
    """Unpaired messages of one topic by stamp, kept sorted so that forgetting those
    outside the pairing window costs the same however many are waiting."""

    def __init__(self):
        self._stamps = []
        self._values = {}

    def __len__(self):
        return len(self._stamps)

    def __contains__(self, stamp):
        return stamp in self._values

    def add(self, stamp, value):
        """Keep `value`; returns how many of the oldest were dropped to make room."""
        if stamp not in self._values:
            bisect.insort(self._stamps, stamp)
        self._values[stamp] = value
        excess = len(self._stamps) - MAX_PENDING
        if excess > 0:
            self._forget(0, excess)
        return max(excess, 0)

    def forget_far_from(self, stamp):
        """Forget stamps more than PAIRING_WINDOW_S from `stamp` on either side: after a
        clock that went back, the old stamps lie ahead."""
        self._forget(bisect.bisect_right(self._stamps, stamp + PAIRING_WINDOW_S),
                     len(self._stamps))
        self._forget(0, bisect.bisect_left(self._stamps, stamp - PAIRING_WINDOW_S))

    def pop(self, stamp):
        del self._stamps[bisect.bisect_left(self._stamps, stamp)]
        return self._values.pop(stamp)

    def _forget(self, start, stop):
        for stamp in self._stamps[start:stop]:
            del self._values[stamp]
        del self._stamps[start:stop]


class PrompConditioner:
    NAME = 'promp_conditioner'
    PARAMETERS = (
        shared.ROBOT, shared.MODEL_DIR,
        ParameterSpec('method', 'promp_lstm', 'promp_lstm (prediction blended into the '
                      'tracked hand), promp_tracked (tracked hand only) or straight_line '
                      '(joint-space baseline).', choices=METHODS),
        ParameterSpec('expected_duration_s', ControllerSettings.expected_duration,
                      'Expected duration of a reach (phase 0 to 1).',
                      minimum=0.2, maximum=10.0),
        shared.ALPHA, shared.TAU, shared.ONSET_DISTANCE, shared.HELD_OUT_START,
        ParameterSpec('horizon', ControllerSettings.horizon, 'Future points per command.',
                      minimum=1, maximum=100),
        ParameterSpec('velocity_timing', ControllerSettings.velocity_timing,
                      'Advance the phase faster where the velocity limits would make the '
                      'robot late (slow robots); false keeps the nominal timing.'),
        ParameterSpec('reachable_bounds', ControllerSettings.reachable_bounds,
                      'Aim for final postures the arm can get to in the time left at its '
                      'velocity limits (slow robots); false: any within the joint limits.'),
        ParameterSpec('joint_state_timeout_s', 0.5, 'A joint state older than this is not '
                      'used.', minimum=0.01, maximum=10.0),
        *shared.INTERACTION, shared.WARN_PERIOD,
    )

    def __init__(self, port):
        self.port = port
        self.profile = load_profile(port.parameter('robot'))
        folder = port.parameter('model_dir') or str(default_model_dir())
        period = 1.0 / self.profile.control_rate
        settings = ControllerSettings(
            expected_duration=port.parameter('expected_duration_s'),
            alpha=port.parameter('alpha_s'), tau=port.parameter('tau_s'),
            frame_period=period, horizon=port.parameter('horizon'),
            onset_distance=port.parameter('onset_distance_m'),
            held_out_start=port.parameter('held_out_start'),
            velocity_timing=port.parameter('velocity_timing'),
            reachable_bounds=port.parameter('reachable_bounds'))
        self.controller = make_controller(port.parameter('method'), self.profile,
                                          ProMP.load(f'{folder}/{PROMP_FILE}'),
                                          self.profile.kinematics(), settings)
        self.watch = InteractionWatch(port.parameter('partner_lost_s'),
                                      timeout_s=port.parameter('interaction_timeout_s'))
        self.drops = DropCounter(port.log, port.now, port.parameter('warn_period_s'))
        self.last_command = None
        self._state = None          # (receive time, positions in profile order)
        self.unpaired_skeletons = PendingFrames()
        self.unpaired_predictions = PendingFrames()
        self._publish = port.publisher(topics.ARM_COMMAND)
        port.subscribe(topics.SKELETON, self._on_skeleton)
        port.subscribe(topics.PREDICTION, self._on_prediction)
        port.subscribe(topics.JOINT_STATES, self._on_joint_states)

    def _on_joint_states(self, states):
        index = {name: i for i, name in enumerate(states.names)}
        missing = [name for name in self.profile.joints if name not in index]
        if missing:
            self.drops.drop('joint_state_missing', f'{topics.JOINT_STATES.name}: no '
                            f'position for {missing}')
            return
        positions = np.asarray(states.positions, dtype=float)[
            [index[name] for name in self.profile.joints]]
        if not np.isfinite(positions).all():
            self.drops.drop('joint_state_nan', f'{topics.JOINT_STATES.name}: non-finite '
                            f'positions {positions}')
            return
        self._state = (self.port.now(), positions)

    def _in_base_frame(self, message, topic):
        """Whether a message is in the robot's base frame (an empty frame_id is taken to
        be); the targets would be wrong otherwise, so others are dropped."""
        if message.frame_id and message.frame_id != self.profile.base_frame:
            self.drops.drop('wrong_frame', f'{topic.name}: frame {message.frame_id!r}, '
                            f'expected the base frame {self.profile.base_frame!r} of '
                            f'{self.profile.name}')
            return False
        return True

    def _on_skeleton(self, skeleton):
        if not self._in_base_frame(skeleton, topics.SKELETON):
            return
        joints = skeleton_joints(skeleton, self.drops)
        if joints is None:
            return
        self._keep(self.unpaired_skeletons, skeleton.stamp, joints, topics.SKELETON)

    def _on_prediction(self, prediction):
        if not self._in_base_frame(prediction, topics.PREDICTION):
            return
        point = np.asarray(prediction.point, dtype=float)
        if point.shape != (3,) or not np.isfinite(point).all():
            self.drops.drop('bad_prediction', f'{topics.PREDICTION.name}: point must be 3 '
                            f'finite numbers, got {point}')
            return
        self._keep(self.unpaired_predictions, prediction.stamp, point, topics.PREDICTION)

    def _keep(self, pending, stamp, value, topic):
        dropped = pending.add(stamp, value)
        if dropped:
            self.drops.drop('unpaired_overflow', f'{topic.name}: more than {MAX_PENDING} '
                            f'frames waiting for their pair; dropped the oldest {dropped}')
        self._pair(stamp)

    def _pair(self, stamp):
        skeletons, predictions = self.unpaired_skeletons, self.unpaired_predictions
        for pending in (skeletons, predictions):
            pending.forget_far_from(stamp)
        if stamp in skeletons and stamp in predictions:
            self._step(stamp, skeletons.pop(stamp), predictions.pop(stamp))

    def _step(self, stamp, joints, predicted):
        last = self.watch.last_stamp
        state = self.watch.update(stamp, joints[UPPER['SpineBase']],
                                  self.controller.onset.onset_time)
        if state == LATE:
            self.drops.drop('out_of_order', f'{topics.SKELETON.name}: stamp {stamp:.3f} '
                            f'not after {last:.3f}')
            return
        if state == NEW:
            self.controller.reset()
        tracked = joints[UPPER['HandRight']]
        if np.array_equal(predicted, tracked):
            # The predictor has not seen the onset yet (it then publishes the tracked
            # hand): no prediction, so no phase from the partner's progress towards it.
            predicted = None
        now = self.port.now()
        if self._state is None or now - self._state[0] > \
                self.port.parameter('joint_state_timeout_s'):
            self.drops.drop('no_joint_state', f'no fresh {topics.JOINT_STATES.name} for '
                            f'{list(self.profile.joints)}')
            return
        try:
            command = self.controller.step(stamp, predicted, tracked, self._state[1], joints)
        except ValueError as error:
            self.drops.drop('controller', str(error))
            return
        self.last_command = command
        self._publish(command.trajectory(now, stamp))
