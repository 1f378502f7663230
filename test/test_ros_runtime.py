"""The rclpy adapter on real rclpy nodes; runs where ROS 2 Jazzy is sourced.

Everything here goes through real rclpy: parameters with descriptors, a Skeleton over a
real topic within one process, a malformed message on that topic, and a node process
that must refuse a bad parameter value.
"""
import os
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rcl_interfaces.msg import ParameterType  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402

from handshake_ros.core.messages import Skeleton  # noqa: E402
from handshake_ros.nodes import topics  # noqa: E402
from handshake_ros.runtimes.port import ParameterError, ParameterSpec  # noqa: E402
from handshake_ros.runtimes.ros_runtime import RosPort  # noqa: E402
from handshake_ros.wire.backend import RclpyBackend  # noqa: E402
from handshake_ros.wire.converters import encode  # noqa: E402

WAIT_S = 10.0


class Probe:
    """A node class for these tests: one parameter of each kind the port supports."""

    NAME = 'probe'
    PARAMETERS = (
        ParameterSpec('gain', 0.5, 'A bounded float.', minimum=0.0, maximum=1.0),
        ParameterSpec('count', 3, 'A bounded integer.', minimum=1, maximum=10),
        ParameterSpec('mode', 'fast', 'A string with choices.', choices=('fast', 'slow'),
                      dynamic=True),
        ParameterSpec('enabled', True, 'A flag.'),
        ParameterSpec('offset', [0.0, 0.0, 1.0], 'Exactly three numbers.'),
        ParameterSpec('extra', [], 'Any number of numbers.'),
    )


@pytest.fixture(scope='module')
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture
def make_node(ros):
    """make_node(name, **overrides): an rclpy node, destroyed after the test."""
    nodes = []

    def make(name, **overrides):
        node = rclpy.create_node(name, parameter_overrides=[
            Parameter(key, value=value) for key, value in overrides.items()])
        nodes.append(node)
        return node
    yield make
    for node in nodes:
        node.destroy_node()


def spin_until(node, done):
    deadline = time.monotonic() + WAIT_S
    while not done():
        assert time.monotonic() < deadline, 'timed out'
        rclpy.spin_once(node, timeout_sec=0.05)


def skeleton(stamp=12.5):
    joints = np.arange(45, dtype=np.float64).reshape(15, 3) * 0.01 + [0.8, -0.1, 0.2]
    return Skeleton(stamp=stamp, frame_id='base_link', joints=joints)


def test_parameters_are_declared_with_descriptors_and_ranges(make_node):
    node = make_node('probe_declare')
    port = RosPort(node, Probe)
    gain = node.describe_parameter('gain')
    assert gain.description == 'A bounded float.' and gain.read_only     # read once
    assert gain.type == ParameterType.PARAMETER_DOUBLE
    assert (gain.floating_point_range[0].from_value,
            gain.floating_point_range[0].to_value) == (0.0, 1.0)
    count = node.describe_parameter('count')
    assert count.type == ParameterType.PARAMETER_INTEGER
    assert (count.integer_range[0].from_value, count.integer_range[0].to_value) == (1, 10)
    mode = node.describe_parameter('mode')
    assert 'fast, slow' in mode.additional_constraints and not mode.read_only
    assert node.describe_parameter('enabled').type == ParameterType.PARAMETER_BOOL
    for name in ('offset', 'extra'):
        assert node.describe_parameter(name).type == ParameterType.PARAMETER_DOUBLE_ARRAY
    assert [port.parameter(spec.name) for spec in Probe.PARAMETERS] == \
        [0.5, 3, 'fast', True, [0.0, 0.0, 1.0], []]


def test_overrides_are_read_and_checked(make_node):
    port = RosPort(make_node('probe_overrides', gain=0.25, mode='slow', extra=[1.0, 2.0]),
                   Probe)
    assert (port.parameter('gain'), port.parameter('mode'), port.parameter('extra')) == \
        (0.25, 'slow', [1.0, 2.0])
    with pytest.raises(ParameterError, match='not declared'):
        port.parameter('gian')


