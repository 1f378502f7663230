"""Closed-loop evaluation: held-out human partners against the fake robot.

Each held-out episode is replayed frame by frame. The initiator is the human partner;
the robot stands where the responder stood: its base frame is the responder's body
frame (fixed at the episode start) shifted by the robot's placement. Per frame the
LSTM sees the partner in the partner's own body frame, its prediction and the
tracked hand go to the controller in the robot base frame, and the command drives
the pybullet robot for one frame period. After the partner's hand has arrived the
hand is held still for a while, as it is during the shake.

Placement (the profile's `placement.base_xyz`, fitted by `robot_placement` on the
training split): the robot is moved so that its own mean final hand position (the
learnt ProMP's final posture through its kinematics) meets the mean final hand of the
partners; a small robot like Pepper stands closer than the human responder did.
"""
from dataclasses import dataclass, replace

import numpy as np

from handshake_ros.control.motion_onset import KnownOnset
from handshake_ros.control.reaching_controller import (ControllerSettings, make_controller,
                                                       METHODS)
from handshake_ros.core.body_frame import estimate_body_frame
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.learning.hand_predictor import OnlineHandPredictor
from handshake_ros.robots.task_space_ik import TaskSpaceIk
from handshake_ros.sim.fake_robot import arm_spec, CommandRejected, FakeRobot

#: Frames after the partner's arrival during which the hand is held still.
HOLD_FRAMES = 20
#: The robot has arrived once its hand is this close to the meeting point (m).
ARRIVAL_RADIUS = 0.02
#: The robot has started once its hand has moved this far from its rest (m).
START_RADIUS = 0.01
#: A partner's final hand counts as reachable if IK gets the robot's hand this close (m).
REACH_TOLERANCE = 0.005
#: An evaluation-only method: promp_lstm told the partner's true final hand from the
#: first frame instead of the LSTM's prediction, and that it is right (prediction_sd 0);
#: the error left is the controller's and the people's share, the floor a better
#: predictor could reach.
ORACLE = 'promp_oracle'
EVALUATION_METHODS = (*METHODS, ORACLE)


class FinalHandOracle:
    """The interface of OnlineHandPredictor, answering the partner's true final hand
    (in the partner's body frame) at every step."""

    def __init__(self, final_hand):
        self.final_hand = np.asarray(final_hand, dtype=float)

    def reset(self):
        pass

    def step(self, joints, elapsed_frames=1.0):
        return self.final_hand.copy()


@dataclass
class EpisodeRun:
    """Everything one closed-loop run produced (all in the robot base frame)."""

    source: str
    method: str
    times: np.ndarray          # (T,)
    partner_hand: np.ndarray   # (T, 3) tracked
    predicted: np.ndarray      # (T, 3)
    target: np.ndarray         # (T, 3) blended (NaN before onset)
    end_effector: np.ndarray   # (T, 3)
    joints: np.ndarray         # (T, n) measured
    commands: np.ndarray       # (T, n)
    arrival_frame: int         # partner arrival (last frame of the episode)
    reachable: bool            # the partner's final hand is within the robot's workspace
    violations: int
    speed_corrections: int


class EpisodeGeometry:
    """Frames of one episode: the partner's own frame and the robot base frame."""

    def __init__(self, episode):
        partner, responder = episode.joints[:, 0], episode.joints[:, 1]
        self.partner_joints = partner
        self.partner_frame = estimate_body_frame(partner)
        self.responder_frame = estimate_body_frame(responder)

    def to_responder(self, points):
        return self.responder_frame.to_body(points)

    def partner_final_hand(self):
        return self.to_responder(self.partner_joints[-1, UPPER['HandRight']])


def robot_placement(profile, kinematics, promp, episodes):
    """Offset (3,) of the robot base in the responder's body frame (see module docstring)."""
    robot_goal = kinematics.forward(profile.to_robot(promp.marginal(1.0)[0]))
    human_goal = np.mean([EpisodeGeometry(e).partner_final_hand() for e in episodes], axis=0)
    return human_goal - robot_goal


def responder_onset_delays(episodes, fps):
    """How long (s) after the initiator each human responder started to reach, both
    onsets found by the dataset's rule: the human reference for the robot's onset."""
    return np.array([(e.person_onset_frames[1] - e.onset_frame) / fps for e in episodes])


def is_reachable(kinematics, profile, point, tolerance=REACH_TOLERANCE):
    """Whether some posture within the profile's limits puts the hand at `point`."""
    ik = TaskSpaceIk(kinematics, reach_tolerance=tolerance)
    best = min(ik.solve(point, 1e-8, start, np.eye(len(start)) * 10.0, start=start).residual
               for start in (profile.rest, (profile.lower + profile.upper) / 2))
    return best <= tolerance


