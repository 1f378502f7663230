"""The in-process runtime: ordering, the CDR round trip, parameters, bad input."""
import numpy as np
import pytest

from handshake_ros.core.messages import HandPoint, JointStates, Skeleton
from handshake_ros.nodes import topics
from handshake_ros.nodes.promp_conditioner import PrompConditioner
from handshake_ros.runtimes.inprocess import InProcessGraph
from handshake_ros.runtimes.parameters_file import (default_parameters_file,
                                                    load_parameters_file)
from handshake_ros.runtimes.port import checked_parameters, ParameterError, ParameterSpec
from handshake_ros.wire.cdr import to_cdr
from handshake_ros.wire.typestore import jazzy_typestore


def test_messages_pass_through_cdr_and_arrive_in_order():
    graph = InProcessGraph()
    got = []
    graph.subscribe('probe', topics.PREDICTION, lambda value: got.append(value))
    sent = HandPoint(0.25, 'base_link', np.array([0.1, -0.2, 0.3]))
    graph.publish(topics.PREDICTION, sent, 'test')
    graph.publish(topics.PREDICTION, HandPoint(0.5, 'base_link', np.zeros(3)), 'test')
    assert got == []            # delivered by the executor, not inside publish
    graph.run_until(0.0)
    assert [g.stamp for g in got] == [0.25, 0.5]
    assert got[0] is not sent   # decoded from bytes, not the same object
    np.testing.assert_array_equal(got[0].point, sent.point)
    assert graph.published[topics.PREDICTION.name] == 2


def test_a_topic_nobody_hears_is_counted_but_not_encoded(monkeypatch):
    from handshake_ros.runtimes import inprocess
    encoded = []
    monkeypatch.setattr(inprocess, 'to_cdr', lambda value, ros_type: encoded.append(ros_type)
                        or to_cdr(value, ros_type))
    graph = InProcessGraph()
    port = inprocess.InProcessPort(graph, 'test', {})
    skeleton = Skeleton(0.0, 'base_link', np.zeros((15, 3)))
    graph.publish(topics.SKELETON_MARKERS, skeleton, 'test')
    assert encoded == [] and graph.published[topics.SKELETON_MARKERS.name] == 1
    assert port.subscriber_count(topics.SKELETON_MARKERS.name) == 0
    probed = []
    graph.add_tap(lambda topic, stamp, value: probed.append(topic.name), [topics.SKELETON.name])
    graph.publish(topics.SKELETON_MARKERS, skeleton, 'test')
    assert encoded == [] and probed == []
    recorded = []
    graph.add_tap(lambda topic, stamp, value: recorded.append(topic.name))  # a recorder
    assert port.subscriber_count(topics.SKELETON_MARKERS.name) == 1
    graph.publish(topics.SKELETON_MARKERS, skeleton, 'test')
    assert encoded == [topics.MARKER_ARRAY] and recorded == [topics.SKELETON_MARKERS.name]


def test_timers_fire_on_the_simulated_clock():
    graph = InProcessGraph()
    fired = []
    graph.add_timer('a', 0.1, lambda: fired.append(('a', round(graph.now, 6))))
    graph.add_timer('b', 0.25, lambda: fired.append(('b', round(graph.now, 6))))
    graph.run_until(0.5)
    assert fired == [('a', 0.1), ('a', 0.2), ('b', 0.25), ('a', 0.3), ('a', 0.4),
                     ('b', 0.5), ('a', 0.5)]
    assert graph.now == 0.5


def test_publishing_the_wrong_type_or_mixing_message_types_fails():
    graph = InProcessGraph()
    with pytest.raises(TypeError, match='carries HandPoint'):
        graph.publish(topics.PREDICTION, Skeleton(0.0, 'b', np.zeros((15, 3))), 'test')
    graph.declare_topic(topics.SKELETON)
    with pytest.raises(ValueError, match='carries geometry_msgs/msg/PoseArray'):
        graph.declare_topic(topics.camera_topic(topics.SKELETON.name, topics.MARKER_ARRAY))


def test_undecodable_bytes_are_dropped_with_a_warning_not_raised():
    graph = InProcessGraph()
    got = []
    graph.subscribe('probe', topics.JOINT_STATES, got.append)
    typestore = jazzy_typestore()
    cls = typestore.types[topics.JOINT_STATE]
    good = to_cdr(JointStates(0.0, ('a', 'b'), np.array([0.1, 0.2]), np.zeros(0)),
                  topics.JOINT_STATE)
    message = typestore.deserialize_cdr(good, topics.JOINT_STATE)
    # Three names for two positions: valid CDR, invalid JointState.
    bad = cls(header=message.header, name=['a', 'b', 'c'], position=message.position,
              velocity=message.velocity, effort=message.effort)
    graph.publish_raw(topics.JOINT_STATES, typestore.serialize_cdr(bad, topics.JOINT_STATE))
    graph.publish_raw(topics.JOINT_STATES, b'\x00\x01garbage')
    graph.publish_raw(topics.JOINT_STATES, good)
    graph.run_until(0.0)
    assert [g.names for g in got] == [('a', 'b')]
    assert any(r.level == 'warn' and topics.JOINT_STATES.name in r.message
               for r in graph.logs)


def test_shipped_parameters_file_fits_every_node_declaration():
    values = load_parameters_file(default_parameters_file())
    from handshake_ros.nodes.registry import NODE_CLASSES, node_class
    for name in NODE_CLASSES:
        cls = node_class(name)
        own = {k: v for k, v in values.get(name, {}).items()}
        declared = {spec.name for spec in cls.PARAMETERS}
        shared = {k: v for k, v in values['/**'].items() if k in declared}
        checked_parameters(cls, {**shared, **own}, f'node {name}')   # raises if not


def test_parameters_file_errors_name_the_file(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('promp_conditioner:\n  parameters: {robot: pepper}\n')
    with pytest.raises(ParameterError, match='bad.yaml.*ros__parameters'):
        load_parameters_file(bad)
    with pytest.raises(ParameterError, match='cannot read'):
        load_parameters_file(tmp_path / 'missing.yaml')


def test_unknown_or_out_of_range_parameters_are_refused():
    with pytest.raises(ParameterError, match='unknown parameter.*horizn'):
        checked_parameters(PrompConditioner, {'horizn': 3}, 'node promp_conditioner')
    with pytest.raises(ParameterError, match="'horizon' must be within"):
        checked_parameters(PrompConditioner, {'horizon': 0}, 'node promp_conditioner')
    with pytest.raises(ParameterError, match='must be one of'):
        checked_parameters(PrompConditioner, {'method': 'magic'}, 'node promp_conditioner')
    spec = ParameterSpec('xyz', [0.0, 0.0, 0.0], 'a point')
    assert spec.check((1, 2, 3), 'here') == [1.0, 2.0, 3.0]
    with pytest.raises(ParameterError, match='3 numbers'):
        spec.check([1.0], 'here')
    with pytest.raises(ParameterError, match='true or false'):
        ParameterSpec('flag', False, 'a flag').check('yes', 'here')
    # As rclpy: no integer for a float, no float (nor inf) for an integer.
    with pytest.raises(ParameterError, match=r'write 2\.0'):
        ParameterSpec('rate', 1.0, 'a rate').check(2, 'here')
    for value in (5.0, float('inf')):
        with pytest.raises(ParameterError, match='integer'):
            ParameterSpec('count', 3, 'a count').check(value, 'here')