@pytest.mark.parametrize('name, value', [
    ('gain', 2.0),              # outside the range (rclpy's check)
    ('gain', 1),                # an integer for a float
    ('count', 'many'),          # a string for an integer
    ('mode', 'medium'),         # not a choice (ParameterSpec's check)
    ('offset', [1.0, 2.0]),     # wrong length
])
def test_a_bad_value_is_refused_naming_the_parameter(make_node, name, value):
    with pytest.raises(ParameterError, match=name):
        RosPort(make_node(f'probe_bad_{name}_{type(value).__name__}', **{name: value}), Probe)


def test_run_time_changes_are_checked(make_node):
    node = make_node('probe_set')
    port = RosPort(node, Probe)
    refused, = node.set_parameters([Parameter('mode', value='medium')])
    assert not refused.successful and 'medium' in refused.reason
    accepted, = node.set_parameters([Parameter('mode', value='slow')])
    assert accepted.successful and port.parameter('mode') == 'slow'


def test_a_parameter_read_once_refuses_run_time_changes(make_node):
    node = make_node('probe_read_only')
    port = RosPort(node, Probe)
    refused, = node.set_parameters([Parameter('gain', value=0.75)])
    assert not refused.successful and 'read-only' in refused.reason
    assert port.parameter('gain') == 0.5


def test_a_node_with_a_bad_parameter_exits_with_status_1():
    code = ('import sys; from handshake_ros.runtimes.ros_entry_points import fake_robot_main; '
            "sys.exit(fake_robot_main(['fake_robot', '--ros-args', '-p', 'robot:=42']))")
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=300, env=dict(os.environ, RCUTILS_COLORIZED_OUTPUT='0'))
    assert done.returncode == 1
    output = done.stdout + done.stderr      # rcutils logs to stderr unless told otherwise
    assert 'cannot start' in output and "'robot'" in output


def test_a_skeleton_crosses_a_real_topic(make_node):
    node = make_node('probe_skeleton')
    port = RosPort(node, Probe)
    received = []
    port.subscribe(topics.SKELETON, received.append)
    publish = port.publisher(topics.SKELETON)
    sent = skeleton()

    def arrived():
        publish(sent)       # best effort: repeat until discovery has matched the pair
        return bool(received)
    spin_until(node, arrived)
    got = received[0]
    assert isinstance(got, Skeleton) and got.frame_id == 'base_link'
    assert got.stamp == pytest.approx(12.5, abs=1e-9)
    np.testing.assert_allclose(got.joints, sent.joints)


def test_a_malformed_message_is_counted_and_the_node_keeps_going(make_node):
    from geometry_msgs.msg import Pose, PoseArray
    from rclpy.serialization import serialize_message
    node = make_node('probe_malformed')
    port = RosPort(node, Probe)
    received = []
    port.subscribe(topics.SKELETON, received.append)
    raw = node.create_publisher(PoseArray, topics.SKELETON.name, qos_profile_sensor_data)
    bad = PoseArray(poses=[Pose() for _ in range(3)])      # a Skeleton has 15
    bad.header.frame_id = 'base_link'

    def counted():
        raw.publish(bad)
        return port.decode_failures.get(topics.SKELETON.name, 0) >= 2
    spin_until(node, counted)
    # Bytes that are not CDR of the type (cut short), as a broken publisher could send.
    truncated = bytes(serialize_message(bad))[:40]

    def counted_again():
        raw.publish(truncated)
        return port.decode_failures.get(topics.SKELETON.name, 0) >= 4
    spin_until(node, counted_again)
    assert not received
    # A good message from an ordinary rclpy publisher (Fast CDR's bytes) is read as ours.
    sent = skeleton()
    good = encode(sent, topics.SKELETON.ros_type, RclpyBackend())

    def arrived():
        raw.publish(good)
        return bool(received)
    spin_until(node, arrived)
    np.testing.assert_array_equal(received[0].joints, sent.joints)
    assert received[0].stamp == pytest.approx(sent.stamp, abs=1e-9)


def test_timer_clock_and_every_log_level(make_node):
    node = make_node('probe_timer')
    port = RosPort(node, Probe)
    ticks = []
    port.timer(0.01, lambda: ticks.append(port.now()))
    spin_until(node, lambda: len(ticks) >= 2)
    assert ticks[1] > ticks[0] > 0.0
    for _ in range(2):      # each level twice: rclpy ties a call site to one severity
        for level in ('debug', 'info', 'warn', 'error'):
            port.log(level, f'probe {level}')
    with pytest.raises(ValueError, match='level'):
        port.log('fatal', 'no such port level')
