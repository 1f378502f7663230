"""The small port every node is written against; the runtimes implement it.

A node class has `NAME`, `PARAMETERS` (a tuple of ParameterSpec, the one source of
truth for names, defaults, descriptions and ranges) and `__init__(self, port)`. It
talks to the world only through the port:

    port.parameter(name)                     -> the checked value
    port.publisher(topic)                    -> publish(value) for a Topic
    port.subscribe(topic, callback)          callback(value) with a domain value
    port.timer(period_s, callback)           callback() every period
    port.now()                               -> seconds on the graph's clock
    port.subscriber_count(topic_name)        -> subscribers matched (ROS: discovered)
    port.log(level, message)                 level: 'debug' 'info' 'warn' 'error'
    port.lookup_transform(target, source)    -> (R (3, 3), t (3,)) with p_target =
                                                R p_source + t, or None if unknown

`ros` (rclpy) and `inprocess` (simulated clock) carry the same node classes.
"""
from dataclasses import dataclass
import math

QOS_SENSOR = 'sensor'       # best effort, depth 5 (rclpy qos_profile_sensor_data)
QOS_RELIABLE = 'reliable'   # reliable, depth 10
#: A stream others look at: offered reliable, depth 5 (RViz's and robot_state_publisher's
#: default subscriptions are reliable and match no best-effort writer), heard best
#: effort (a node never waits for a lost sample).
QOS_STREAM = 'stream'
QOS_KINDS = (QOS_SENSOR, QOS_RELIABLE, QOS_STREAM)


class ParameterError(ValueError):
    """A parameter value that does not fit its declaration; names node and parameter."""


@dataclass(frozen=True)
class Topic:
    """A topic: its name, the domain type it carries and its ROS 2 message type."""

    name: str
    domain_type: type
    ros_type: str             # e.g. 'geometry_msgs/msg/PoseArray'
    qos: str = QOS_RELIABLE

    def __post_init__(self):
        if self.qos not in QOS_KINDS:
            raise ValueError(f'topic {self.name}: qos must be one of {QOS_KINDS}')


@dataclass(frozen=True)
class ParameterSpec:
    """A declared parameter. `default` fixes the type: bool, int, float, str or a list
    of floats; numbers may have a closed range, strings a set of choices. `dynamic`: the
    node reads it again while running, so a run-time change applies; the others are
    read once at start and declared read-only."""

    name: str
    default: object
    description: str
    minimum: float = None
    maximum: float = None
    choices: tuple = None
    dynamic: bool = False

    @property
    def kind(self):
        for kind in (bool, int, float, str):
            if type(self.default) is kind:
                return kind
        if isinstance(self.default, (list, tuple)):
            return list
        raise TypeError(f'parameter {self.name}: unsupported default {self.default!r}')

    def check(self, value, where):
        """The value converted to this parameter's type; ParameterError if it does not fit."""
        kind = self.kind
        problem = f'{where}: parameter {self.name!r}'
        if kind is bool:
            if not isinstance(value, bool):
                raise ParameterError(f'{problem} must be true or false, got {value!r}')
            return value
        if kind is list:
            if not isinstance(value, (list, tuple)) or isinstance(value, str):
                raise ParameterError(f'{problem} must be a list of numbers, got {value!r}')
            try:
                numbers = [float(v) for v in value if not isinstance(v, bool)]
            except (TypeError, ValueError):
                numbers = []
            if len(numbers) != len(value) or not all(map(math.isfinite, numbers)):
                raise ParameterError(f'{problem} must be a list of finite numbers, '
                                     f'got {value!r}')
            if isinstance(self.default, (list, tuple)) and self.default and \
                    len(numbers) != len(self.default):
                raise ParameterError(f'{problem} must have {len(self.default)} numbers, '
                                     f'got {len(numbers)}')
            return numbers
        if kind is str:
            if not isinstance(value, str):
                raise ParameterError(f'{problem} must be a string, got {value!r}')
            if self.choices is not None and value not in self.choices:
                raise ParameterError(f'{problem} must be one of {", ".join(self.choices)}, '
                                     f'got {value!r}')
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{problem} must be a number, got {value!r}')
        if kind is int:
            if not isinstance(value, int):
                raise ParameterError(f'{problem} must be an integer, got {value!r}')
        elif isinstance(value, int):
            # rclpy refuses an integer for a double parameter; so does this runtime, so
            # that one YAML file means the same on both.
            raise ParameterError(f'{problem} must be a float (write {value}.0), got {value!r}')
        else:
            value = float(value)
        if not math.isfinite(value):
            raise ParameterError(f'{problem} must be finite, got {value!r}')
        if (self.minimum is not None and value < self.minimum) or \
                (self.maximum is not None and value > self.maximum):
            raise ParameterError(f'{problem} must be within [{self.minimum}, {self.maximum}], '
                                 f'got {value!r}')
        return value


def checked_parameters(node_class, overrides, where):
    """Defaults of `node_class.PARAMETERS` updated by `overrides`, each checked."""
    specs = {spec.name: spec for spec in node_class.PARAMETERS}
    unknown = sorted(set(overrides) - set(specs))
    if unknown:
        raise ParameterError(f'{where}: unknown parameter(s) {", ".join(unknown)} for node '
                             f'{node_class.NAME}; known: {", ".join(sorted(specs))}')
    values = {}
    for name, spec in specs.items():
        values[name] = spec.check(overrides.get(name, spec.default), where)
    return values
