"""The nodes as real ROS 2 Jazzy processes over Fast DDS: the tier `.ci/run` runs with
the Jazzy wheels (requirements-ros.txt).

Each node runs as its own process through its console script with `--ros-args
--params-file config/handshake.yaml` and the overrides handshake.launch.py gives it
(launch_ros is not installable from PyPI, so the test starts what the launch file
would), on a private domain (random ROS_DOMAIN_ID, discovery on localhost only). A probe
node in this process listens and calls the parameter services. Two graphs: Pepper with
the fake robot and the Pepper bridge (joint_trajectory mode), Elenoide with the fake
robot and the Elenoide bridge; the Elenoide conditioner is killed mid-reach. The last
test stops every node with SIGINT.
"""
from collections import defaultdict
import os
import re
import signal
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rcl_interfaces.msg import Parameter as ParameterMessage  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import (DescribeParameters, GetParameters,  # noqa: E402
                                ListParameters, SetParameters)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data, QoSProfile  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402

from handshake_ros.core.kinect_joints import UPPER  # noqa: E402
from handshake_ros.core.messages import CameraBodies, JointStates, Skeleton  # noqa: E402
from handshake_ros.nodes import topics  # noqa: E402
from handshake_ros.nodes.registry import node_class  # noqa: E402
from handshake_ros.nodes.responder_placement import recording_truth  # noqa: E402
from handshake_ros.ntu.camera_frames import ntu_camera_frames  # noqa: E402
from handshake_ros.robots.robot_profile import load_profile  # noqa: E402
from handshake_ros.runtimes.node_processes import NodeProcess, ros_environment  # noqa: E402
from handshake_ros.runtimes.parameters_file import default_parameters_file  # noqa: E402
from handshake_ros.runtimes.ros_runtime import PARAMETER_TYPES  # noqa: E402
from handshake_ros.runtimes.simulation_graph import replay_recording  # noqa: E402
from handshake_ros.wire.backend import RclpyBackend  # noqa: E402
from handshake_ros.wire.converters import decode  # noqa: E402

START_S = 180.0         # generous: the machine may be busy; start-up is measured elsewhere
REPLAY_S = 90.0
RELIABLE = QoSProfile(depth=100)
#: What handshake.launch.py gives skeleton_replay with source:=replay of an NTU file...
LAUNCH_REPLAY_OVERRIDES = {'exclude_body_ids': 'responder',
                           'wait_for_topics': '/handshake/skeleton:2,/handshake/prediction:1'}
#: ... and here, with the probe as one more subscriber of the camera and skeleton topics.
REPLAY_OVERRIDES = {**LAUNCH_REPLAY_OVERRIDES, 'wait_for_subscribers': 2,
                    'wait_for_topics': '/handshake/skeleton:3,/handshake/prediction:1'}
FINISHED = re.compile(r'finished .*: (\d+) frames published')
BACKEND = RclpyBackend()


