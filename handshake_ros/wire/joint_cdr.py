"""sensor_msgs/JointState and trajectory_msgs/JointTrajectory CDR bytes written and read
with struct, without rosbags' message objects.

The arm command (six JointTrajectoryPoints) and /joint_states cross the wire every control
frame. Through rosbags' objects, one object per point, duration and sequence, they cost
~75 and ~25 us a message each way: the largest part of the conditioner's and of every
bridge's CDR. Both are names and float64 sequences, so here they take a few struct calls
(the points of a command, all alike, one).
As in pose_array_cdr, only little-endian CDR is read: `read_*` return None for anything
else and wire/cdr.py hands it to rosbags. The tests hold both paths to rosbags' bytes and
values, for every alignment the names and frame id can leave.
"""
import functools
import struct

from handshake_ros.nodes.topics import JOINT_STATE, JOINT_TRAJECTORY
from handshake_ros.wire.errors import WireError
from handshake_ros.wire.pose_array_cdr import CDR_LE

_UINT32 = struct.Struct('<I')
_TIME = struct.Struct('<iI')        # builtin_interfaces Time and Duration: sec, nanosec


class _Writer:
    """CDR after the encapsulation: each primitive aligned to its size from there."""

    def __init__(self):
        self.data = bytearray(CDR_LE)

    def align(self, size):
        self.data += bytes(-(len(self.data) - len(CDR_LE)) % size)

    def time(self, sec, nanosec):
        self.align(4)
        self.data += _TIME.pack(sec, nanosec)

    def count(self, count):
        self.align(4)
        self.data += _UINT32.pack(count)

    def string(self, text):
        encoded = text.encode('utf-8') + b'\0'
        self.count(len(encoded))
        self.data += encoded

    def strings(self, texts):
        self.count(len(texts))
        for text in texts:
            self.string(text)

    def float64s(self, values):
        """A float64 sequence from a 1-D float64 array."""
        self.count(len(values))
        if len(values):
            self.align(8)
            self.data += values.astype('<f8', copy=False).tobytes()


def _field(what):
    """A field's name from `what`: a name, or (sequence, index, member) for points[k].x,
    formatted only when it is reported."""
    if isinstance(what, str):
        return what
    sequence, index, member = what
    return f'{sequence}[{index}].{member}'


class _Reader:
    """Reads what _Writer writes; WireError names the type and the field that does not fit."""

    def __init__(self, data, ros_type):
        self.data, self.ros_type, self.offset = data, ros_type, len(CDR_LE)
        self._floats = {}

    def fail(self, what):
        raise WireError(f'{self.ros_type}: malformed CDR data ({len(self.data)} bytes): {what}')

    def _take(self, size, what):
        start = self.offset
        self.offset = start + size
        if self.offset > len(self.data):
            self.fail(f'{_field(what)} runs past the end')
        return start

    def align(self, size):
        self.offset += -(self.offset - len(CDR_LE)) % size

    def time(self, what):
        self.align(4)
        return _TIME.unpack_from(self.data, self._take(_TIME.size, what))

    def count(self, what):
        self.align(4)
        return _UINT32.unpack_from(self.data, self._take(_UINT32.size, what))[0]

    def string(self, what):
        length = self.count(what)
        start = self._take(length, what)
        if length == 0 or self.data[start + length - 1] != 0:
            self.fail(f'{_field(what)}: a string without its closing NUL')
        try:
            return bytes(self.data[start:start + length - 1]).decode('utf-8')
        except UnicodeDecodeError as error:
            self.fail(f'{_field(what)}: {error}')

    def strings(self, what):
        """A string sequence; `string` inlined (names come with every message)."""
        data, size, texts = self.data, len(self.data), []
        # Each string takes at least 5 bytes, so a corrupted count fails within the data.
        for k in range(self.count(what)):
            offset = self.offset + (-(self.offset - len(CDR_LE)) % 4)
            end = offset + _UINT32.size
            if end > size:
                self.fail(f'{what}[{k}] runs past the end')
            start = end
            end = start + _UINT32.unpack_from(data, offset)[0]
            if not start < end <= size or data[end - 1] != 0:
                self.fail(f'{what}[{k}]: a string without its closing NUL, or past the end')
            try:
                texts.append(bytes(data[start:end - 1]).decode('utf-8'))
            except UnicodeDecodeError as error:
                self.fail(f'{what}[{k}]: {error}')
            self.offset = end
        return texts

    def float64s(self, what):
        """A float64 sequence as a tuple of floats."""
        count = self.count(what)
        if not count:
            return ()
        self.align(8)
        start = self._take(8 * count, what)
        unpack = self._floats.get(count)
        if unpack is None:
            unpack = self._floats[count] = struct.Struct(f'<{count}d').unpack_from
        return unpack(self.data, start)

    def skip_float64s(self, what):
        count = self.count(what)
        if count:
            self.align(8)
            self._take(8 * count, what)

    def end(self):
        # Up to 3 bytes of padding after the message, as rosbags reads them.
        if not self.offset <= len(self.data) <= self.offset + 3:
            self.fail(f'{len(self.data) - self.offset} bytes after the message')


