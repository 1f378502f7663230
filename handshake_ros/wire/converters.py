"""Domain values <-> ROS 2 messages, one table keyed by (domain type, ROS type).

`encode(value, ros_type, backend)` builds the message through a backend (rosbags here,
rclpy on a ROS machine); `decode(message, ros_type, domain_type=None)` reads either kind,
as both expose the same attribute names. Decoding checks what a remote publisher could get
wrong (lengths, finiteness, joint indices) and raises WireError naming the field, so a node
can drop the frame and log why. Encoding checks the domain value the same way, so a bad
value fails where it is made rather than at the receiver.

Layouts (DESIGN.md section 10):
- Skeleton <-> PoseArray: exactly 15 poses in UPPER_BODY_JOINTS order, identity orientation.
- Skeleton -> MarkerArray: visualisation only (a SPHERE_LIST of joints, a LINE_LIST of bones).
- CameraBodies <-> PoseArray: bodies concatenated, 25 poses each (kinect_v2) or 15
  (upper_body); a count divisible by both is kinect_v2. Body ids do not travel: decoded ids
  are 0..B-1. NaN marks a joint the tracker did not report; infinities are rejected.
- CameraBodies <-> MarkerArray: the Azure Kinect ROS driver's body_tracking_data, one SPHERE
  per joint, id = body_id * 100 + joint (32 K4ABT joints), metres, depth_camera_link.
- HandPoint <-> PointStamped, JointStates <-> JointState, ArmTrajectory <-> JointTrajectory,
  JointAngles <-> naoqi_bridge_msgs/JointAnglesWithSpeed.
"""
from dataclasses import dataclass
import math
from typing import Callable, Optional

import numpy as np

from handshake_ros.core.kinect_joints import UPPER, UPPER_BODY_JOINTS
from handshake_ros.core.messages import (ArmTrajectory, CameraBodies, HandPoint, JointAngles,
                                         JointStates, LAYOUTS, Skeleton)
from handshake_ros.nodes.topics import (JOINT_ANGLES_WITH_SPEED, JOINT_STATE, JOINT_TRAJECTORY,
                                        MARKER_ARRAY, POINT_STAMPED, POSE_ARRAY)
from handshake_ros.wire import joint_cdr, point_stamped_cdr, pose_array_cdr
from handshake_ros.wire.backend import join_seconds, split_seconds
from handshake_ros.wire.errors import WireError

JOINT_TRAJECTORY_POINT = 'trajectory_msgs/msg/JointTrajectoryPoint'

NUM_UPPER = len(UPPER_BODY_JOINTS)
NUM_KINECT = LAYOUTS['kinect_v2']
NUM_K4ABT = LAYOUTS['k4abt']

# visualization_msgs/Marker constants (same values in every ROS 2 distribution).
SPHERE, LINE_LIST, SPHERE_LIST = 2, 5, 7
ADD, DELETE, DELETEALL = 0, 2, 3

#: What the Azure Kinect ROS driver puts in each joint marker (k4a_ros_device.cpp,
#: getBodyMarker): frame, lifetime 0.25 s, 5 cm spheres, a colour per body id modulo 8.
K4ABT_FRAME_ID = 'depth_camera_link'
K4ABT_LIFETIME_S = 0.25
K4ABT_SCALE = 0.05
K4ABT_ID_STRIDE = 100
K4ABT_PALETTE = ((1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0),
                 (1.0, 1.0, 0.0, 1.0), (1.0, 0.0, 1.0, 1.0), (0.0, 1.0, 1.0, 1.0),
                 (0.0, 0.0, 0.0, 1.0), (1.0, 1.0, 1.0, 1.0))
_MAX_BODY_ID = (2**31 - 1 - (NUM_K4ABT - 1)) // K4ABT_ID_STRIDE   # marker id is an int32