def run_episode(episode, method, profile, kinematics, promp, predictor_model, placement,
                settings=ControllerSettings(), hold_frames=HOLD_FRAMES, known_onset=False,
                actuator=None):
    """Replay one episode against a fresh fake robot; returns an EpisodeRun. With
    `known_onset` the reach starts at the partner's onset (the episode's first frame)
    instead of when the detector finds it; `actuator` (an ActuatorModel) makes the arm
    late and lagging like the real one instead of ideal."""
    geometry = EpisodeGeometry(episode)
    if method == ORACLE:
        # A prediction known to be right from the first frame.
        settings = replace(settings, prediction_sd=0.0)
    controller = make_controller('promp_lstm' if method == ORACLE else method, profile, promp,
                                 kinematics, settings, KnownOnset(0.0) if known_onset else None)
    reachable = is_reachable(kinematics, profile, geometry.partner_final_hand() - placement)
    predictor = (FinalHandOracle(geometry.partner_frame.to_body(
        geometry.partner_joints[-1, UPPER['HandRight']])) if method == ORACLE
        else OnlineHandPredictor(predictor_model))
    partner = geometry.partner_joints
    frames = len(partner) + hold_frames
    period = settings.frame_period
    log = {k: [] for k in ('hand', 'predicted', 'target', 'ee', 'q', 'cmd')}
    violations = 0
    with FakeRobot(arm_spec(profile), actuator=actuator) as robot:
        for k in range(frames):
            joints = partner[min(k, len(partner) - 1)]
            local = geometry.partner_frame.to_body(joints)
            prediction_camera = geometry.partner_frame.from_body(predictor.step(local))
            predicted = geometry.to_responder(prediction_camera) - placement
            tracked = geometry.to_responder(joints[UPPER['HandRight']]) - placement
            state = robot.joint_state()[0]
            command = controller.step(k * period, predicted, tracked, state,
                                      geometry.to_responder(joints) - placement)
            try:
                robot.command(command.names, command.positions)
            except CommandRejected:
                violations += 1
            # A command's speed is judged against the command before it (the first one
            # against the arm): an arm that lags its commands is behind them by more
            # than a step while the commands themselves keep to the limits.
            previous = state if k == 0 else log['cmd'][-1]
            over = np.abs(command.positions - previous) > profile.max_velocity * period + 1e-9
            outside = (command.positions < profile.lower - 1e-9) | (
                command.positions > profile.upper + 1e-9)
            violations += int(over.any() or outside.any())
            robot.step(period)
            measured = robot.joint_state()[0]
            log['hand'].append(tracked)
            log['predicted'].append(predicted)
            log['target'].append(command.target)
            log['ee'].append(kinematics.forward(measured))
            log['q'].append(measured)
            log['cmd'].append(command.positions)
        corrections = robot.speed_corrections
    return EpisodeRun(source=episode.source, method=method,
                      times=np.arange(frames) * period,
                      partner_hand=np.array(log['hand']), predicted=np.array(log['predicted']),
                      target=np.array(log['target']), end_effector=np.array(log['ee']),
                      joints=np.array(log['q']), commands=np.array(log['cmd']),
                      arrival_frame=len(partner) - 1, reachable=reachable,
                      violations=violations,
                      speed_corrections=corrections)


def run_metrics(run, period):
    """Final error, arrival and onset delays, jerk of one run (it starts at the onset)."""
    return reach_metrics(run.end_effector, run.partner_hand, 0, run.arrival_frame, period)


def reach_metrics(end_effector, partner_hand, onset_frame, arrival_frame, period):
    """Metrics of one reach from per-frame robot hand and partner hand (T, 3): the final
    error when the partner arrives, the robot's arrival relative to the partner's, the
    robot's start relative to the partner's onset, and the largest jerk.

    The robot has arrived when its hand first comes within ARRIVAL_RADIUS of the meeting
    point (the partner's hand at its arrival), or, if it never does, when it comes
    closest; this holds whether the partner then keeps still or shakes. Frames that are
    missing are NaN rows and count as neither."""
    k = arrival_frame
    final_error = float(np.linalg.norm(end_effector[k] - partner_hand[k]))
    to_meeting = np.linalg.norm(end_effector - partner_hand[k], axis=1)
    within = np.flatnonzero(to_meeting <= ARRIVAL_RADIUS)
    robot_arrival = within[0] if len(within) else int(np.nanargmin(to_meeting))
    first = end_effector[np.flatnonzero(np.isfinite(end_effector).all(axis=1))[0]]
    moved = np.flatnonzero(np.linalg.norm(end_effector - first, axis=1) > START_RADIUS)
    robot_start = moved[0] if len(moved) else len(end_effector)
    velocity = np.diff(end_effector, axis=0) / period
    jerk = np.linalg.norm(np.diff(velocity, n=2, axis=0) / period ** 2, axis=1)
    return {'final_error_m': final_error,
            'arrival_delay_s': float((robot_arrival - k) * period),
            'onset_delay_s': float((robot_start - onset_frame) * period),
            'max_jerk': float(np.nanmax(jerk)) if np.isfinite(jerk).any() else 0.0}


def summarise(values):
    values = np.asarray(values, dtype=float)
    return {'mean': round(float(values.mean()), 4), 'std': round(float(values.std()), 4),
            'median': round(float(np.median(values)), 4),
            'p95': round(float(np.percentile(values, 95)), 4)}


def evaluate_method(runs, period):
    """The evaluation.json entry of one robot and method: metrics over the episodes with
    a reachable partner hand, and the same over all episodes under `all_episodes`."""
    def block(selected):
        metrics = [run_metrics(r, period) for r in selected]
        if not metrics:
            return {'episodes': 0}
        out = {key: summarise([m[key] for m in metrics]) for key in metrics[0]}
        # A robot that stands still while its partner reaches out: the worst outcome.
        out['never_started'] = int(sum(m['onset_delay_s'] >= len(r.end_effector) * period
                                       for m, r in zip(metrics, selected)))
        out['limit_violations'] = int(sum(r.violations for r in selected))
        out['speed_guard_corrections'] = int(sum(r.speed_corrections for r in selected))
        out['episodes'] = len(selected)
        return out

    result = block([r for r in runs if r.reachable])
    result['all_episodes'] = block(runs)
    return result