class Probe:
    """A test-side rclpy node on a graph's domain, spun in a thread; it keeps every
    message it hears as (arrival wall time, decoded value)."""

    def __init__(self, env):
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = env['ROS_AUTOMATIC_DISCOVERY_RANGE']
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(env['ROS_DOMAIN_ID']),
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('test_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.heard = defaultdict(list)
        self.subscriptions = {}
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    def listen(self, topic, qos=qos_profile_sensor_data):
        """Keep the decoded messages of a port Topic."""
        heard = self.heard[topic.name]

        def keep(message):
            heard.append((time.time(), decode(message, topic.ros_type, topic.domain_type)))
        self.subscriptions[topic.name] = self.node.create_subscription(
            BACKEND.message_class(topic.ros_type), topic.name, keep, qos)
        return heard

    def wait_matched(self, publishers, timeout_s=START_S):
        """Wait until each listened topic's subscription is matched with its publishers
        ({topic name: count}). The replay waits only for the graph to know of its
        subscribers; the probe's own reader can match a node's writer later, and every
        message before that is lost to the test (one CI run missed 15 commands so)."""
        deadline = time.monotonic() + timeout_s
        while True:
            matched = {name: self.subscriptions[name].get_publisher_count()
                       for name in publishers}
            missing = {name: n for name, n in matched.items() if n < publishers[name]}
            if not missing:
                return
            assert time.monotonic() < deadline, f'probe not matched: {missing}'
            time.sleep(0.02)

    def call(self, service_type, name, request, timeout_s=30.0, resend_s=5.0):
        """The service's answer. A request sent just after discovery can go unanswered
        (the service's response writer not yet matched with our reader: ros2/rmw_fastrtps
        #238, #390; one CI run waited 30 s for one), so an unanswered request is sent
        again every `resend_s`: every service called here may take a request twice."""
        client = self.node.create_client(service_type, name)
        try:
            assert client.wait_for_service(timeout_sec=timeout_s), f'no service {name}'
            futures = [client.call_async(request)]
            deadline = time.monotonic() + timeout_s
            resend = time.monotonic() + resend_s
            while not any(future.done() for future in futures):
                assert time.monotonic() < deadline, f'{name}: no answer'
                if time.monotonic() > resend:
                    futures.append(client.call_async(request))
                    resend = time.monotonic() + resend_s
                time.sleep(0.01)
            return next(future for future in futures if future.done()).result()
        finally:
            self.node.destroy_client(client)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=5.0)


class Graph:
    """Node processes on one private domain, and a probe on it."""

    def __init__(self):
        self.env = ros_environment()
        self.probe = Probe(self.env)
        self.nodes = {}
        self.ready_s = {}

    def start(self, name, **parameters):
        node = NodeProcess(name, self.env, default_parameters_file(), parameters)
        self.nodes[name] = node
        return node

    def wait_ready(self):
        for name, node in self.nodes.items():
            if name not in self.ready_s:
                self.ready_s[name] = node.wait_ready(START_S)
                assert self.ready_s[name] is not None, f'{name} did not start:\n{node.output}'

    def close(self):
        for node in self.nodes.values():
            node.finish()
        self.probe.close()


def start_graph(robot, bridge, recording, **bridge_parameters):
    graph = Graph()
    graph.start('fake_robot', robot=robot)
    graph.start(bridge, robot=robot, **bridge_parameters)
    graph.start('skeleton_ingest', robot=robot, responder_recording=str(recording))
    graph.start('hand_predictor', robot=robot)
    graph.start('promp_conditioner', robot=robot)
    # Reliable, as RViz and robot_state_publisher subscribe by default: a stream is
    # offered reliable (port.QOS_STREAM) so that they hear it.
    for topic in (topics.ARM_COMMAND, topics.JOINT_STATES, topics.SKELETON, topics.PREDICTION,
                  topics.TARGET):
        graph.probe.listen(topic, RELIABLE if topic.qos in ('reliable', 'stream')
                           else qos_profile_sensor_data)
    return graph


@pytest.fixture(scope='module')
def pepper(recording):
    graph = start_graph('pepper', 'pepper_bridge', recording, mode='joint_trajectory')
    graph.probe.listen(topics.trajectory_topic('/joint_trajectory'), RELIABLE)
    graph.probe.listen(topics.camera_topic('/skeleton/bodies', topics.POSE_ARRAY))
    graph.wait_ready()
    graph.probe.wait_matched({name: 1 for name in graph.probe.subscriptions
                              if name != '/skeleton/bodies'})
    replay = graph.start('skeleton_replay', input=str(recording), robot='pepper',
                         **REPLAY_OVERRIDES)
    done = replay.wait_for('finished', REPLAY_S)
    assert done is not None, f'the replay did not finish:\n{replay.output}'
    time.sleep(0.5)             # the last commands reach the robot
    graph.published = int(FINISHED.search(replay.output).group(1))
    yield graph
    graph.close()


@pytest.fixture(scope='module')
def elenoide(recording):
    graph = start_graph('elenoide', 'elenoide_bridge', recording)
    graph.probe.listen(topics.trajectory_topic('/elenoide/arm_controller/joint_trajectory'),
                       RELIABLE)
    graph.wait_ready()
    yield graph
    graph.close()