SKELETON_NS = 'handshake_skeleton'
SKELETON_LIFETIME_S = 0.25
SKELETON_JOINT_SCALE = 0.05
SKELETON_BONE_WIDTH = 0.02
#: Bones of the 15-joint upper body (Kinect v2 joint tree restricted to UPPER_BODY_JOINTS).
SKELETON_BONES = tuple((UPPER[a], UPPER[b]) for a, b in (
    ('SpineBase', 'SpineMid'), ('SpineMid', 'SpineShoulder'), ('SpineShoulder', 'Neck'),
    ('Neck', 'Head'), ('SpineShoulder', 'ShoulderLeft'), ('ShoulderLeft', 'ElbowLeft'),
    ('ElbowLeft', 'WristLeft'), ('WristLeft', 'HandLeft'), ('SpineShoulder', 'ShoulderRight'),
    ('ShoulderRight', 'ElbowRight'), ('ElbowRight', 'WristRight'), ('WristRight', 'HandRight'),
    ('SpineBase', 'HipLeft'), ('SpineBase', 'HipRight')))
_JOINT_COLOUR = (0.2, 0.6, 1.0, 1.0)
_HAND_COLOUR = (1.0, 0.3, 0.1, 1.0)     # the partner's right hand, the one the robot meets
_BONE_COLOUR = (0.8, 0.8, 0.8, 1.0)


@dataclass(frozen=True)
class Codec:
    """How one domain type travels as one ROS type; decode is None for display-only pairs."""

    domain_type: type
    ros_type: str
    encode: Callable
    decode: Optional[Callable]
    #: value -> CDR bytes and CDR bytes -> value (None for bytes it leaves to rosbags:
    #: not little-endian), for the types sent every frame, written without rosbags'
    #: message objects (wire/pose_array_cdr.py, wire/joint_cdr.py,
    #: wire/point_stamped_cdr.py); wire/cdr.py uses
    #: them where given, else `encode` / `decode` and rosbags.
    write_cdr: Optional[Callable] = None
    read_cdr: Optional[Callable] = None


# ---------------------------------------------------------------- checks and small parts

def _array(values, shape, field, allow_nan=False):
    """values as a float64 array of `shape` (None = any length); WireError names the field."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise WireError(f'{field}: expected numbers, got {values!r}') from None
    if array.ndim != len(shape) or any(want is not None and want != got
                                       for want, got in zip(shape, array.shape)):
        shown = tuple('n' if want is None else want for want in shape)
        raise WireError(f'{field}: expected shape {shown}, got {array.shape}')
    if np.logical_and.reduce(np.isfinite(array), axis=None):
        return array     # the usual case, in two calls
    bad = np.isinf(array) if allow_nan else ~np.isfinite(array)
    if bad.any():
        where = np.argwhere(bad)[0]
        index = ''.join(f'[{i}]' for i in where)
        what = 'infinite' if allow_nan else 'not finite'
        raise WireError(f'{field}{index}: {what} ({array[tuple(where)]})')
    return array


def _names(names, count, field, count_field):
    if isinstance(names, str):
        raise WireError(f'{field}: expected a sequence of names, got the string {names!r}')
    names = tuple(names)
    if not all(isinstance(name, str) for name in names):
        raise WireError(f'{field}: every name must be a string, got {names!r}')
    if count is not None and len(names) != count:
        raise WireError(f'{field}: {len(names)} names but {count} {count_field}')
    if len(set(names)) != len(names):
        duplicates = sorted({name for name in names if names.count(name) > 1})
        raise WireError(f'{field}: duplicate names {", ".join(duplicates)}')
    return names


def _frame_id(frame_id, field):
    if not isinstance(frame_id, str):
        raise WireError(f'{field}: frame_id must be a string, got {frame_id!r}')
    return frame_id


def _stamp(header):
    return join_seconds(header.stamp.sec, header.stamp.nanosec)


def _header(backend, value, frame_id=None):
    name = type(value).__name__
    frame = _frame_id(value.frame_id if frame_id is None else frame_id, f'{name}.frame_id')
    return backend.make('std_msgs/msg/Header', stamp=backend.time(value.stamp, f'{name}.stamp'),
                        frame_id=frame)


def _point(backend, xyz):
    return backend.make('geometry_msgs/msg/Point',
                        x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def _pose(backend, xyz):
    return _poses(backend, (xyz,))[0]


def _points(backend, rows):
    """Points of (n, 3) rows. Every field is given, so the message class is called
    directly (`make` would look up defaults per message: ~100 messages per skeleton)."""
    point = backend.message_class('geometry_msgs/msg/Point')
    return [point(x=x, y=y, z=z) for x, y, z in np.asarray(rows, dtype=float).tolist()]


def _poses(backend, rows):
    """Poses at (n, 3) rows, identity orientation (spelled out so both backends agree; the
    zero quaternion is invalid in RViz/tf)."""
    pose = backend.message_class('geometry_msgs/msg/Pose')
    quaternion = backend.message_class('geometry_msgs/msg/Quaternion')
    return [pose(position=position, orientation=quaternion(x=0.0, y=0.0, z=0.0, w=1.0))
            for position in _points(backend, rows)]


def _pose_array(backend, sec, nanosec, frame_id, rows):
    time = backend.message_class('builtin_interfaces/msg/Time')(sec=sec, nanosec=nanosec)
    return backend.make(POSE_ARRAY, header=backend.make('std_msgs/msg/Header', stamp=time,
                                                        frame_id=frame_id),
                        poses=_poses(backend, rows))


def _colour(backend, rgba):
    return _colours(backend, (rgba,))[0]


def _colours(backend, rows):
    colour = backend.message_class('std_msgs/msg/ColorRGBA')
    return [colour(r=float(r), g=float(g), b=float(b), a=float(a)) for r, g, b, a in rows]


def _pose_positions(poses):
    """(n, 3) float64 of the poses' positions."""
    return np.array([(p.position.x, p.position.y, p.position.z) for p in poses],
                    dtype=np.float64).reshape(-1, 3)


