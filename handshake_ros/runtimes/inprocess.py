"""The in-process runtime: the graph's node classes in one process on a simulated clock.

Deterministic: events (timer firings and message deliveries) run in order of time and
then of creation, so a run repeats exactly. Every published value is encoded to the
CDR bytes rclpy would send (through the rosbags Jazzy typestore) and decoded again for
each subscriber, so the wire layer is exercised on every message. The clock jumps from
event to event: a replay runs as fast as the nodes compute.
"""
from collections import defaultdict
from dataclasses import dataclass
import heapq
import itertools
import logging
import time

import numpy as np

from handshake_ros.nodes.registry import node_class
from handshake_ros.runtimes.parameters_file import (load_parameters_file, parameters_for,
                                                    WILDCARD)
from handshake_ros.runtimes.port import checked_parameters
from handshake_ros.wire.cdr import from_cdr, to_cdr
from handshake_ros.wire.errors import WireError

LOG_LEVELS = {'debug': logging.DEBUG, 'info': logging.INFO, 'warn': logging.WARNING,
              'error': logging.ERROR}
_logger = logging.getLogger('handshake_ros.inprocess')


@dataclass(frozen=True)
class LogRecord:
    time: float
    node: str
    level: str
    message: str


class _Subscription:
    def __init__(self, node, topic, callback):
        self.node, self.topic, self.callback = node, topic, callback


class InProcessPort:
    """The port of one node in an InProcessGraph."""

    def __init__(self, graph, name, values):
        self._graph = graph
        self.name = name
        self._values = values

    def parameter(self, name):
        try:
            return self._values[name]
        except KeyError:
            raise KeyError(f'node {self.name} has no declared parameter {name!r}') from None

    def publisher(self, topic):
        graph = self._graph
        graph.declare_topic(topic)

        def publish(value):
            graph.publish(topic, value, self.name)
        return publish

    def subscribe(self, topic, callback):
        self._graph.subscribe(self.name, topic, callback)

    def timer(self, period_s, callback):
        self._graph.add_timer(self.name, period_s, callback)

    def now(self):
        return self._graph.now

    def subscriber_count(self, topic_name):
        """Subscriptions of the topic, and a recorder (a tap hears every topic, as
        `ros2 bag record` subscribes to them)."""
        graph = self._graph
        return len(graph._subscriptions.get(topic_name, ())) + len(graph._taps_of(topic_name))

    def log(self, level, message):
        self._graph.log(self.name, level, message)

    def lookup_transform(self, target_frame, source_frame):
        return self._graph.transforms.get((target_frame, source_frame))


