"""hand_predictor and promp_conditioner as nodes: pairing, interactions, bad frames."""
import numpy as np
import pytest

from handshake_ros.control.interaction_watch import InteractionWatch, LATE, NEW, SAME
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.messages import HandPoint, JointStates, Skeleton
from handshake_ros.learning.hand_predictor import OnlineHandPredictor
from handshake_ros.nodes import topics
from handshake_ros.nodes.promp_conditioner import MAX_PENDING, PAIRING_WINDOW_S, PendingFrames
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.inprocess import InProcessGraph

HAND = UPPER['HandRight']


def standing_person(x=1.0):
    """A person facing -x (towards the robot) at distance x, arms down."""
    joints = np.zeros((15, 3))
    names = {'SpineBase': (0, 0, 0), 'SpineMid': (0, 0, 0.25), 'SpineShoulder': (0, 0, 0.5),
             'Neck': (0, 0, 0.55), 'Head': (0, 0, 0.7), 'ShoulderLeft': (0, -0.2, 0.5),
             'ShoulderRight': (0, 0.2, 0.5), 'ElbowLeft': (0, -0.22, 0.25),
             'ElbowRight': (0, 0.22, 0.25), 'WristLeft': (0, -0.22, 0.05),
             'WristRight': (0, 0.22, 0.05), 'HandLeft': (0, -0.22, 0.0),
             'HandRight': (0, 0.22, 0.0), 'HipLeft': (0, -0.1, 0), 'HipRight': (0, 0.1, 0)}
    for name, xyz in names.items():
        joints[UPPER[name]] = xyz
    return joints + [x, 0.0, 0.0]


@pytest.fixture
def graph():
    with InProcessGraph() as g:
        yield g


def test_interaction_watch_signs():
    watch = InteractionWatch(lost_after_s=0.5, jump_m=0.4, timeout_s=3.0)
    assert watch.update(0.0, np.zeros(3)) == NEW
    assert watch.update(0.1, np.zeros(3)) == SAME
    assert watch.update(0.05, np.zeros(3)) == LATE              # out of order: drop
    assert watch.update(0.7, np.zeros(3)) == NEW                # lost for 0.6 s
    assert watch.update(0.8, [1.0, 0.0, 0.0]) == NEW            # another person
    for k in range(1, 80):                                      # idle: no timeout
        assert watch.update(0.8 + k / 10, [1.0, 0.0, 0.0]) == SAME
    onset = 8.0
    for k in range(1, 23):                                      # reaching since 8.0 s
        assert watch.update(8.7 + k / 10, [1.0, 0.0, 0.0], onset) == SAME
    assert watch.update(11.05, [1.0, 0.0, 0.0], onset) == NEW   # 3 s after the onset
    assert watch.update(2.0, [1.0, 0.0, 0.0]) == NEW            # the clock went back
    assert watch.interactions == 5


def test_a_restarted_clock_starts_over_instead_of_dropping_everything(graph):
    node = graph.add_node('hand_predictor')
    got = []
    graph.subscribe('probe', topics.PREDICTION, got.append)
    person = standing_person()
    for stamp in (100.0, 100.0 + 1 / 30, 1.0, 1.0 + 1 / 30):
        graph.publish(topics.SKELETON, Skeleton(stamp, 'base_link', person), 'test')
        graph.run_until(graph.now)
    assert [p.stamp for p in got] == pytest.approx([100.0, 100.0 + 1 / 30, 1.0, 1.0 + 1 / 30])
    assert node.watch.interactions == 2


def test_predictor_publishes_prediction_and_target_for_each_valid_frame(graph):
    node = graph.add_node('hand_predictor')
    got = {'prediction': [], 'target': []}
    graph.subscribe('probe', topics.PREDICTION, got['prediction'].append)
    graph.subscribe('probe', topics.TARGET, got['target'].append)
    person = standing_person()
    for k in range(30):
        joints = person.copy()
        if k >= 10:                                      # the hand reaches forward
            joints[HAND] += [-0.02 * (k - 9), 0.0, 0.01 * (k - 9)]
        graph.publish(topics.SKELETON, Skeleton(k / 30, 'base_link', joints), 'test')
        graph.run_until(k / 30)
    assert node.live.onset_time is not None and 0.0 < node.live.onset_time <= 0.5
    graph.publish(topics.SKELETON, Skeleton(1.0, 'base_link', person), 'test')
    graph.publish(topics.SKELETON, Skeleton(0.99, 'base_link', person), 'test')   # late
    graph.run_until(1.0)
    assert len(got['prediction']) == len(got['target']) == 31
    assert node.drops.counts['out_of_order'] == 1
    stamps = [p.stamp for p in got['prediction']]
    assert stamps == sorted(stamps)
    # Before the onset the prediction is the tracked hand.
    np.testing.assert_allclose(got['prediction'][0].point, person[HAND])