def _sequence(values):
    """A decoded primitive sequence (numpy array, array.array or list) as float64."""
    return np.asarray(values, dtype=np.float64).reshape(-1)


# ---------------------------------------------------------------- Skeleton

def _skeleton_joints(value):
    return _array(value.joints, (NUM_UPPER, 3), 'Skeleton.joints')


def skeleton_pose_fields(value):
    """(sec, nanosec, frame_id, (15, 3) joints) of a Skeleton, checked, for a PoseArray."""
    return (*split_seconds(value.stamp, 'Skeleton.stamp'),
            _frame_id(value.frame_id, 'Skeleton.frame_id'), _skeleton_joints(value))


def encode_skeleton_poses(value, backend):
    return _pose_array(backend, *skeleton_pose_fields(value))


def skeleton_from_poses(stamp, frame_id, positions):
    """The Skeleton of a PoseArray's stamp, frame and (n, 3) pose positions."""
    if len(positions) != NUM_UPPER:
        raise WireError(f'poses: expected {NUM_UPPER} poses, got {len(positions)}')
    joints = _array(positions, (NUM_UPPER, 3), 'poses')
    return Skeleton(stamp=stamp, frame_id=frame_id, joints=joints)


def write_skeleton_poses(value):
    return pose_array_cdr.write(*skeleton_pose_fields(value))


def _stamped(fields, build):
    """build(stamp, *rest) of a struct reader's (sec, nanosec, *rest), or None where the
    reader left the bytes to rosbags."""
    if fields is None:
        return None
    sec, nanosec, *rest = fields
    return build(join_seconds(sec, nanosec), *rest)


def read_skeleton_poses(data):
    return _stamped(pose_array_cdr.read(data), skeleton_from_poses)


def decode_skeleton_poses(message):
    if len(message.poses) != NUM_UPPER:     # before reading a pose
        raise WireError(f'poses: expected {NUM_UPPER} poses, got {len(message.poses)}')
    return skeleton_from_poses(_stamp(message.header), message.header.frame_id,
                               _pose_positions(message.poses))


