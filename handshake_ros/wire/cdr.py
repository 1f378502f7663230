"""Domain values <-> CDR bytes, the exact payload rclpy publishes and rosbag2 stores.

Both runtimes send every message through these (the ros runtime hands rclpy the bytes),
so what the in-process tests exercise is what crosses DDS on a ROS machine (rosbags'
Jazzy typestore, little-endian CDR). The messages of every frame, PoseArrays (the camera
frame, the skeleton), JointState, JointTrajectory and PointStamped, are written and read
without rosbags' message objects (wire/pose_array_cdr.py, wire/joint_cdr.py,
wire/point_stamped_cdr.py), to the same bytes.
"""
import struct

from rosbags.serde import SerdeError

from handshake_ros.wire.backend import RosbagsBackend
from handshake_ros.wire.converters import codec, decoding
from handshake_ros.wire.errors import WireError
from handshake_ros.wire.typestore import jazzy_typestore

_BACKEND = None


def backend():
    """The shared rosbags backend over the Jazzy typestore (it caches field layouts)."""
    global _BACKEND
    if _BACKEND is None:
        _BACKEND = RosbagsBackend(jazzy_typestore())
    return _BACKEND


def prepare(ros_type):
    """Generate the type's (de)serializers now: rosbags does it on first use, tens of ms
    per type (plus ~0.1 s for the store), long enough for a node's first camera frames to
    be overwritten in a keep-last queue."""
    typestore = jazzy_typestore()
    if ros_type not in typestore.types:
        raise WireError(f'unknown message type {ros_type!r} (not in the typestore)')
    typestore.get_msgdef(ros_type)


def serialize(message, ros_type):
    """CDR bytes of a rosbags message object."""
    try:
        return bytes(jazzy_typestore().serialize_cdr(message, ros_type))
    except (SerdeError, struct.error, TypeError, ValueError, AttributeError) as error:
        raise WireError(f'{ros_type}: cannot serialize: {error}') from error


def deserialize(data, ros_type):
    """The rosbags message object of CDR bytes; malformed bytes raise WireError."""
    typestore = jazzy_typestore()
    if ros_type not in typestore.types:
        raise WireError(f'unknown message type {ros_type!r} (not in the typestore)')
    try:
        return typestore.deserialize_cdr(data, ros_type)
    except (SerdeError, struct.error, TypeError, ValueError, IndexError, KeyError,
            UnicodeDecodeError, MemoryError, OverflowError) as error:
        raise WireError(f'{ros_type}: malformed CDR data ({len(data)} bytes): '
                        f'{error}') from error


def to_cdr(value, ros_type):
    """CDR bytes of a domain value as `ros_type` (see converters for the layouts)."""
    entry = codec(type(value), ros_type)
    if entry.write_cdr is not None:
        return entry.write_cdr(value)
    return serialize(entry.encode(value, backend()), ros_type)


def from_cdr(data, ros_type, domain_type=None):
    """The domain value of CDR bytes; `domain_type` as in converters.decode."""
    entry = decoding(ros_type, domain_type)
    if entry.read_cdr is not None:
        value = entry.read_cdr(data)
        if value is not None:
            return value
    return entry.decode(deserialize(data, ros_type))