class InProcessGraph:
    """Nodes, topics and a simulated clock.

    `parameters`: a parameters file path or a loaded {node: {name: value}} mapping;
    `add_node(..., overrides)` wins over the file, as a launch file's overrides do.
    `wire=False` skips the CDR round trip (the values are frozen, so sharing is safe);
    it exists to measure what the encoding costs. `timings=True` keeps (graph time, node,
    wall seconds) of every event handled, decoding included, in `self.timings`.
    """

    def __init__(self, parameters=None, start_time=0.0, wire=True, timings=False):
        if parameters is None or isinstance(parameters, dict):
            self._file_parameters = dict(parameters or {})
        else:
            self._file_parameters = load_parameters_file(parameters)
        self.now = float(start_time)
        self.wire = wire
        self.nodes = {}
        self.logs = []
        self.published = defaultdict(int)
        self.topics = {}
        self._subscriptions = defaultdict(list)
        self._queue = []
        self._sequence = itertools.count()
        self._taps = []           # (callback, topic names or None for all)
        self.timings = [] if timings else None
        #: Static transforms (what a TF tree would hold): (target, source) -> (R, t).
        self.transforms = {}

    # --- building -----------------------------------------------------------------
    def add_node(self, name, overrides=None, node_name=None):
        """Create node `name` (a registry name) with file parameters and `overrides`."""
        cls = node_class(name)
        node_name = node_name or cls.NAME
        if node_name in self.nodes:
            raise ValueError(f'a node named {node_name} is already in the graph')
        declared = {spec.name for spec in cls.PARAMETERS}
        values = {k: v for k, v in self._file_parameters.get(WILDCARD, {}).items()
                  if k in declared}
        values.update(parameters_for(node_name, {k: v for k, v in
                                                 self._file_parameters.items()
                                                 if k != WILDCARD}))
        values.update(overrides or {})
        port = InProcessPort(self, node_name, checked_parameters(
            cls, values, f'node {node_name}'))
        instance = cls(port)
        self.nodes[node_name] = instance
        return instance

    def declare_topic(self, topic):
        known = self.topics.setdefault(topic.name, topic)
        if known.ros_type != topic.ros_type:
            raise ValueError(f'topic {topic.name} carries {known.ros_type}, not '
                             f'{topic.ros_type}')

    def subscribe(self, node, topic, callback):
        self.declare_topic(topic)
        self._subscriptions[topic.name].append(_Subscription(node, topic, callback))

    def set_transform(self, target_frame, source_frame, rotation, translation):
        """A static transform, p_target = rotation @ p_source + translation."""
        self.transforms[(target_frame, source_frame)] = (
            np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float))

    def add_tap(self, callback, topic_names=None):
        """callback(topic, stamp_time, value) for every publication (e.g. a bag recorder),
        or for those on `topic_names` only (a probe that should not count as a listener
        of the others)."""
        self._taps.append((callback, None if topic_names is None else frozenset(topic_names)))

    def _taps_of(self, topic_name):
        return [callback for callback, names in self._taps
                if names is None or topic_name in names]

    def add_timer(self, node, period_s, callback):
        if not period_s > 0:
            raise ValueError(f'node {node}: timer period must be > 0, got {period_s}')
        self._push(self.now + period_s, ('timer', node, float(period_s), callback))

    # --- running ------------------------------------------------------------------
    def publish(self, topic, value, node):
        if not isinstance(value, topic.domain_type):
            raise TypeError(f'node {node} published {type(value).__name__} on {topic.name}, '
                            f'which carries {topic.domain_type.__name__}')
        self.published[topic.name] += 1
        subscriptions = self._subscriptions.get(topic.name)
        taps = self._taps_of(topic.name) if self._taps else ()
        if not subscriptions and not taps:
            return      # nobody hears it (as DDS sends to matched readers only): no encoding
        data = to_cdr(value, topic.ros_type) if self.wire else None
        for tap in taps:
            tap(topic, self.now, value)
        for subscription in subscriptions or ():
            self._push(self.now, ('message', subscription, data, value))

    def publish_raw(self, topic, data):
        """Deliver CDR bytes as another process would send them (malformed ones too)."""
        self.declare_topic(topic)
        self.published[topic.name] += 1
        for subscription in self._subscriptions[topic.name]:
            self._push(self.now, ('message', subscription, bytes(data), None))

    def log(self, node, level, message):
        record = LogRecord(self.now, node, level, str(message))
        self.logs.append(record)
        _logger.log(LOG_LEVELS.get(level, logging.INFO), '[%.3f] [%s] %s', self.now, node,
                    message)

    def _push(self, time, event):
        heapq.heappush(self._queue, (time, next(self._sequence), event))

    def _run(self, event):
        if self.timings is None:
            self._handle(event)
            return
        start = time.perf_counter()
        self._handle(event)
        node = event[1] if event[0] == 'timer' else event[1].node
        self.timings.append((self.now, node, time.perf_counter() - start))

    def _handle(self, event):
        if event[0] == 'timer':
            _, node, period, callback = event
            self._push(self.now + period, event)
            callback()
            return
        _, subscription, data, value = event
        if data is not None:
            try:
                value = from_cdr(data, subscription.topic.ros_type,
                                 subscription.topic.domain_type)
            except WireError as error:
                self.log(subscription.node, 'warn',
                         f'dropped a message on {subscription.topic.name}: {error}')
                return
        subscription.callback(value)

    def run_until(self, time):
        """Run every event up to and including `time`; the clock ends at `time`."""
        while self._queue and self._queue[0][0] <= time:
            self.now, _, event = heapq.heappop(self._queue)
            self._run(event)
        self.now = max(self.now, float(time))

    def run_for(self, duration):
        self.run_until(self.now + duration)

    def run_while(self, condition, limit_s):
        """Run until `condition()` is false or `limit_s` of graph time have passed."""
        end = self.now + limit_s
        while self._queue and condition() and self._queue[0][0] <= end:
            self.now, _, event = heapq.heappop(self._queue)
            self._run(event)
        return not condition()

    def close(self):
        """Release what nodes hold (a fake robot's physics server); safe to call twice."""
        for node in self.nodes.values():
            close = getattr(node, 'close', None)
            if close is not None:
                close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