def encode_skeleton_markers(value, backend):
    """Joints as one SPHERE_LIST (right hand highlighted) and bones as one LINE_LIST."""
    joints = _skeleton_joints(value)

    def marker(marker_id, marker_type, scale, rgba, points, colours):
        return backend.make(
            'visualization_msgs/msg/Marker', header=_header(backend, value), ns=SKELETON_NS,
            id=marker_id, type=marker_type, action=ADD, pose=_pose(backend, (0.0, 0.0, 0.0)),
            scale=backend.make('geometry_msgs/msg/Vector3', x=scale[0], y=scale[1],
                               z=scale[2]),
            color=_colour(backend, rgba), lifetime=backend.duration(SKELETON_LIFETIME_S),
            frame_locked=False, points=_points(backend, np.reshape(points, (-1, 3))),
            colors=_colours(backend, colours))

    colours = [_HAND_COLOUR if i == UPPER['HandRight'] else _JOINT_COLOUR
               for i in range(NUM_UPPER)]
    spheres = marker(0, SPHERE_LIST, (SKELETON_JOINT_SCALE,) * 3, _JOINT_COLOUR, joints,
                     colours)
    bones = marker(1, LINE_LIST, (SKELETON_BONE_WIDTH, 0.0, 0.0), _BONE_COLOUR,
                   [joints[i] for bone in SKELETON_BONES for i in bone], ())
    return backend.make(MARKER_ARRAY, markers=[spheres, bones])


# ---------------------------------------------------------------- CameraBodies

def _camera_joints(value, layouts):
    if value.layout not in layouts:
        raise WireError(f'CameraBodies.layout: {value.layout!r} cannot travel as this type; '
                        f'expected one of {", ".join(layouts)}')
    count = LAYOUTS[value.layout]
    joints = np.asarray(value.joints, dtype=np.float64)
    if joints.size == 0 and len(value.body_ids) == 0:
        joints = joints.reshape(0, count, 3)
    joints = _array(joints, (None, count, 3), 'CameraBodies.joints', allow_nan=True)
    if len(value.body_ids) != len(joints):
        raise WireError(f'CameraBodies.body_ids: {len(value.body_ids)} ids for '
                        f'{len(joints)} bodies')
    return joints


def camera_pose_fields(value):
    """(sec, nanosec, frame_id, (B * joints, 3) positions) of CameraBodies, checked, for a
    PoseArray."""
    joints = _camera_joints(value, ('kinect_v2', 'upper_body'))
    bodies = len(joints)
    if value.layout == 'upper_body' and bodies and (bodies * NUM_UPPER) % NUM_KINECT == 0:
        raise WireError(f'CameraBodies.joints: {bodies} upper_body bodies make '
                        f'{bodies * NUM_UPPER} poses, which a receiver reads as '
                        f'{bodies * NUM_UPPER // NUM_KINECT} kinect_v2 bodies; send a '
                        f'multiple-of-5 count of upper bodies as kinect_v2 or MarkerArray')
    return (*split_seconds(value.stamp, 'CameraBodies.stamp'),
            _frame_id(value.frame_id, 'CameraBodies.frame_id'), joints.reshape(-1, 3))


def encode_camera_poses(value, backend):
    return _pose_array(backend, *camera_pose_fields(value))


def camera_bodies_from_poses(stamp, frame_id, positions):
    """The CameraBodies of a PoseArray's stamp, frame and (n, 3) pose positions."""
    count = len(positions)
    if count % NUM_KINECT == 0:
        layout = 'kinect_v2'
    elif count % NUM_UPPER == 0:
        layout = 'upper_body'
    else:
        raise WireError(f'poses: expected a multiple of {NUM_KINECT} (kinect_v2) or '
                        f'{NUM_UPPER} (upper_body) poses, got {count}')
    per_body = LAYOUTS[layout]
    positions = _array(positions, (count, 3), 'poses', allow_nan=True)
    bodies = count // per_body
    return CameraBodies(stamp=stamp, frame_id=frame_id, layout=layout,
                        body_ids=tuple(range(bodies)),
                        joints=positions.reshape(bodies, per_body, 3))


def write_camera_poses(value):
    return pose_array_cdr.write(*camera_pose_fields(value))


def read_camera_poses(data):
    return _stamped(pose_array_cdr.read(data), camera_bodies_from_poses)


def decode_camera_poses(message):
    return camera_bodies_from_poses(_stamp(message.header), message.header.frame_id,
                                    _pose_positions(message.poses))


def _body_id(body_id, index):
    if isinstance(body_id, (bool, np.bool_)) or not isinstance(body_id, (int, np.integer)):
        raise WireError(f'CameraBodies.body_ids[{index}]: expected an int, got {body_id!r}')
    if not 0 <= body_id <= _MAX_BODY_ID:
        raise WireError(f'CameraBodies.body_ids[{index}]: {body_id} does not fit a marker id '
                        f'(0..{_MAX_BODY_ID})')
    return int(body_id)