def test_a_step_that_gives_nan_sends_the_tracked_hand_and_never_nan(graph, monkeypatch):
    # A NaN prediction used to reach the wire, whose error escaped the callback and
    # stopped the graph (on ROS it would kill the node).
    node = graph.add_node('hand_predictor')     # loads and checks the model first
    monkeypatch.setattr(OnlineHandPredictor, 'step', lambda *_, **__: np.full(3, np.nan))
    got = {'prediction': [], 'target': []}
    graph.subscribe('probe', topics.PREDICTION, got['prediction'].append)
    graph.subscribe('probe', topics.TARGET, got['target'].append)
    person = standing_person()
    sent = []
    for k in range(30):
        joints = person.copy()
        if k >= 10:                                      # the hand reaches forward
            joints[HAND] += [-0.02 * (k - 9), 0.0, 0.01 * (k - 9)]
        sent.append(joints[HAND])
        graph.publish(topics.SKELETON, Skeleton(k / 30, 'base_link', joints), 'test')
        graph.run_until(k / 30)
    assert node.live.onset_time is not None
    assert len(got['prediction']) == len(got['target']) == 30
    for topic in got.values():
        np.testing.assert_allclose([p.point for p in topic], sent, atol=1e-12)
    dropped = node.drops.counts['prediction_not_finite']
    assert dropped >= 10                                  # every LSTM step since the onset
    warnings = [r.message for r in graph.logs if 'prediction_not_finite' in r.message]
    assert 0 < len(warnings) < dropped                    # throttled


def test_conditioner_pairs_by_stamp_and_needs_a_joint_state(graph):
    node = graph.add_node('promp_conditioner')
    commands = []
    graph.subscribe('probe', topics.ARM_COMMAND, commands.append)
    profile = load_profile('pepper')
    person = standing_person(0.8)
    hand = person[HAND]
    graph.publish(topics.SKELETON, Skeleton(0.0, 'base_link', person), 'test')
    graph.publish(topics.PREDICTION, HandPoint(0.0, 'base_link', hand), 'test')
    graph.run_until(0.0)
    assert commands == [] and node.drops.counts['no_joint_state'] == 1
    graph.publish(topics.JOINT_STATES, JointStates(0.0, profile.joints, profile.rest,
                                                   np.zeros(0)), 'test')
    # The prediction may come first; the pair is made by stamp.
    graph.publish(topics.PREDICTION, HandPoint(1 / 30, 'base_link', hand), 'test')
    graph.publish(topics.SKELETON, Skeleton(1 / 30, 'base_link', person), 'test')
    graph.publish(topics.PREDICTION, HandPoint(2 / 30, 'base_link', hand), 'test')  # alone
    graph.run_until(1 / 30)
    assert len(commands) == 1
    command = commands[0]
    assert command.names == profile.joints
    assert np.all(command.positions <= profile.upper) and np.all(command.positions >=
                                                                 profile.lower)
    np.testing.assert_allclose(command.positions[0], profile.rest, atol=1e-9)   # at rest
    # The posture the command starts from at 0, then the horizon a frame apart: a guard
    # follows the plan whatever the phase of its tick (test_robot_bridges).
    sent = node.last_command
    np.testing.assert_allclose(command.times, np.arange(len(sent.horizon) + 1) / 30,
                               atol=1e-9)
    np.testing.assert_array_equal(command.positions, np.vstack([sent.start, sent.horizon]))
    bad = person.copy()
    bad[0] = np.inf
    graph.wire = False    # the wire refuses inf; a value handed over in-process is not checked
    graph.publish(topics.SKELETON, Skeleton(3 / 30, 'base_link', bad), 'test')
    graph.run_until(3 / 30)
    assert len(commands) == 1 and node.drops.counts['bad_skeleton'] == 1
    graph.publish(topics.SKELETON, Skeleton(4 / 30, 'base_link', person), 'test')
    graph.publish(topics.PREDICTION, HandPoint(4 / 30, 'base_link', np.full(3, np.nan)),
                  'test')
    graph.run_until(4 / 30)
    assert len(commands) == 1 and node.drops.counts['bad_prediction'] == 1


def test_conditioner_refuses_joint_states_without_its_joints(graph):
    node = graph.add_node('promp_conditioner')
    graph.publish(topics.JOINT_STATES, JointStates(0.0, ('HeadYaw',), np.zeros(1),
                                                   np.zeros(0)), 'test')
    graph.run_until(0.0)
    assert node.drops.counts['joint_state_missing'] == 1