def test_streams_reach_a_reliable_subscriber_as_rviz_makes(pepper):
    for topic in (topics.SKELETON, topics.PREDICTION, topics.TARGET, topics.JOINT_STATES):
        assert topic.qos == 'stream' and values(pepper, topic.name), topic.name


def values(graph, topic_name):
    return [value for _, value in graph.probe.heard[topic_name]]


def positions(trajectories):
    return np.concatenate([np.asarray(t.positions) for t in trajectories])


def within_limits(profile, points, tolerance=1e-9):
    return bool(np.all(points >= profile.lower - tolerance) and
                np.all(points <= profile.upper + tolerance))


def command_lag_s(graph):
    """How late the graph ran in this run: the 90th percentile of the arm commands'
    arrival at the probe after their own stamps (the skeleton's), in seconds."""
    heard = graph.probe.heard[topics.ARM_COMMAND.name]
    return float(np.percentile([arrival - command.stamp for arrival, command in heard], 90))


def final_error(graph, recording, profile, lag_s=0.0):
    """The robot hand's distance to the partner's at the partner's arrival, measured as
    the in-process ReachProbe does: the arm's joint state when that skeleton came in,
    or `lag_s` later (the in-process graph runs with no transport or scheduling lag)."""
    truth = recording_truth(recording, profile)
    rotation = _rotation(truth.camera_rpy)
    frames = [frame for _, frame in ntu_camera_frames(recording)]
    contact = frames[truth.contact_frame]
    partner = [i for i, body in enumerate(contact.body_ids) if body != truth.responder_body_id]
    expected = rotation @ contact.joints[partner[0], 11] + truth.camera_xyz   # HandRight
    skeletons = values(graph, topics.SKELETON.name)
    hands = np.array([s.joints[UPPER['HandRight']] for s in skeletons])
    match = int(np.argmin(np.linalg.norm(hands - expected, axis=1)))
    assert np.linalg.norm(hands[match] - expected) < 1e-4, 'arrival frame not received'
    stamp = skeletons[match].stamp
    states = [s for s in values(graph, topics.JOINT_STATES.name)
              if s.stamp <= stamp + lag_s]
    index = {name: i for i, name in enumerate(states[-1].names)}
    q = np.asarray(states[-1].positions)[[index[n] for n in profile.joints]]
    return float(np.linalg.norm(profile.kinematics().forward(q) - hands[match]))


def _rotation(rpy):
    from scipy.spatial.transform import Rotation
    return Rotation.from_euler('xyz', rpy).as_matrix()