def encode_camera_markers(value, backend):
    """What the Azure Kinect driver publishes: a SPHERE per tracked joint; NaN joints left out.

    The driver also fills each joint's orientation; CameraBodies has none, so it is identity.
    """
    joints = _camera_joints(value, ('k4abt',))
    ids = [_body_id(body_id, b) for b, body_id in enumerate(value.body_ids)]
    if len(set(ids)) != len(ids):
        raise WireError(f'CameraBodies.body_ids: duplicate ids in {ids}')
    _header(backend, value)     # checks stamp and frame once, before building anything
    markers = []
    for body_id, body in zip(ids, joints):
        rgba = K4ABT_PALETTE[body_id % len(K4ABT_PALETTE)]
        for joint, xyz in enumerate(body):
            if np.isnan(xyz).any():
                continue
            # Fresh sub-messages per marker: shared ones would alias when a caller edits one.
            markers.append(backend.make(
                'visualization_msgs/msg/Marker', header=_header(backend, value),
                id=body_id * K4ABT_ID_STRIDE + joint, type=SPHERE, action=ADD,
                pose=_pose(backend, xyz),
                scale=backend.make('geometry_msgs/msg/Vector3', x=K4ABT_SCALE, y=K4ABT_SCALE,
                                   z=K4ABT_SCALE),
                color=_colour(backend, rgba), lifetime=backend.duration(K4ABT_LIFETIME_S)))
    return backend.make(MARKER_ARRAY, markers=markers)


def decode_camera_markers(message):
    """Group the driver's joint markers by body (sorted by id); absent joints become NaN.

    DELETE/DELETEALL markers carry no joint and are skipped. An array without joint
    markers means nobody is tracked; it carries no header, so stamp is 0.0 and frame_id ''.
    """
    bodies = {}
    header = None
    for i, marker in enumerate(message.markers):
        if marker.action in (DELETE, DELETEALL):
            continue
        marker_id = int(marker.id)
        if marker_id < 0:
            raise WireError(f'markers[{i}].id: {marker_id} is negative; K4ABT ids are '
                            f'body_id * {K4ABT_ID_STRIDE} + joint')
        body_id, joint = divmod(marker_id, K4ABT_ID_STRIDE)
        if joint >= NUM_K4ABT:
            raise WireError(f'markers[{i}].id: {marker_id} gives joint index {joint}; K4ABT '
                            f'has {NUM_K4ABT} joints (id = body_id * {K4ABT_ID_STRIDE} + '
                            f'joint)')
        if header is None:
            header = marker.header
        elif marker.header.frame_id != header.frame_id:
            raise WireError(f'markers[{i}].header.frame_id: {marker.header.frame_id!r} differs '
                            f'from {header.frame_id!r} of the first marker')
        body = bodies.setdefault(body_id, np.full((NUM_K4ABT, 3), np.nan))
        if not np.isnan(body[joint]).all():
            raise WireError(f'markers[{i}].id: duplicate marker id {marker_id}')
        position = marker.pose.position
        body[joint] = _array((position.x, position.y, position.z), (3,),
                             f'markers[{i}].pose.position', allow_nan=True)
    ids = tuple(sorted(bodies))
    joints = (np.stack([bodies[body_id] for body_id in ids]) if ids
              else np.zeros((0, NUM_K4ABT, 3)))
    return CameraBodies(stamp=_stamp(header) if header is not None else 0.0,
                        frame_id=header.frame_id if header is not None else '',
                        layout='k4abt', body_ids=ids, joints=joints)


# ---------------------------------------------------------------- HandPoint

def encode_hand_point(value, backend):
    point = _array(value.point, (3,), 'HandPoint.point')
    return backend.make(POINT_STAMPED, header=_header(backend, value),
                        point=_point(backend, point))


def hand_point_from_fields(stamp, frame_id, xyz):
    """The HandPoint of a PointStamped's stamp, frame and point (x, y, z)."""
    return HandPoint(stamp=stamp, frame_id=frame_id, point=_array(xyz, (3,), 'point'))


