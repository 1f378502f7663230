"""geometry_msgs/PoseArray's CDR bytes read and written as one numpy array.

A camera frame (25 poses a body) and the skeleton (15) are the graph's largest messages,
and rosbags reads and writes them as a Python object per pose, point and quaternion:
~85 us to take a two-body camera frame in, ~50 us to send the skeleton. The layout is
fixed (header, a count, then 7 float64 a pose), so here the poses are one array, in a
few us. Only little-endian CDR, as rclpy and rosbag2 write it, is read here: `read`
returns None for anything else and wire/cdr.py hands it to rosbags. The tests hold both
paths to the same bytes and values.
"""
import numpy as np

from handshake_ros.nodes.topics import POSE_ARRAY as _TYPE
from handshake_ros.wire.cdr_fields import CDR_LE, padding, read_header, UINT32 as _COUNT, \
    write_header
from handshake_ros.wire.errors import WireError

_POSE_FLOATS = 7                    # position x y z, orientation x y z w
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def write(sec, nanosec, frame_id, positions):
    """CDR bytes of a PoseArray: `positions` (n, 3), identity orientations."""
    head = write_header(sec, nanosec, frame_id)
    head += b'\0' * padding(len(head), 4)
    count = len(positions)
    head += _COUNT.pack(count)
    if not count:
        return head
    head += b'\0' * padding(len(head), 8)
    poses = np.empty((count, _POSE_FLOATS), dtype='<f8')
    poses[:, :3] = positions
    poses[:, 3:] = _IDENTITY
    return head + poses.tobytes()


def read(data):
    """(sec, nanosec, frame_id, positions (n, 3) float64) of PoseArray CDR bytes; None if
    they are not little-endian CDR. Malformed bytes raise WireError."""
    header = read_header(data, _TYPE)
    if header is None:
        return None
    sec, nanosec, frame_id, end = header
    size = len(data)
    offset = end + padding(end, 4)
    if offset + _COUNT.size > size:
        raise WireError(f'{_TYPE}: malformed CDR data ({size} bytes): no pose count')
    (count,) = _COUNT.unpack_from(data, offset)
    offset += _COUNT.size
    if count:
        offset += padding(offset, 8)
    end = offset + count * _POSE_FLOATS * 8
    if not end <= size <= end + 3:      # up to 3 bytes of padding after, as rosbags allows
        raise WireError(f'{_TYPE}: malformed CDR data ({size} bytes): {count} poses '
                        f'take {end - len(CDR_LE)} bytes after the encapsulation')
    poses = np.frombuffer(data, dtype='<f8', count=count * _POSE_FLOATS, offset=offset)
    return sec, nanosec, frame_id, poses.reshape(count, _POSE_FLOATS)[:, :3].astype(float)