# ------------------------------------------------------------------ the Pepper graph
def test_replay_drives_the_robot_within_its_limits_like_the_in_process_graph(
        pepper, recording):
    profile = load_profile('pepper')
    commands = values(pepper, topics.ARM_COMMAND.name)
    skeletons = values(pepper, topics.SKELETON.name)
    camera = values(pepper, '/skeleton/bodies')
    assert all(isinstance(v, CameraBodies) for v in camera)
    assert all(isinstance(v, Skeleton) for v in skeletons)
    # No frame lost at start: the replay waited for the graph to listen, so the
    # recording's first frame reached the probe and went through skeleton_ingest.
    first = next(frame for _, frame in ntu_camera_frames(recording))
    truth = recording_truth(recording, profile)
    partner = [i for i, body in enumerate(first.body_ids) if body != truth.responder_body_id]
    np.testing.assert_allclose(camera[0].joints[0], first.joints[partner[0]])
    assert skeletons[0].stamp == camera[0].stamp, pepper.nodes['skeleton_ingest'].output
    # Later frames are best effort (sensor QoS, depth 5): a process the busy machine does
    # not run for a few frame periods may miss one; the in-process graph dropped none.
    lost = {'camera': pepper.published - len(camera),
            'skeleton': pepper.published - len(skeletons),
            'command': pepper.published - len(commands)}
    gaps = np.diff([s.stamp for s in skeletons]) * 30.0
    print(f'frames published {pepper.published}, not received {lost}; skeleton gaps '
          f'(frames) {np.round(gaps[gaps > 1.5]).astype(int).tolist()}')
    assert all(0 <= n <= 0.1 * pepper.published for n in lost.values()), \
        (lost, pepper.nodes['skeleton_ingest'].output)
    assert all(tuple(c.names) == profile.joints for c in commands)
    assert within_limits(profile, positions(commands))
    states = values(pepper, topics.JOINT_STATES.name)
    assert all(isinstance(s, JointStates) for s in states)
    measured = np.array([s.positions for s in states])
    assert within_limits(profile, measured, 1e-6)
    moved = np.abs(measured - measured[0]).max()
    assert moved > 0.2, 'the arm did not reach'
    inprocess = replay_recording(recording, 'pepper', default_parameters_file(), {
        'skeleton_ingest': {'responder_recording': str(recording)},
        'skeleton_replay': LAUNCH_REPLAY_OVERRIDES})
    # Same nodes and inputs; over ROS the fake robot ticks on the wall clock, not in
    # step with the camera, and each hop adds its lag. At the arrival the arm is still
    # closing in fast, so the lag shows: the ROS arm is judged the lag measured in this
    # run (the commands' arrival after their stamps, plus a control period) after the
    # arrival, and must be no more than 1 cm worse than in-process. (While a command's
    # first point lay a frame ahead, a fake robot that ticked just after each command fell
    # several frames behind: 2.1-5.1 cm in about one run in eight.)
    lag = command_lag_s(pepper) + 1.0 / profile.control_rate
    ros = final_error(pepper, recording, profile, lag)
    print(f'final error: ROS {ros:.4f} m ({final_error(pepper, recording, profile):.4f} '
          f'at the arrival, judged {lag:.3f} s later), in-process '
          f'{inprocess["final_error_m"]:.4f} m; {len(commands)} commands for '
          f'{pepper.published} frames; ready s {pepper.ready_s}')
    late = [arrival - command.stamp for arrival, command in
            pepper.probe.heard[topics.ARM_COMMAND.name]]
    print(f'command arrival after its stamp: median {np.median(late):.3f} s, '
          f'max {max(late):.3f} s')
    # What the nodes on the way said (drops, stale commands held), should it fail.
    said = {name: pepper.nodes[name].output for name in
            ('promp_conditioner', 'pepper_bridge', 'fake_robot') if name in pepper.nodes}
    assert ros < inprocess['final_error_m'] + 0.01, said
    assert inprocess['frames'] == pepper.published


def test_the_pepper_bridge_sends_guarded_joint_trajectories(pepper):
    profile = load_profile('pepper')
    sent = values(pepper, '/joint_trajectory')
    assert len(sent) > 10
    assert all(tuple(t.names) == profile.joints and len(t.times) == 1 for t in sent)
    points = positions(sent)
    assert within_limits(profile, points)
    steps = np.abs(np.diff(points, axis=0))
    elapsed = np.diff([t.stamp for t in sent])[:, None]
    # Within the velocity limits from one command to the next (a late tick may move
    # further, in its longer time), and each move gets the time those limits need.
    assert np.all(steps <= profile.max_velocity * elapsed * (1 + 1e-6) + 1e-9)
    needed = np.max(steps / profile.max_velocity, axis=1)
    assert np.all(np.array([t.times[0] for t in sent[1:]]) >= needed - 1e-6)


@pytest.mark.parametrize('name', ['skeleton_ingest', 'hand_predictor', 'promp_conditioner',
                                  'fake_robot', 'pepper_bridge', 'skeleton_replay'])
def test_every_parameter_is_described_with_its_range(pepper, name):
    specs = node_class(name).PARAMETERS
    listed = pepper.probe.call(ListParameters, f'/{name}/list_parameters',
                               ListParameters.Request()).result.names
    assert {spec.name for spec in specs} <= set(listed)
    described = pepper.probe.call(
        DescribeParameters, f'/{name}/describe_parameters',
        DescribeParameters.Request(names=[spec.name for spec in specs])).descriptors
    for spec, descriptor in zip(specs, described):
        assert descriptor.name == spec.name
        assert descriptor.description == spec.description, spec.name
        assert descriptor.type == PARAMETER_TYPES[spec.kind].value, spec.name
        assert descriptor.read_only == (not spec.dynamic), spec.name
        if spec.kind is float and spec.minimum is not None:
            bounds = descriptor.floating_point_range[0]
            assert (bounds.from_value, bounds.to_value) == (spec.minimum, spec.maximum)
        if spec.kind is int and spec.minimum is not None:
            bounds = descriptor.integer_range[0]
            assert (bounds.from_value, bounds.to_value) == (spec.minimum, spec.maximum)
        if spec.choices:
            assert all(choice in descriptor.additional_constraints for choice in spec.choices)