def decode_hand_point(message):
    point = message.point
    return hand_point_from_fields(_stamp(message.header), message.header.frame_id,
                                  (point.x, point.y, point.z))


def write_hand_point(value):
    point = _array(value.point, (3,), 'HandPoint.point')
    return point_stamped_cdr.write_point_stamped(
        *split_seconds(value.stamp, 'HandPoint.stamp'),
        _frame_id(value.frame_id, 'HandPoint.frame_id'), point.tolist())


def read_hand_point(data):
    return _stamped(point_stamped_cdr.read_point_stamped(data), hand_point_from_fields)


# ---------------------------------------------------------------- JointStates

def joint_states_fields(value):
    """(sec, nanosec, frame_id, names, positions, velocities) of JointStates, checked."""
    positions = _array(value.positions, (None,), 'JointStates.positions')
    names = _names(value.names, len(positions), 'JointStates.names', 'positions')
    velocities = _array(value.velocities, (None,), 'JointStates.velocities')
    if len(velocities) not in (0, len(positions)):
        raise WireError(f'JointStates.velocities: expected 0 or {len(positions)} values, '
                        f'got {len(velocities)}')
    return (*split_seconds(value.stamp, 'JointStates.stamp'), '', names, positions,
            velocities)


def encode_joint_states(value, backend):
    _, _, frame_id, names, positions, velocities = joint_states_fields(value)
    return backend.make(JOINT_STATE, header=_header(backend, value, frame_id), name=list(names),
                        position=backend.array(positions, 'float64'),
                        velocity=backend.array(velocities, 'float64'),
                        effort=backend.array((), 'float64'))


def joint_states_from_fields(stamp, names, positions, velocities):
    """JointStates of a JointState's stamp, names, positions and velocities (sequences)."""
    positions = _array(positions, (None,), 'position')
    names = _names(names, len(positions), 'name', 'positions')
    velocities = _array(velocities, (None,), 'velocity', allow_nan=True)
    if len(velocities) not in (0, len(positions)):
        raise WireError(f'velocity: expected 0 or {len(positions)} values (one per name), '
                        f'got {len(velocities)}')
    if np.isnan(velocities).any():
        # ros2_control's joint_state_broadcaster fills interfaces a position-only
        # controller lacks with NaN: the velocities are unknown, the positions still good.
        velocities = np.zeros(0)
    return JointStates(stamp=stamp, names=names, positions=positions, velocities=velocities)


def decode_joint_states(message):
    return joint_states_from_fields(_stamp(message.header), message.name, message.position,
                                    message.velocity)


def write_joint_states(value):
    return joint_cdr.write_joint_state(*joint_states_fields(value))


def read_joint_states(data):
    fields = joint_cdr.read_joint_state(data)
    if fields is None:
        return None
    sec, nanosec, _, names, positions, velocities = fields
    return joint_states_from_fields(join_seconds(sec, nanosec), names, positions, velocities)


# ---------------------------------------------------------------- ArmTrajectory

#: The longest time from the start builtin_interfaces/Duration holds (int32 sec).
_MAX_DURATION_S = 2.0 ** 31 - 1.0


def _check_times(times, field):
    """Times >= 0 and strictly increasing (in floats: a command holds a few points). A
    first point at 0 is where the trajectory starts (MoveIt's start with the current
    state; promp_conditioner's with the posture it planned for the stamp)."""
    values = times.tolist()
    if values and not values[0] >= 0.0:
        raise WireError(f'{field}[0]: times must be >= 0 s after the stamp, got {values[0]}')
    for k in range(1, len(values)):
        if not values[k] > values[k - 1]:
            raise WireError(f'{field}[{k}]: times must increase strictly, got '
                            f'{values[k - 1]} then {values[k]}')


def arm_trajectory_fields(value):
    """(sec, nanosec, frame_id, names, durations, positions) of an ArmTrajectory, checked;
    durations are (sec, nanosec) per point."""
    times = _array(value.times, (None,), 'ArmTrajectory.times')
    _check_times(times, 'ArmTrajectory.times')
    names = _names(value.names, None, 'ArmTrajectory.names', '')
    positions = _array(value.positions, (len(times), len(names)), 'ArmTrajectory.positions')
    return (*split_seconds(value.stamp, 'ArmTrajectory.stamp'), '', names,
            _durations(times), positions)


