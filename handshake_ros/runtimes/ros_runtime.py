"""The `ros` runtime: the port on one rclpy Node per node class (ROS 2 Jazzy).

Kept thin on purpose: the node logic lives in the node classes, the message mapping in
`handshake_ros.wire`; this module only declares parameters, makes publishers,
subscriptions and timers, and runs the Jazzy `main()` idiom. Only the console scripts
(`ros_entry_points`) import it, so the rest of the package works without ROS.

Messages cross rclpy as CDR bytes (raw subscriptions, bytes published), made and read by
wire.cdr as in the in-process runtime: going through rclpy's Python message classes
costs about three times as much per message (a camera frame's PoseArray most:
`tools/ros_message_cost.py`), and the bytes are the same (test_wire_cdr). The classes
still give rclpy each topic's type.
"""
from contextlib import contextmanager
import math
import sys

import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
import rclpy.time

from handshake_ros.nodes.registry import node_class
from handshake_ros.runtimes.port import ParameterError, QOS_RELIABLE, QOS_SENSOR, QOS_STREAM
from handshake_ros.wire.backend import RclpyBackend
from handshake_ros.wire.cdr import from_cdr, prepare, to_cdr
from handshake_ros.wire.converters import can_decode
from handshake_ros.wire.errors import WireError

QOS_PROFILES = {
    QOS_SENSOR: qos_profile_sensor_data,     # best effort, keep last 5
    QOS_RELIABLE: QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE),
    QOS_STREAM: qos_profile_sensor_data,     # what a node hears a stream with
}
#: What a publisher offers, where it differs from what a subscriber asks for.
OFFERED_PROFILES = {**QOS_PROFILES,
                    QOS_STREAM: QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                                           reliability=ReliabilityPolicy.RELIABLE)}
PARAMETER_TYPES = {
    bool: Parameter.Type.BOOL,
    int: Parameter.Type.INTEGER,
    float: Parameter.Type.DOUBLE,
    str: Parameter.Type.STRING,
    list: Parameter.Type.DOUBLE_ARRAY,
}
#: At most one warning about undecodable messages this often (all topics share it).
DECODE_WARNING_PERIOD_S = 5.0
INT64_MIN, INT64_MAX = -2 ** 63, 2 ** 63 - 1
#: rcl's error type (rclpy raises it from init for bad --ros-args, e.g. a missing
#: params file); rclpy's own modules reach it the same way.
RCLError = rclpy_implementation.RCLError
#: The parameter that makes a node use tf2 (skeleton_ingest); tf2_ros is imported only then.
USE_TF = 'use_tf'
MISSING_TF2 = ('tf2_ros is not installed (apt install ros-jazzy-tf2-ros-py and source '
               'ROS), or set it false and give camera_xyz / camera_rpy')


def parameter_descriptor(spec):
    """The rcl_interfaces descriptor of a ParameterSpec: what `ros2 param describe` shows."""
    # Read-only unless the node reads it again while running: otherwise `ros2 param set`
    # would report success and change nothing.
    descriptor = ParameterDescriptor(description=spec.description,
                                     type=PARAMETER_TYPES[spec.kind].value,
                                     read_only=not spec.dynamic)
    bounded = spec.minimum is not None or spec.maximum is not None
    if spec.kind is float and bounded:
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=-sys.float_info.max if spec.minimum is None else float(spec.minimum),
            to_value=sys.float_info.max if spec.maximum is None else float(spec.maximum),
            step=0.0)]
    elif spec.kind is int and bounded:
        descriptor.integer_range = [IntegerRange(
            from_value=INT64_MIN if spec.minimum is None else math.ceil(spec.minimum),
            to_value=INT64_MAX if spec.maximum is None else math.floor(spec.maximum),
            step=1)]
    if spec.choices is not None:
        descriptor.additional_constraints = f'one of: {", ".join(spec.choices)}'
    elif spec.kind is list and spec.default:
        descriptor.additional_constraints = f'exactly {len(spec.default)} numbers'
    return descriptor


def _plain(spec, value):
    # rclpy may hand DOUBLE_ARRAY values over as array.array; ParameterSpec.check wants a list.
    return list(value) if spec.kind is list and value is not None else value


