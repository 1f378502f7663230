"""geometry_msgs/PointStamped CDR bytes written and read with struct, without rosbags'
message objects.

hand_predictor sends its prediction and target every frame and promp_conditioner takes
the prediction in; through rosbags' objects (header, stamp, point) each costs about as
much as a whole skeleton's PoseArray here. A header and three float64: one struct call
each way. As in pose_array_cdr, only little-endian CDR is read: `read_point_stamped`
returns None for anything else and wire/cdr.py hands it to rosbags. The tests hold both
paths to rosbags' bytes and values, for every alignment the frame id can leave.
"""
import struct

from handshake_ros.nodes.topics import POINT_STAMPED
from handshake_ros.wire.cdr_fields import padding, read_header, write_header
from handshake_ros.wire.errors import WireError

_POINT = struct.Struct('<3d')


def write_point_stamped(sec, nanosec, frame_id, point):
    """CDR bytes of a PointStamped from checked fields (`point`: three floats)."""
    head = write_header(sec, nanosec, frame_id)
    return head + bytes(padding(len(head), 8)) + _POINT.pack(*point)


def read_point_stamped(data):
    """(sec, nanosec, frame_id, (x, y, z)) of PointStamped bytes, or None if they are not
    little-endian CDR; WireError for bytes that do not fit."""
    header = read_header(data, POINT_STAMPED)
    if header is None:
        return None
    sec, nanosec, frame_id, end = header
    start, size = end + padding(end, 8), len(data)
    if start + _POINT.size > size:
        raise WireError(f'{POINT_STAMPED}: malformed CDR data ({size} bytes): point runs '
                        f'past the end')
    if size > start + _POINT.size + 3:   # up to 3 bytes of padding after, as rosbags allows
        raise WireError(f'{POINT_STAMPED}: malformed CDR data ({size} bytes): '
                        f'{size - start - _POINT.size} bytes after the message')
    return sec, nanosec, frame_id, _POINT.unpack_from(data, start)