def _durations(times):
    """(sec, nanosec) of checked times (finite, >= 0, increasing), as split_seconds splits
    them, in one pass (a command's every point)."""
    if times.size and not times[-1] <= _MAX_DURATION_S:
        raise WireError(f'ArmTrajectory.times[{times.size - 1}]: {times[-1]} s does not fit '
                        f'builtin_interfaces int32 sec')
    durations = []
    for time in times.tolist():
        sec = math.floor(time)
        nanosec = round((time - sec) * 1e9)
        durations.append((sec, nanosec) if nanosec < 1_000_000_000 else (sec + 1, 0))
    return durations


def encode_arm_trajectory(value, backend):
    _, _, frame_id, names, durations, positions = arm_trajectory_fields(value)
    # Every field given: the classes called directly (a command per control frame).
    point, empty = backend.message_class(JOINT_TRAJECTORY_POINT), backend.empty
    duration = backend.message_class('builtin_interfaces/msg/Duration')
    points = [point(positions=row, velocities=empty('float64'),
                    accelerations=empty('float64'), effort=empty('float64'),
                    time_from_start=duration(sec=point_sec, nanosec=point_nanosec))
              for row, (point_sec, point_nanosec) in zip(backend.rows(positions, 'float64'),
                                                         durations)]
    return backend.make(JOINT_TRAJECTORY, header=_header(backend, value, frame_id),
                        joint_names=list(names), points=points)


def arm_trajectory_from_rows(stamp, names, rows, times):
    """The ArmTrajectory of a JointTrajectory's stamp, joint names, points' positions (a
    sequence per point) and times from the start (seconds)."""
    names = _names(names, None, 'joint_names', '')
    # All rows at once; any defect (a ragged, short or non-finite row) is then found and
    # named point by point.
    try:
        positions = np.array(rows, dtype=np.float64)
    except (TypeError, ValueError):
        positions = None
    if positions is None or positions.shape != (len(rows), len(names)) \
            or not np.logical_and.reduce(np.isfinite(positions), axis=None):
        positions = np.empty((len(rows), len(names)))
        for k, row in enumerate(rows):
            field = f'points[{k}]'
            row = _sequence(row)
            if len(row) != len(names):
                raise WireError(f'{field}.positions: expected {len(names)} values (one per '
                                f'joint name), got {len(row)}')
            positions[k] = _array(row, (len(names),), f'{field}.positions')
    times = np.array(times, dtype=np.float64).reshape(-1)
    _check_times(times, 'points.time_from_start')
    return ArmTrajectory(stamp=stamp, names=names, times=times, positions=positions)


def decode_arm_trajectory(message):
    points = message.points
    return arm_trajectory_from_rows(
        _stamp(message.header), message.joint_names, [point.positions for point in points],
        [join_seconds(point.time_from_start.sec, point.time_from_start.nanosec)
         for point in points])


def write_arm_trajectory(value):
    return joint_cdr.write_joint_trajectory(*arm_trajectory_fields(value))


def read_arm_trajectory(data):
    fields = joint_cdr.read_joint_trajectory(data)
    if fields is None:
        return None
    sec, nanosec, _, names, rows, durations = fields
    return arm_trajectory_from_rows(join_seconds(sec, nanosec), names, rows,
                                    [join_seconds(*duration) for duration in durations])


# ---------------------------------------------------------------- JointAngles (naoqi)

_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _speed(speed, field):
    try:
        speed = float(speed)
    except (TypeError, ValueError):
        raise WireError(f'{field}: expected a number, got {speed!r}') from None
    if not (math.isfinite(speed) and 0.0 <= speed <= 1.0):
        raise WireError(f'{field}: must be a fraction in [0, 1], got {speed}')
    return speed


def encode_joint_angles(value, backend):
    angles = _array(value.angles, (None,), 'JointAngles.angles')
    if (np.abs(angles) > _FLOAT32_MAX).any():
        raise WireError('JointAngles.angles: values exceed float32 range')
    names = _names(value.names, len(angles), 'JointAngles.names', 'angles')
    return backend.make(JOINT_ANGLES_WITH_SPEED, header=_header(backend, value, frame_id=''),
                        joint_names=list(names), joint_angles=backend.array(angles, 'float32'),
                        speed=_speed(value.speed, 'JointAngles.speed'),
                        relative=int(bool(value.relative)))