@pytest.mark.parametrize('name', ['skeleton_ingest', 'hand_predictor', 'promp_conditioner',
                                  'fake_robot', 'pepper_bridge'])
def test_set_of_a_parameter_read_once_is_refused(pepper, name):
    spec = next(spec for spec in node_class(name).PARAMETERS if spec.kind is float)
    before = get_parameter(pepper, name, spec.name)
    other = (before + spec.maximum) / 2 if spec.maximum not in (None, before) else before + 1.0
    request = SetParameters.Request(parameters=[ParameterMessage(
        name=spec.name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                             double_value=other))])
    result, = pepper.probe.call(SetParameters, f'/{name}/set_parameters', request).results
    assert not result.successful and 'read-only' in result.reason
    assert get_parameter(pepper, name, spec.name) == before


def get_parameter(graph, node, name):
    value, = graph.probe.call(GetParameters, f'/{node}/get_parameters',
                              GetParameters.Request(names=[name])).values
    return {ParameterType.PARAMETER_DOUBLE: value.double_value,
            ParameterType.PARAMETER_BOOL: value.bool_value}[value.type]


def test_set_of_a_parameter_the_node_rereads_is_applied(pepper, recording):
    # A second replay on its own topic, fast: `loop` set while it plays keeps it playing.
    heard = pepper.probe.listen(topics.camera_topic('/loop_test/bodies', topics.POSE_ARRAY))
    replay = NodeProcess('skeleton_replay', pepper.env, default_parameters_file(), {
        'input': str(recording), 'topic': '/loop_test/bodies', 'rate': 3.0, 'gap_s': 0.0},
        node_name='loop_test')
    pepper.nodes['loop_test'] = replay
    assert replay.wait_ready(START_S) is not None, replay.output
    request = SetParameters.Request(parameters=[ParameterMessage(
        name='loop', value=ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                          bool_value=True))])
    result, = pepper.probe.call(SetParameters, '/loop_test/set_parameters', request).results
    assert result.successful
    assert get_parameter(pepper, 'loop_test', 'loop') is True
    one_pass = pepper.published
    deadline = time.monotonic() + REPLAY_S
    while len(heard) < 1.5 * one_pass:
        assert time.monotonic() < deadline, f'{len(heard)} frames; {replay.output}'
        time.sleep(0.1)
    assert 'finished' not in replay.output