class RosPort:
    """The node port (runtimes/port.py) on an rclpy Node.

    Declares every ParameterSpec of `node_class` at construction (overrides come from
    `--ros-args -p`/`--params-file`, i.e. the launch files' YAML) and raises
    ParameterError if a value does not fit, so the process can exit with a clear message.
    """

    def __init__(self, node, node_class):
        self._node = node
        self._where = f'node {node.get_name()}'
        self._specs = {spec.name: spec for spec in node_class.PARAMETERS}
        self._backend = RclpyBackend()
        self._tf = None
        self._publishers = {}
        #: Undecodable messages dropped so far, by topic name.
        self.decode_failures = {}
        for spec in self._specs.values():
            self._declare(spec)
        # Registered after the declarations, which _declare has checked already (rclpy runs
        # on-set callbacks while declaring too).
        node.add_on_set_parameters_callback(self._on_set_parameters)
        if USE_TF in self._specs and self.parameter(USE_TF):
            self._tf = self._start_tf()     # at start, so a missing tf2 stops the node now

    def _declare(self, spec):
        type_ = PARAMETER_TYPES[spec.kind]
        default = [float(v) for v in spec.default] if spec.kind is list else spec.default
        # rclpy infers the type from the default, and an empty list reads as BYTE_ARRAY
        # (ros2/rclpy#879): declare empty lists by type, then set the empty default if the
        # parameter is writable (a read-only one stays unset and reads as its default).
        value = type_ if spec.kind is list and not default else default
        try:
            self._node.declare_parameter(spec.name, value, parameter_descriptor(spec))
            if self._node.get_parameter_or(spec.name).type_ == Parameter.Type.NOT_SET and \
                    spec.dynamic:
                result, = self._node.set_parameters([Parameter(spec.name, type_, default)])
                if not result.successful:
                    raise ParameterError(f'{self._where}: parameter {spec.name!r}: '
                                         f'{result.reason}')
        except ParameterException as error:
            hint = ' (write floats with a decimal point, e.g. 1.0)' \
                if type_ in (Parameter.Type.DOUBLE, Parameter.Type.DOUBLE_ARRAY) else ''
            raise ParameterError(f'{self._where}: parameter {spec.name!r}: {error}{hint}') \
                from None
        self.parameter(spec.name)

    def _on_set_parameters(self, parameters):
        """Reject run-time changes (`ros2 param set`) that the declaration would reject."""
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:        # not ours (use_sim_time, QoS overrides): not ours to judge
                continue
            try:
                spec.check(_plain(spec, parameter.value), self._where)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def parameter(self, name):
        """The current, checked value; run-time changes show up on the next call."""
        spec = self._specs.get(name)
        if spec is None:
            raise ParameterError(f'{self._where}: parameter {name!r} is not declared; '
                                 f'declared: {", ".join(sorted(self._specs))}')
        value = self._node.get_parameter_or(name).value
        if value is None:       # a read-only empty list, declared by type only
            value = list(spec.default)
        return spec.check(_plain(spec, value), self._where)

    def publisher(self, topic):
        """publish(value): the domain value's CDR bytes (wire.cdr), published raw."""
        ros_type = topic.ros_type
        with self._topic_name_check(topic):
            publisher = self._node.create_publisher(
                self._message_class(topic), topic.name, OFFERED_PROFILES[topic.qos])
        self._publishers[topic.name] = publisher
        prepare(ros_type)

        def publish(value):
            # DDS sends only to matched readers: with none, the message would go nowhere,
            # so it is not built (the skeleton markers cost more than the skeleton).
            if publisher.get_subscription_count():
                publisher.publish(to_cdr(value, ros_type))
        return publish

    def subscribe(self, topic, callback):
        """callback(value) with each message's domain value, read from its CDR bytes;
        undecodable ones are counted, not fatal."""
        if not can_decode(topic.domain_type, topic.ros_type):
            raise ValueError(f'{topic.name}: {topic.domain_type.__name__} as '
                             f'{topic.ros_type} cannot be decoded (display only)')
        ros_type, domain_type = topic.ros_type, topic.domain_type
        message_class = self._message_class(topic)
        prepare(ros_type)       # before the subscription: ready when it is seen

        def on_message(data):
            try:
                value = from_cdr(data, ros_type, domain_type)
            except ValueError as error:     # WireError is a ValueError
                self._dropped(topic, error)
                return
            callback(value)
        with self._topic_name_check(topic):
            return self._node.create_subscription(
                message_class, topic.name, on_message, QOS_PROFILES[topic.qos], raw=True)

    @contextmanager
    def _topic_name_check(self, topic):
        """rclpy's InvalidTopicNameException as one ParameterError line naming the parameter
        that holds the name (rclpy's own message spans three lines with a caret)."""
        try:
            yield
        except NameValidationException as error:
            reason = str(error).splitlines()[0].rstrip(':')
            holders = [spec.name for spec in self._specs.values() if spec.kind is str and
                       self.parameter(spec.name) == topic.name]
            where = f'parameter {holders[0]!r}: ' if holders else ''
            raise ParameterError(f'{self._where}: {where}{reason}: {topic.name!r}') from None

    def _message_class(self, topic):
        """The rclpy message class of a topic; a clear error if its package is missing."""
        try:
            return self._backend.message_class(topic.ros_type)
        except WireError as error:
            package = topic.ros_type.split('/')[0].replace('_', '-')
            raise ValueError(f'{topic.name}: {error}; install ros-jazzy-{package} and '
                             f'source it') from None

    def _dropped(self, topic, error):
        self.decode_failures[topic.name] = self.decode_failures.get(topic.name, 0) + 1
        counts = ', '.join(f'{name} {count}' for name, count in
                           sorted(self.decode_failures.items()))
        # One call site with a fixed period: rclpy keys throttling (and the severity) by
        # call site and rejects changes between calls (rclpy/impl/rcutils_logger.py).
        self._node.get_logger().warning(
            f'dropped an undecodable message on {topic.name}: {error} '
            f'(dropped so far: {counts})', throttle_duration_sec=DECODE_WARNING_PERIOD_S)

    def timer(self, period_s, callback):
        """callback() every period_s seconds of the node's clock (ROS time)."""
        return self._node.create_timer(period_s, callback)

    def now(self):
        return self._node.get_clock().now().nanoseconds * 1e-9

    def subscriber_count(self, topic_name):
        """Subscriptions matched to our publisher of the topic; for another topic, those
        discovery knows of (rclpy's graph API)."""
        publisher = self._publishers.get(topic_name)
        if publisher is not None:
            return publisher.get_subscription_count()
        return self._node.count_subscribers(topic_name)

    def _start_tf(self):
        """(buffer, listener, TransformException) of tf2_ros, imported only now: tf2_ros
        is not among the Jazzy wheels, and only nodes that use TF need it."""
        try:
            from tf2_ros import TransformException
            from tf2_ros.buffer import Buffer
            from tf2_ros.transform_listener import TransformListener
        except ModuleNotFoundError:
            raise ParameterError(f'{self._where}: parameter {USE_TF!r}: {MISSING_TF2}') \
                from None
        buffer = Buffer()
        return buffer, TransformListener(buffer, self._node), TransformException

    def lookup_transform(self, target_frame, source_frame):
        """The latest transform source -> target from tf2, or None while there is none."""
        if self._tf is None:
            self._tf = self._start_tf()     # a caller's own extrinsic provider asked for TF
        buffer, _, transform_exception = self._tf
        try:
            transform = buffer.lookup_transform(target_frame, source_frame,
                                                rclpy.time.Time()).transform
        except transform_exception:
            return None
        from scipy.spatial.transform import Rotation     # TF users only: 0.5 s to import
        r, t = transform.rotation, transform.translation
        return (Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix(),
                np.array([t.x, t.y, t.z]))

    def log(self, level, message):
        # One line per severity: rclpy raises ValueError if one call site logs at two
        # severities ("Logger severity cannot be changed between calls").
        logger = self._node.get_logger()
        if level == 'debug':
            logger.debug(message)
        elif level == 'info':
            logger.info(message)
        elif level == 'warn':
            logger.warning(message)
        elif level == 'error':
            logger.error(message)
        else:
            raise ValueError(f"log level must be 'debug', 'info', 'warn' or 'error', "
                             f'got {level!r}')


