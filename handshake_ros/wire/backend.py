"""Message backends: the converters build messages through one of these, never directly.

The same converter code then yields rosbags dataclasses (what both runtimes turn into CDR
bytes: the ros runtime hands rclpy bytes) or real rclpy messages (for a tool or test that
talks to the graph through rclpy's own classes). A backend offers:

    message_class(ros_type)       the class, e.g. for 'geometry_msgs/msg/PoseArray'
    make(ros_type, **fields)      an instance; fields left out take the ROS default
    array(values, dtype)          a primitive sequence in the form the backend's setters take
    rows(matrix, dtype)           one such sequence per row of a 2-D array
    empty(dtype)                  an empty one
    time(seconds) / duration(seconds)   builtin_interfaces Time / Duration from float seconds
    durations(seconds)            Durations of a sequence of them

Converters pass every field they mean as a keyword. rosbags dataclasses require all fields,
so RosbagsBackend fills the rest with the ROS defaults (zero, empty, Quaternion.w = 1) from
the typestore's definitions; rclpy constructors fill them themselves.
"""
import array
import importlib
import math

import numpy as np

from handshake_ros.wire.errors import WireError

_NANO = 1_000_000_000
_INT32 = (-2**31, 2**31 - 1)

#: numpy dtypes of ROS primitive types (rosbags holds primitive sequences as numpy arrays).
_NUMPY_DTYPES = {
    'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8,
    'int8': np.int8, 'uint8': np.uint8, 'int16': np.int16, 'uint16': np.uint16,
    'int32': np.int32, 'uint32': np.uint32, 'int64': np.int64, 'uint64': np.uint64,
    'float32': np.float32, 'float64': np.float64,
}

#: Field defaults other than zero/empty in the .msg files (rosbags' definitions drop them).
_NONZERO_DEFAULTS = {('geometry_msgs/msg/Quaternion', 'w'): 1.0}

#: array.array type codes rclpy's generated setters accept for sequences (rosidl_generator_py).
_ARRAY_TYPECODES = {
    'float32': 'f', 'float64': 'd', 'int8': 'b', 'uint8': 'B', 'int16': 'h', 'uint16': 'H',
    'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q',
}


def split_seconds(seconds, field='stamp'):
    """(sec, nanosec) of float seconds, nanosec in [0, 1e9), as builtin_interfaces wants.

    Split before scaling: seconds * 1e9 would lose nanoseconds for wall-clock stamps
    (1.7e9 s * 1e9 exceeds float64's 2**53 exact integers); the fractional part is exact.
    """
    try:
        seconds = float(seconds)
    except (TypeError, ValueError):
        raise WireError(f'{field}: expected seconds as a number, got {seconds!r}') from None
    if not math.isfinite(seconds):
        raise WireError(f'{field}: must be finite, got {seconds!r}')
    sec = math.floor(seconds)
    nanosec = round((seconds - sec) * _NANO)
    if nanosec >= _NANO:
        sec, nanosec = sec + 1, nanosec - _NANO
    if not _INT32[0] <= sec <= _INT32[1]:
        raise WireError(f'{field}: {seconds!r} s does not fit builtin_interfaces int32 sec')
    return int(sec), int(nanosec)


def to_nanoseconds(seconds, field='stamp'):
    """Integer nanoseconds of float seconds, with the same rounding as split_seconds."""
    sec, nanosec = split_seconds(seconds, field)
    return sec * _NANO + nanosec


def join_seconds(sec, nanosec):
    """Float seconds of a builtin_interfaces Time or Duration's fields."""
    return int(sec) + int(nanosec) * 1e-9


def _matrix(matrix, dtype):
    """A fresh 2-D array of `matrix` in the ROS type's dtype."""
    data = np.array(matrix, dtype=_NUMPY_DTYPES[dtype])
    if data.ndim != 2:
        raise WireError(f'expected a 2-D array of rows, got shape {data.shape}')
    return data


def _split_type(ros_type):
    """(package, 'msg', Name) of 'package/msg/Name'; WireError for anything else."""
    parts = str(ros_type).split('/')
    if len(parts) != 3 or parts[1] != 'msg' or not all(part.isidentifier() for part in parts):
        raise WireError(f'message type {ros_type!r}: expected package/msg/Name')
    return tuple(parts)


class _Backend:
    """What both backends share: Time and Duration (every field given, so their classes
    are called directly: `make` would look up defaults, on a path run per message)."""

    def time(self, seconds, field='stamp'):
        sec, nanosec = split_seconds(seconds, field)
        return self.message_class('builtin_interfaces/msg/Time')(sec=sec, nanosec=nanosec)

    def duration(self, seconds, field='duration'):
        sec, nanosec = split_seconds(seconds, field)
        return self.message_class('builtin_interfaces/msg/Duration')(sec=sec, nanosec=nanosec)

    def durations(self, seconds, field='durations'):
        """Durations of a sequence of float seconds; errors name `field`[k]."""
        duration = self.message_class('builtin_interfaces/msg/Duration')
        return [duration(sec=sec, nanosec=nanosec) for sec, nanosec in
                (split_seconds(value, f'{field}[{k}]') for k, value in enumerate(seconds))]

    def header(self, stamp, frame_id):
        return self.make('std_msgs/msg/Header', stamp=self.time(stamp), frame_id=str(frame_id))