def _reader(data, ros_type):
    """A _Reader, or None for bytes that are not little-endian CDR (rosbags reads those)."""
    if len(data) < len(CDR_LE) or bytes(data[:2]) != CDR_LE[:2]:
        return None
    return _Reader(data, ros_type)


def write_joint_state(sec, nanosec, frame_id, names, positions, velocities):
    """CDR bytes of a JointState (effort empty) from checked fields (float64 arrays)."""
    writer = _Writer()
    writer.time(sec, nanosec)
    writer.string(frame_id)
    writer.strings(names)
    writer.float64s(positions)
    writer.float64s(velocities)
    writer.count(0)
    return bytes(writer.data)


def read_joint_state(data):
    """(sec, nanosec, frame_id, names, positions, velocities) of JointState bytes (tuples of
    floats; effort is read past), or None if they are not little-endian CDR."""
    reader = _reader(data, JOINT_STATE)
    if reader is None:
        return None
    sec, nanosec = reader.time('header.stamp')
    frame_id = reader.string('header.frame_id')
    names = reader.strings('name')
    positions = reader.float64s('position')
    velocities = reader.float64s('velocity')
    reader.skip_float64s('effort')
    reader.end()
    return sec, nanosec, frame_id, names, positions, velocities


@functools.lru_cache(maxsize=64)
def _points_layout(shifted, points, joints):
    """The Struct of `points` JointTrajectoryPoints of `joints` positions each and empty
    velocities, accelerations and effort, for points starting 4-aligned and, if `shifted`,
    not 8-aligned (counted after the encapsulation). A point: its positions count, padding
    to 8 before the first float64 (none after a shifted start), the floats, three zero
    counts, time_from_start (sec, nanosec). A point without positions takes 24 bytes and
    keeps the start's alignment; one with them ends shifted."""
    parts = []
    for _ in range(points):
        if joints:
            parts.append(f'I{"" if shifted else "4x"}{joints}dIIIiI')
            shifted = True
        else:
            parts.append('IIIIiI')
    return struct.Struct('<' + ''.join(parts))


def write_joint_trajectory(sec, nanosec, frame_id, names, durations, positions):
    """CDR bytes of a JointTrajectory from checked fields: `durations` (sec, nanosec) per
    point, `positions` (points, joints) float64; velocities, accelerations, effort empty."""
    writer = _Writer()
    writer.time(sec, nanosec)
    writer.string(frame_id)
    writer.strings(names)
    points, joints = positions.shape
    writer.count(points)
    data = writer.data
    layout = _points_layout((len(data) - len(CDR_LE)) % 8 != 0, points, joints)
    values = []
    for row, duration in zip(positions.tolist(), durations):
        values.append(joints)
        values += row
        values += (0, 0, 0)
        values += duration
    data += layout.pack(*values)
    return bytes(data)


def read_joint_trajectory(data):
    """(sec, nanosec, frame_id, names, rows, durations) of JointTrajectory bytes, a row of
    positions (a tuple of floats) and a (sec, nanosec) per point, or None if the bytes are
    not little-endian CDR. The points' velocities, accelerations and effort are read past."""
    reader = _reader(data, JOINT_TRAJECTORY)
    if reader is None:
        return None
    sec, nanosec = reader.time('header.stamp')
    frame_id = reader.string('header.frame_id')
    names = reader.strings('joint_names')
    points = reader.count('points')
    fields = _uniform_points(reader, points)
    if fields is None:
        fields = _points_one_by_one(reader, points)
    reader.end()
    return (sec, nanosec, frame_id, names) + fields


def _uniform_points(reader, points):
    """(rows, durations) of points laid out as write_joint_trajectory writes them (one
    positions count for all, no velocities, accelerations or effort) in one unpack, or
    None (and the reader unmoved) for any other layout."""
    if not points:
        return [], []
    start = reader.offset
    if start + _UINT32.size > len(reader.data):
        return None
    joints = _UINT32.unpack_from(reader.data, start)[0]
    if joints > len(reader.data):
        return None
    layout = _points_layout((start - len(CDR_LE)) % 8 != 0, points, joints)
    if start + layout.size > len(reader.data):
        return None
    values = layout.unpack_from(reader.data, start)
    width = joints + 6      # count, floats, three counts, sec, nanosec
    if values[::width].count(joints) != points or any(
            values[joints + 1 + k::width].count(0) != points for k in range(3)):
        return None
    reader.offset = start + layout.size
    rows = [values[first + 1:first + 1 + joints] for first in range(0, len(values), width)]
    durations = [values[first - 2:first] for first in range(width, len(values) + 1, width)]
    return rows, durations


def _points_one_by_one(reader, points):
    rows, durations = [], []
    # Each point takes at least 24 bytes, so a corrupted count fails within the data.
    for k in range(points):
        rows.append(reader.float64s(('points', k, 'positions')))
        reader.skip_float64s(('points', k, 'velocities'))
        reader.skip_float64s(('points', k, 'accelerations'))
        reader.skip_float64s(('points', k, 'effort'))
        durations.append(reader.time(('points', k, 'time_from_start')))
    return rows, durations