def test_conditioner_drops_skeletons_and_predictions_in_another_frame(graph):
    node = graph.add_node('promp_conditioner', {'robot': 'romeo'})   # base frame 'body'
    commands = []
    graph.subscribe('probe', topics.ARM_COMMAND, commands.append)
    profile = load_profile('romeo')
    person = standing_person(0.8)
    graph.publish(topics.JOINT_STATES, JointStates(0.0, profile.joints, profile.rest,
                                                   np.zeros(0)), 'test')
    graph.publish(topics.SKELETON, Skeleton(0.0, 'base_link', person), 'test')
    graph.publish(topics.PREDICTION, HandPoint(0.0, 'body', person[HAND]), 'test')
    graph.publish(topics.SKELETON, Skeleton(1 / 30, 'body', person), 'test')
    graph.publish(topics.PREDICTION, HandPoint(1 / 30, 'camera', person[HAND]), 'test')
    graph.run_until(1 / 30)
    assert commands == [] and node.drops.counts['wrong_frame'] == 2
    assert any("'base_link'" in r.message and "'body'" in r.message for r in graph.logs
               if r.level == 'warn')
    graph.publish(topics.SKELETON, Skeleton(2 / 30, 'body', person), 'test')
    graph.publish(topics.PREDICTION, HandPoint(2 / 30, 'body', person[HAND]), 'test')
    graph.run_until(2 / 30)
    assert len(commands) == 1


def test_ingest_publishes_in_the_robot_profile_base_frame_by_default(graph):
    ingest = graph.add_node('skeleton_ingest', {'robot': 'romeo'})
    assert ingest.base_frame == 'body'
    assert graph.add_node('skeleton_ingest', {'robot': 'romeo', 'base_frame': 'odom'},
                          node_name='other').base_frame == 'odom'


def test_pending_frames_keep_the_window_and_at_most_max_pending_newest():
    rng = np.random.default_rng(3)
    pending = PendingFrames()
    stamps = rng.permutation(np.round(np.linspace(10.0, 10.4, 1000), 6))
    dropped = sum(pending.add(float(t), float(t)) for t in stamps)
    assert len(pending) == MAX_PENDING and dropped == 1000 - MAX_PENDING
    newest = np.sort(stamps)[-MAX_PENDING:]
    assert all(float(t) in pending for t in newest)
    assert pending.pop(float(newest[0])) == newest[0] and float(newest[0]) not in pending
    # The window on either side, as the plain rule |t - stamp| > window would have it.
    rest = [float(t) for t in newest[1:]]
    for now in (10.1, 10.9, 9.95):
        kept = PendingFrames()
        for t in rest:
            kept.add(t, None)
        kept.forget_far_from(now)
        assert [t for t in rest if t in kept] == [t for t in rest
                                                  if abs(t - now) <= PAIRING_WINDOW_S]


def test_a_flood_of_frames_that_never_pair_is_bounded_and_the_newest_still_pairs(graph):
    # Unpaired frames used to pile up within the window with no count bound, each new
    # message scanning all of them (1.2 ms per message at 8k pending).
    node = graph.add_node('promp_conditioner')
    commands = []
    graph.subscribe('probe', topics.ARM_COMMAND, commands.append)
    profile = load_profile('pepper')
    person = standing_person(0.8)
    graph.publish(topics.JOINT_STATES, JointStates(0.0, profile.joints, profile.rest,
                                                   np.zeros(0)), 'test')
    graph.wire = False          # thousands of CDR round trips would only slow the test
    stamps = 5.0 + np.arange(2000) * 1e-4
    for stamp in stamps:
        graph.publish(topics.SKELETON, Skeleton(float(stamp), 'base_link', person), 'test')
    graph.run_until(0.0)
    assert len(node.unpaired_skeletons) == MAX_PENDING
    assert node.drops.counts['unpaired_overflow'] == 2000 - MAX_PENDING
    assert any('unpaired_overflow' in r.message for r in graph.logs)
    graph.publish(topics.PREDICTION, HandPoint(float(stamps[0]), 'base_link', person[HAND]),
                  'test')                                # its skeleton was dropped
    graph.run_until(0.0)
    assert commands == [] and len(node.unpaired_predictions) == 1
    graph.publish(topics.PREDICTION, HandPoint(float(stamps[-1]), 'base_link', person[HAND]),
                  'test')
    graph.run_until(0.0)
    assert len(commands) == 1 and len(node.unpaired_skeletons) == MAX_PENDING - 1