class RosbagsBackend(_Backend):
    """Builds rosbags message dataclasses from a typestore (see wire.typestore)."""

    def __init__(self, typestore):
        self.typestore = typestore
        self._fields = {}

    def message_class(self, ros_type):
        try:
            return self.typestore.types[ros_type]
        except KeyError:
            raise WireError(f'unknown message type {ros_type!r} (not in the typestore)') from None

    def array(self, values, dtype):
        """A fresh 1-D numpy array; rosbags' CDR serializer wants these for sequences."""
        return np.array(values, dtype=_NUMPY_DTYPES[dtype]).reshape(-1)

    def rows(self, matrix, dtype):
        """The rows of a 2-D array as sequences, one fresh array's rows (one conversion
        for a trajectory's points rather than one per point)."""
        return list(_matrix(matrix, dtype))

    def empty(self, dtype):
        return np.empty(0, dtype=_NUMPY_DTYPES[dtype])

    def make(self, ros_type, **fields):
        cls = self.message_class(ros_type)
        defaults = self._field_defaults(ros_type)
        if fields.keys() == defaults.keys():      # every field given: nothing to fill in
            return cls(**fields)
        unknown = sorted(set(fields) - set(defaults))
        if unknown:
            raise WireError(f'{ros_type} has no field(s) {", ".join(unknown)}')
        values = {name: fields[name] if name in fields else default()
                  for name, default in defaults.items()}
        return cls(**values)

    def _field_defaults(self, ros_type):
        """Per field, a callable making the ROS default (fresh, as values are mutable)."""
        defaults = self._fields.get(ros_type)
        if defaults is None:
            try:
                _, fields = self.typestore.fielddefs[ros_type]
            except KeyError:
                raise WireError(f'unknown message type {ros_type!r} '
                                f'(not in the typestore)') from None
            defaults = {name: self._default_of(desc) for name, desc in fields}
            for (owner, name), value in _NONZERO_DEFAULTS.items():
                if owner == ros_type:
                    defaults[name] = lambda value=value: value
            self._fields[ros_type] = defaults
        return defaults

    def _default_of(self, desc):
        # desc is a rosbags field descriptor: (Nodetype, payload); Nodetype values are
        # BASE=1, NAME=2, ARRAY=3, SEQUENCE=4 (rosbags.interfaces.Nodetype).
        kind, payload = desc
        if kind == 1:
            return _primitive_default(payload[0])
        if kind == 2:
            return lambda: self.make(payload)
        sub, length = payload
        if sub[0] == 1 and sub[1][0] in _NUMPY_DTYPES:
            dtype = _NUMPY_DTYPES[sub[1][0]]
            size = length if kind == 3 else 0
            return lambda: np.zeros(size, dtype=dtype)
        element = self._default_of(sub)
        if kind == 3:
            return lambda: [element() for _ in range(length)]
        return list


def _primitive_default(name):
    if name in ('string', 'bounded_string'):
        return str
    if name == 'bool':
        return bool
    if name in ('float32', 'float64'):
        return float
    return int


class RclpyBackend(_Backend):
    """Builds real rclpy messages; imports ROS only when first used, so importing is safe.

    Fields are set the way rosidl_generator_py's setters accept them: primitive sequences
    as array.array with the field's type code ('d' float64, 'f' float32); lists of numpy
    float32 scalars would fail the setters' isinstance(v, float) check. Scalars go in as
    Python int/float/str, which is what the converters pass.
    """

    def __init__(self):
        self._classes = {}

    def message_class(self, ros_type):
        """The generated class of 'pkg/msg/Name', imported from the package's `msg` module.

        What rosidl_runtime_py.utilities.get_message does, without that package (it is not
        among the Jazzy wheels on PyPI).
        """
        cls = self._classes.get(ros_type)
        if cls is None:
            package, kind, name = _split_type(ros_type)
            try:
                module = importlib.import_module(f'{package}.{kind}')
            except ModuleNotFoundError as error:
                raise WireError(f'message type {ros_type!r} is not installed: '
                                f'no Python module {error.name!r}') from None
            cls = getattr(module, name, None)
            if not isinstance(cls, type):
                raise WireError(f'message type {ros_type!r} is not installed: '
                                f'{package}.{kind} has no class {name!r}')
            self._classes[ros_type] = cls
        return cls

    def array(self, values, dtype):
        if dtype not in _ARRAY_TYPECODES:
            raise WireError(f'no array.array type code for ROS type {dtype!r}')
        data = np.ascontiguousarray(np.asarray(values, dtype=_NUMPY_DTYPES[dtype]).reshape(-1))
        return array.array(_ARRAY_TYPECODES[dtype], data.tobytes())

    def rows(self, matrix, dtype):
        """The rows of a 2-D array as array.array, for a trajectory's points."""
        if dtype not in _ARRAY_TYPECODES:
            raise WireError(f'no array.array type code for ROS type {dtype!r}')
        code = _ARRAY_TYPECODES[dtype]
        return [array.array(code, row.tobytes()) for row in _matrix(matrix, dtype)]

    def empty(self, dtype):
        if dtype not in _ARRAY_TYPECODES:
            raise WireError(f'no array.array type code for ROS type {dtype!r}')
        return array.array(_ARRAY_TYPECODES[dtype])

    def make(self, ros_type, **fields):
        return self.message_class(ros_type)(**fields)