# ------------------------------------------------------------------ the Elenoide graph
def test_the_bridge_holds_the_arm_when_the_conditioner_dies_mid_reach(elenoide, recording):
    profile = load_profile('elenoide')
    bridge_topic = '/elenoide/arm_controller/joint_trajectory'
    replay = elenoide.start('skeleton_replay', input=str(recording), robot='elenoide',
                            **REPLAY_OVERRIDES)
    commands = elenoide.probe.heard[topics.ARM_COMMAND.name]
    deadline = time.monotonic() + REPLAY_S
    rest = None
    while True:         # mid-reach: the commanded arm has left its rest posture
        assert time.monotonic() < deadline, f'no reach:\n{replay.output}'
        if commands:
            rest = np.asarray(commands[0][1].positions[0]) if rest is None else rest
            if np.abs(np.asarray(commands[-1][1].positions[0]) - rest).max() > 0.15:
                break
        time.sleep(0.01)
    conditioner = elenoide.nodes['promp_conditioner']
    conditioner.process.kill()
    conditioner.process.wait(timeout=10)
    killed = time.time()
    time.sleep(1.5)
    last_command = commands[-1][0]
    assert last_command < killed + 0.1
    stale = float(profile.bridge.get('stale_after_s', 0.2))
    sent = elenoide.probe.heard[bridge_topic]
    settled = killed + stale + 0.3
    after = [value for arrival, value in sent if arrival > settled]
    before = [value for arrival, value in sent if arrival <= settled]
    assert before, 'the Elenoide bridge sent nothing'
    # Holding: nothing new once the commands are stale (it sends only changes).
    held = np.asarray(before[-1].positions[0])
    assert all(np.allclose(np.asarray(v.positions[0]), held) for v in after)
    states = [(arrival, value) for arrival, value in elenoide.probe.heard[
        topics.JOINT_STATES.name] if arrival > settled]
    assert len(states) > 5
    still = np.array([v.positions for _, v in states])
    assert np.abs(still - still[0]).max() < 1e-3, 'the fake arm kept moving'
    assert elenoide.nodes['elenoide_bridge'].process.poll() is None
    # Elenoide's valves: every command on the resolution grid from the first, in limits.
    points = positions(before)
    resolution = float(profile.bridge.get('resolution_rad', 0.0))
    assert within_limits(profile, points)
    if resolution > 0:
        steps = (points[1:] - points[0]) / resolution
        np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)


# ------------------------------------------------------------------ start and stop
BAD_STARTS = [
    ('fake_robot', {'robot': 'no_such_robot'}, 'no_such_robot'),
    ('fake_robot', {'rate_hz': 30}, "'rate_hz'"),                   # an integer for a float
    ('fake_robot', {'physics_rate_hz': 5.0}, "'physics_rate_hz'"),  # below its range
    ('skeleton_ingest', {'input_topic': '/bad topic'}, "'input_topic'"),
    ('promp_conditioner', {'method': 'teleport'}, "'method'"),
]


def test_a_bad_parameter_or_topic_name_stops_a_node_with_one_line():
    env = ros_environment()
    started = [(NodeProcess(name, env, default_parameters_file(), parameters), expected)
               for name, parameters, expected in BAD_STARTS]
    started.append((NodeProcess('fake_robot', env, '/no/such/params.yaml'), 'params file'))
    try:
        for node, expected in started:
            status = node.wait(START_S)
            lines = [line for line in node.lines if line.strip() and
                     not line.startswith('pybullet build time') and
                     'Failed to parse global arguments' not in line]
            assert status == 1, node.output
            assert len(lines) == 1 and 'cannot start' in lines[0] and expected in lines[0], \
                node.output
    finally:
        for node, _ in started:
            node.finish()


@pytest.mark.parametrize('robot', ['g1', 'icub', 'talos', 'tiago'])
def test_a_generated_profile_runs_the_nodes_with_robot_name(robot):
    """`robot:=NAME` for the profiles `handshake profile` made: the nodes that load the
    profile (URDF, kinematics, pybullet) start and stop cleanly."""
    env = ros_environment()
    nodes = [NodeProcess(name, env, default_parameters_file(), {'robot': robot})
             for name in ('fake_robot', 'promp_conditioner', 'skeleton_ingest')]
    try:
        for node in nodes:
            assert node.wait_ready(START_S) is not None, node.output
        for node in nodes:
            assert node.stop(timeout_s=5.0)[0] == 0, node.output
            assert 'Traceback' not in node.output
    finally:
        for node in nodes:
            node.finish()


def test_sigint_stops_every_node_at_once_and_cleanly(pepper, elenoide):
    """Last: it ends both graphs. Every node still running exits 0 within 2 s, quietly."""
    running = [node for graph in (pepper, elenoide) for node in graph.nodes.values()
               if node.process.poll() is None]
    assert len(running) >= 12
    for node in running:
        node.process.send_signal(signal.SIGINT)
    sent = time.monotonic()
    for node in running:
        status = node.wait(10.0)
        took = time.monotonic() - sent
        assert status == 0, f'{node.name}: status {status}\n{node.output}'
        assert took < 2.0, f'{node.name} took {took:.2f} s'
        assert 'Traceback' not in node.output and 'RCLError' not in node.output, node.output