def decode_joint_angles(message):
    angles = _array(message.joint_angles, (None,), 'joint_angles')
    names = _names(message.joint_names, len(angles), 'joint_names', 'joint_angles')
    if message.relative not in (0, 1):
        raise WireError(f'relative: expected 0 (absolute) or 1 (relative), '
                        f'got {message.relative}')
    return JointAngles(stamp=_stamp(message.header), names=names, angles=angles,
                       speed=_speed(message.speed, 'speed'), relative=bool(message.relative))


# ---------------------------------------------------------------- the table

CODECS = {(codec.domain_type, codec.ros_type): codec for codec in (
    Codec(Skeleton, POSE_ARRAY, encode_skeleton_poses, decode_skeleton_poses,
          write_skeleton_poses, read_skeleton_poses),
    Codec(Skeleton, MARKER_ARRAY, encode_skeleton_markers, None),
    Codec(CameraBodies, POSE_ARRAY, encode_camera_poses, decode_camera_poses,
          write_camera_poses, read_camera_poses),
    Codec(CameraBodies, MARKER_ARRAY, encode_camera_markers, decode_camera_markers),
    Codec(HandPoint, POINT_STAMPED, encode_hand_point, decode_hand_point,
          write_hand_point, read_hand_point),
    Codec(JointStates, JOINT_STATE, encode_joint_states, decode_joint_states,
          write_joint_states, read_joint_states),
    Codec(ArmTrajectory, JOINT_TRAJECTORY, encode_arm_trajectory, decode_arm_trajectory,
          write_arm_trajectory, read_arm_trajectory),
    Codec(JointAngles, JOINT_ANGLES_WITH_SPEED, encode_joint_angles, decode_joint_angles),
)}

#: The domain type a ROS type decodes to when the caller does not say (e.g. an unknown
#: topic in a bag): camera bodies is the general reading of a PoseArray.
DEFAULT_DOMAIN = {
    POSE_ARRAY: CameraBodies,
    MARKER_ARRAY: CameraBodies,
    POINT_STAMPED: HandPoint,
    JOINT_STATE: JointStates,
    JOINT_TRAJECTORY: ArmTrajectory,
    JOINT_ANGLES_WITH_SPEED: JointAngles,
}


def codec(domain_type, ros_type):
    """The table entry for a pair; WireError listing what the domain type can travel as."""
    entry = CODECS.get((domain_type, ros_type))
    if entry is None:
        known = sorted(r for d, r in CODECS if d is domain_type)
        name = getattr(domain_type, '__name__', repr(domain_type))
        raise WireError(f'{name} does not travel as {ros_type}; '
                        f'supported: {", ".join(known) or "none"}')
    return entry


def can_decode(domain_type, ros_type):
    entry = CODECS.get((domain_type, ros_type))
    return entry is not None and entry.decode is not None


def encode(value, ros_type, backend):
    """The `ros_type` message for a domain value, built by `backend`."""
    return codec(type(value), ros_type).encode(value, backend)


def decode(message, ros_type, domain_type=None):
    """The domain value of a message (rosbags or rclpy); WireError names a bad field.

    `domain_type` picks the reading when a ROS type carries several (a PoseArray is a
    Skeleton on /handshake/skeleton, CameraBodies from a tracker); None means
    DEFAULT_DOMAIN[ros_type].
    """
    return decoding(ros_type, domain_type).decode(message)


def decoding(ros_type, domain_type=None):
    """The table entry that decodes `ros_type` (as `domain_type`; see `decode`)."""
    if domain_type is None:
        domain_type = DEFAULT_DOMAIN.get(ros_type)
        if domain_type is None:
            raise WireError(f'no domain type decodes {ros_type}; '
                            f'supported: {", ".join(sorted(DEFAULT_DOMAIN))}')
    entry = codec(domain_type, ros_type)
    if entry.decode is None:
        raise WireError(f'{domain_type.__name__} as {ros_type} is for display only and '
                        f'cannot be decoded')
    return entry