def _one_line(error):
    """rcl's messages end in ', at /path/file.c:line' source locations: drop them."""
    return str(error).split(', at /')[0].strip().replace('\n', ' ')


#: What a node's start can raise for bad configuration: bad parameter values, profiles and
#: models (ValueError), files (OSError), topic or node names (rclpy's NameValidation).
START_ERRORS = (ValueError, OSError, NameValidationException)


def run_node(name, args=None):
    """Run the node class registered as `name` until shutdown; the process exit status.

    A configuration error (bad --ros-args or params file, a bad parameter value or topic
    name, an unknown robot profile, a missing model or message package) is logged as one
    fatal line and gives status 1. SIGINT / SIGTERM end it with status 0.
    """
    return run_nodes([name], args)


def run_nodes(names, args=None):
    """Run the node classes registered as `names` in this one process, each on its own
    rclpy Node, all on one single-threaded executor, until shutdown (the composed mode:
    a message between them goes through rmw in this process, with no other process to
    wake, so a frame costs no scheduling hop between processes). Errors and exit status
    as `run_node`; one node that cannot start stops them all."""
    node_types = [(name, node_class(name)) for name in names]
    label = '+'.join(names)
    try:
        rclpy.init(args=args)
    except RCLError as error:      # rcl has printed 'Failed to parse global arguments'
        print(f'[FATAL] [{label}]: cannot start: {_one_line(error)}', file=sys.stderr)
        return 1
    nodes = []
    try:
        executor = SingleThreadedExecutor()
        for name, node_type in node_types:
            node = Node(name)
            nodes.append(node)
            try:
                started = node_type(RosPort(node, node_type))
            except START_ERRORS as error:
                node.get_logger().fatal(f'cannot start: {_one_line(error)}')
                return 1
            executor.add_node(node)
            node.get_logger().info(f'{type(started).__name__} running')
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
