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
from handshake_ros.wire.cdr_fields import CDR_LE, cdr_reader, CdrWriter, UINT32


def write_joint_state(sec, nanosec, frame_id, names, positions, velocities):
    """CDR bytes of a JointState (effort empty) from checked fields (float64 arrays)."""
    writer = CdrWriter(sec, nanosec, frame_id)
    writer.strings(names)
    writer.float64s(positions)
    writer.float64s(velocities)
    writer.count(0)
    return bytes(writer.data)


def read_joint_state(data):
    """(sec, nanosec, frame_id, names, positions, velocities) of JointState bytes (tuples of
    floats; effort is read past), or None if they are not little-endian CDR."""
    header = cdr_reader(data, JOINT_STATE)
    if header is None:
        return None
    sec, nanosec, frame_id, reader = header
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
    writer = CdrWriter(sec, nanosec, frame_id)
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
    header = cdr_reader(data, JOINT_TRAJECTORY)
    if header is None:
        return None
    sec, nanosec, frame_id, reader = header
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
    if start + UINT32.size > len(reader.data):
        return None
    joints = UINT32.unpack_from(reader.data, start)[0]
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
