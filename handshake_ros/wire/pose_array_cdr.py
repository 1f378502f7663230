"""geometry_msgs/PoseArray's CDR bytes read and written as one numpy array.

A camera frame (25 poses a body) and the skeleton (15) are the graph's largest messages,
and rosbags reads and writes them as a Python object per pose, point and quaternion:
~85 us to take a two-body camera frame in, ~50 us to send the skeleton. The layout is
fixed (header, a count, then 7 float64 a pose), so here the poses are one array, in a
few us. Only little-endian CDR, as rclpy and rosbag2 write it, is read here: `read`
returns None for anything else and wire/cdr.py hands it to rosbags. The tests hold both
paths to the same bytes and values.
"""
import struct

import numpy as np

from handshake_ros.nodes.topics import POSE_ARRAY as _TYPE
from handshake_ros.wire.errors import WireError

#: Encapsulation: CDR, little-endian, no options (what rclpy and rosbags write).
CDR_LE = b'\x00\x01\x00\x00'
_HEAD = struct.Struct('<iII')       # stamp.sec, stamp.nanosec, frame_id length (NUL incl.)
_COUNT = struct.Struct('<I')
_POSE_FLOATS = 7                    # position x y z, orientation x y z w
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def _padding(offset, alignment):
    """Bytes to the next multiple of `alignment`, counted after the encapsulation."""
    return -(offset - len(CDR_LE)) % alignment


def write(sec, nanosec, frame_id, positions):
    """CDR bytes of a PoseArray: `positions` (n, 3), identity orientations."""
    name = frame_id.encode('utf-8') + b'\0'
    head = CDR_LE + _HEAD.pack(sec, nanosec, len(name)) + name
    head += b'\0' * _padding(len(head), 4)
    count = len(positions)
    head += _COUNT.pack(count)
    if not count:
        return head
    head += b'\0' * _padding(len(head), 8)
    poses = np.empty((count, _POSE_FLOATS), dtype='<f8')
    poses[:, :3] = positions
    poses[:, 3:] = _IDENTITY
    return head + poses.tobytes()


def read(data):
    """(sec, nanosec, frame_id, positions (n, 3) float64) of PoseArray CDR bytes; None if
    they are not little-endian CDR. Malformed bytes raise WireError."""
    size = len(data)
    if size < len(CDR_LE) or bytes(data[:2]) != CDR_LE[:2]:
        return None
    if size < len(CDR_LE) + _HEAD.size:
        raise WireError(f'{_TYPE}: malformed CDR data ({size} bytes): truncated header')
    sec, nanosec, length = _HEAD.unpack_from(data, len(CDR_LE))
    start = len(CDR_LE) + _HEAD.size
    end = start + length
    if length == 0 or end > size:
        raise WireError(f'{_TYPE}: malformed CDR data ({size} bytes): frame_id of '
                        f'{length} bytes')
    try:
        frame_id = bytes(data[start:end - 1]).decode('utf-8')
    except UnicodeDecodeError as error:
        raise WireError(f'{_TYPE}: malformed CDR data ({size} bytes): frame_id: '
                        f'{error}') from None
    offset = end + _padding(end, 4)
    if offset + _COUNT.size > size:
        raise WireError(f'{_TYPE}: malformed CDR data ({size} bytes): no pose count')
    (count,) = _COUNT.unpack_from(data, offset)
    offset += _COUNT.size
    if count:
        offset += _padding(offset, 8)
    end = offset + count * _POSE_FLOATS * 8
    if not end <= size <= end + 3:      # up to 3 bytes of padding after, as rosbags allows
        raise WireError(f'{_TYPE}: malformed CDR data ({size} bytes): {count} poses '
                        f'take {end - len(CDR_LE)} bytes after the encapsulation')
    poses = np.frombuffer(data, dtype='<f8', count=count * _POSE_FLOATS, offset=offset)
    return sec, nanosec, frame_id, poses.reshape(count, _POSE_FLOATS)[:, :3].astype(float)
