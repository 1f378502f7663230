"""CDR bytes of every (domain, ROS type) pair, as rclpy sends them, and malformed input."""
import dataclasses
import struct

import numpy as np
import pytest

from handshake_ros.core.messages import (ArmTrajectory, CameraBodies, HandPoint, JointAngles,
                                         JointStates, Skeleton)
from handshake_ros.nodes.topics import (JOINT_ANGLES_WITH_SPEED, JOINT_STATE, JOINT_TRAJECTORY,
                                        MARKER_ARRAY, POINT_STAMPED, POSE_ARRAY)
from handshake_ros.wire import joint_cdr, point_stamped_cdr, pose_array_cdr
from handshake_ros.wire.cdr import backend, deserialize, from_cdr, serialize, to_cdr
from handshake_ros.wire.converters import CODECS, decode, encode
from handshake_ros.wire.errors import WireError
from handshake_ros.wire.typestore import EXTRA_TYPES, jazzy_typestore, message_text

RNG = np.random.default_rng(11)
NAOQI = 'naoqi_bridge_msgs/msg/JointAnglesWithSpeed'


def values():
    """A value for every decodable pair, as (value, ros_type)."""
    k4abt = np.full((2, 32, 3), np.nan)
    k4abt[0, :20] = RNG.normal(size=(20, 3))
    k4abt[1, 3] = (0.1, 0.2, 2.5)
    return [
        (Skeleton(1.25, 'base_link', RNG.normal(size=(15, 3))), POSE_ARRAY),
        (CameraBodies(2.0, 'kinect', 'kinect_v2', (0, 1), RNG.normal(size=(2, 25, 3))),
         POSE_ARRAY),
        (CameraBodies(2.0, 'kinect', 'upper_body', (0,), RNG.normal(size=(1, 15, 3))),
         POSE_ARRAY),
        (CameraBodies(3.0, 'depth_camera_link', 'k4abt', (1, 4), k4abt), MARKER_ARRAY),
        (HandPoint(4.5, 'base_link', np.array([0.5, -0.25, 0.125])), POINT_STAMPED),
        (JointStates(5.0, ('a', 'b', 'c'), RNG.normal(size=3), np.zeros(0)), JOINT_STATE),
        (JointStates(5.0, ('a',), np.array([0.3]), np.array([0.1])), JOINT_STATE),
        (ArmTrajectory(6.0, ('j1', 'j2'), np.array([0.1, 0.2, 0.3, 1.5]),
                       RNG.normal(size=(4, 2))), JOINT_TRAJECTORY),
        (ArmTrajectory(6.0, ('j1',), np.zeros(0), np.zeros((0, 1))), JOINT_TRAJECTORY),
        (JointAngles(7.0, ('RShoulderPitch', 'RElbowYaw'), np.array([0.5, -1.25]), 0.25,
                     True), JOINT_ANGLES_WITH_SPEED),
    ]


def assert_same(a, b):
    assert type(a) is type(b)
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):
            assert np.shape(x) == np.shape(y), field.name
            np.testing.assert_allclose(y, x, rtol=1e-7, atol=0, err_msg=field.name)
        elif isinstance(x, float):
            assert y == pytest.approx(x, abs=1e-9), field.name
        else:
            assert x == y, field.name


@pytest.mark.parametrize('value, ros_type', values(),
                         ids=lambda v: v.rsplit('/', 1)[-1] if isinstance(v, str) else '')
def test_every_pair_round_trips_through_cdr_bytes(value, ros_type):
    data = to_cdr(value, ros_type)
    assert isinstance(data, bytes)
    assert data[:4] == b'\x00\x01\x00\x00'          # CDR little endian, as rclpy on x86/arm
    assert_same(value, from_cdr(data, ros_type, type(value)))


def test_all_decodable_codecs_are_covered_by_the_round_trip():
    covered = {(type(value), ros_type) for value, ros_type in values()}
    decodable = {pair for pair, entry in CODECS.items() if entry.decode is not None}
    assert covered == decodable


def test_point_stamped_bytes_match_the_cdr_layout_field_by_field():
    data = to_cdr(HandPoint(4.5, 'base_link', np.array([0.5, -0.25, 0.125])), POINT_STAMPED)
    # Encapsulation, then (offsets from its end) sec, nanosec, string length with the NUL,
    # 'base_link\0' up to byte 22, 2 bytes pad so the float64 x starts 8-aligned, x y z.
    expected = (b'\x00\x01\x00\x00' + struct.pack('<iII', 4, 500_000_000, 10)
                + b'base_link\x00' + b'\x00' * 2 + struct.pack('<3d', 0.5, -0.25, 0.125))
    assert data == expected


def test_skeleton_bytes_deserialize_to_a_pose_array_with_the_hand_at_index_11():
    joints = RNG.normal(size=(15, 3))
    message = deserialize(to_cdr(Skeleton(1_700_000_000.5, 'base_link', joints), POSE_ARRAY),
                          POSE_ARRAY)
    stamp = message.header.stamp
    assert (stamp.sec, stamp.nanosec) == (1_700_000_000, 500_000_000)
    assert message.header.frame_id == 'base_link' and len(message.poses) == 15
    assert message.poses[11].position.x == joints[11, 0]        # HandRight
    assert message.poses[11].position.z == joints[11, 2]
    assert message.poses[0].orientation.w == 1.0


@pytest.mark.parametrize('frame_id', ['', 'a', 'kinect', 'base_link', 'depth_camera_link',
                                      'caméra'])
@pytest.mark.parametrize('bodies, layout', [(0, 'kinect_v2'), (1, 'upper_body'),
                                            (2, 'kinect_v2'), (3, 'kinect_v2')])
def test_pose_arrays_are_written_and_read_as_rosbags_does(frame_id, bodies, layout):
    # wire/pose_array_cdr.py writes the camera frame and skeleton without rosbags: the
    # same bytes for every alignment of the frame id and pose count, and the same values.
    joints = RNG.normal(size=(bodies, 25 if layout == 'kinect_v2' else 15, 3))
    joints[..., 0, 1] = np.nan                       # a joint the tracker did not report
    value = CameraBodies(1_700_000_000.25, frame_id, layout, tuple(range(bodies)), joints)
    rosbags = serialize(encode(value, POSE_ARRAY, backend()), POSE_ARRAY)
    data = to_cdr(value, POSE_ARRAY)
    assert data == rosbags
    assert_same(value, from_cdr(data, POSE_ARRAY, CameraBodies))
    assert_same(decode(deserialize(data, POSE_ARRAY), POSE_ARRAY, CameraBodies),
                from_cdr(data, POSE_ARRAY, CameraBodies))
    # Big-endian CDR (not what rclpy writes) goes to rosbags, to the same value.
    big = bytes(jazzy_typestore().serialize_cdr(deserialize(data, POSE_ARRAY), POSE_ARRAY,
                                                little_endian=False))
    assert pose_array_cdr.read(big) is None
    assert_same(value, from_cdr(big, POSE_ARRAY, CameraBodies))
    # Up to 3 bytes of padding after the poses are read, as rosbags reads them.
    assert_same(value, from_cdr(data + b'\x00' * 3, POSE_ARRAY, CameraBodies))


NAME_SETS = [(), ('a',), ('ab', 'c'), ('RShoulderPitch', 'RShoulderRoll', 'RElbowYaw',
                                       'RElbowRoll', 'RWristYaw'), ('épaule', 'coude', 'poignet')]


def _both_ways(value, ros_type, fast_read):
    """Our bytes equal rosbags'; both readers give the value; big-endian bytes and padded
    ones still read (to rosbags and as rosbags does)."""
    rosbags = serialize(encode(value, ros_type, backend()), ros_type)
    data = to_cdr(value, ros_type)
    assert data == rosbags
    assert_same(value, from_cdr(data, ros_type))
    assert_same(decode(deserialize(data, ros_type), ros_type), from_cdr(data, ros_type))
    big = bytes(jazzy_typestore().serialize_cdr(deserialize(data, ros_type), ros_type,
                                                little_endian=False))
    assert fast_read(big) is None
    assert_same(value, from_cdr(big, ros_type))
    assert_same(value, from_cdr(data + b'\x00' * 3, ros_type))
    with pytest.raises(WireError, match=f'{ros_type}: malformed CDR data'):
        from_cdr(data + b'\x00' * 4, ros_type)


@pytest.mark.parametrize('names', NAME_SETS)
@pytest.mark.parametrize('velocities', [False, True])
def test_joint_states_are_written_and_read_as_rosbags_does(names, velocities):
    positions = RNG.normal(size=len(names))
    value = JointStates(1_700_000_000.5, names, positions,
                        RNG.normal(size=len(names)) if velocities else np.zeros(0))
    _both_ways(value, JOINT_STATE, joint_cdr.read_joint_state)


@pytest.mark.parametrize('names', NAME_SETS)
@pytest.mark.parametrize('points', [0, 1, 6])
def test_joint_trajectories_are_written_and_read_as_rosbags_does(names, points):
    times = np.concatenate([[0.0], np.cumsum(RNG.uniform(0.01, 0.2, max(points - 1, 0)))])[:points]
    value = ArmTrajectory(12.125, names, times, RNG.normal(size=(points, len(names))))
    _both_ways(value, JOINT_TRAJECTORY, joint_cdr.read_joint_trajectory)


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'base', 'base_link', 'torso_lift',
                                      'épaule'])
def test_point_stamped_is_written_and_read_as_rosbags_does(frame_id):
    # Every length of the frame id modulo 8: the point's padding from 0 to 7 bytes.
    value = HandPoint(1_700_000_000.75, frame_id, RNG.normal(size=3))
    _both_ways(value, POINT_STAMPED, point_stamped_cdr.read_point_stamped)


def test_point_stamped_bytes_that_do_not_fit_name_the_field():
    good = to_cdr(HandPoint(2.0, 'base_link', np.array([0.1, 0.2, 0.3])), POINT_STAMPED)
    with pytest.raises(WireError, match=r'PointStamped: .*point runs past the end'):
        from_cdr(good[:-8], POINT_STAMPED)
    with pytest.raises(WireError, match=r'header\.frame_id: a string without its closing'):
        from_cdr(good.replace(b'link\x00', b'linkk'), POINT_STAMPED)
    with pytest.raises(WireError, match=r'point\[2\]: not finite'):
        from_cdr(good[:-8] + struct.pack('<d', np.inf), POINT_STAMPED)
    with pytest.raises(WireError, match='HandPoint.point'):
        to_cdr(HandPoint(2.0, 'base_link', np.array([0.1, np.nan, 0.3])), POINT_STAMPED)


def test_joint_trajectory_bytes_from_other_publishers_read_past_velocities():
    # MoveIt and ros2_control fill velocities and accelerations; they are read past.
    value = ArmTrajectory(3.0, ('a', 'b'), np.array([0.5, 1.0]), RNG.normal(size=(2, 2)))
    message = encode(value, JOINT_TRAJECTORY, backend())
    for point in message.points:
        point.velocities = RNG.normal(size=2)
        point.accelerations = RNG.normal(size=2)
        point.effort = RNG.normal(size=1)
    data = serialize(message, JOINT_TRAJECTORY)
    assert joint_cdr.read_joint_trajectory(data) is not None     # read here, not by rosbags
    assert_same(value, from_cdr(data, JOINT_TRAJECTORY))


def test_joint_bytes_that_do_not_fit_name_the_field():
    good = to_cdr(ArmTrajectory(3.0, ('a', 'b'), np.array([0.5, 1.0]),
                                np.array([[0.1, 0.2], [0.3, np.pi]])), JOINT_TRAJECTORY)
    # A ragged point (one position dropped: the count says 1) is named as rosbags' is.
    message = deserialize(good, JOINT_TRAJECTORY)
    message.points[1].positions = np.array([0.3])
    with pytest.raises(WireError, match=r'points\[1\]\.positions: expected 2 values'):
        from_cdr(serialize(message, JOINT_TRAJECTORY), JOINT_TRAJECTORY)
    message.points[1].positions = np.array([0.3, np.inf])
    with pytest.raises(WireError, match=r'points\[1\]\.positions\[1\]: not finite'):
        from_cdr(serialize(message, JOINT_TRAJECTORY), JOINT_TRAJECTORY)
    with pytest.raises(WireError, match=r'points\[1\]\.time_from_start runs past the end'):
        joint_cdr.read_joint_trajectory(good[:-4])
    with pytest.raises(WireError, match=r'joint_names\[0\]: a string without its closing'):
        joint_cdr.read_joint_trajectory(good.replace(b'a\x00', b'aa'))
    state = to_cdr(JointStates(1.0, ('a',), np.array([0.5]), np.zeros(0)), JOINT_STATE)
    with pytest.raises(WireError, match=r'sensor_msgs/msg/JointState: .*position runs past'):
        joint_cdr.read_joint_state(state[:-12])
    message = encode(JointStates(1.0, ('a',), np.array([0.5]), np.zeros(0)), JOINT_STATE,
                     backend())
    message.position = np.zeros(0)
    with pytest.raises(WireError, match='1 names but 0 positions'):
        from_cdr(serialize(message, JOINT_STATE), JOINT_STATE)


def test_a_skeleton_read_from_bytes_can_be_changed_in_place():
    data = to_cdr(Skeleton(1.0, 'base_link', RNG.normal(size=(15, 3))), POSE_ARRAY)
    skeleton = from_cdr(data, POSE_ARRAY, Skeleton)
    skeleton.joints[0] = 0.0                         # not a read-only view of the bytes
    assert skeleton.joints.flags.c_contiguous


def test_trajectory_bytes_carry_durations_and_header_stamp():
    value = ArmTrajectory(10.75, ('RShoulderPitch', 'RElbowRoll'),
                          np.array([0.033, 0.5, 2.25]), RNG.normal(size=(3, 2)))
    message = deserialize(to_cdr(value, JOINT_TRAJECTORY), JOINT_TRAJECTORY)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (10, 750_000_000)
    assert message.joint_names == ['RShoulderPitch', 'RElbowRoll']
    durations = [(p.time_from_start.sec, p.time_from_start.nanosec) for p in message.points]
    assert durations == [(0, 33_000_000), (0, 500_000_000), (2, 250_000_000)]
    np.testing.assert_array_equal(message.points[2].positions, value.positions[2])
    assert all(len(p.velocities) == 0 and len(p.effort) == 0 for p in message.points)


def test_joint_state_bytes_leave_effort_empty():
    value = JointStates(3.0, ('a', 'b'), np.array([0.1, 0.2]), np.array([1.0, -1.0]))
    message = deserialize(to_cdr(value, JOINT_STATE), JOINT_STATE)
    assert message.name == ['a', 'b'] and len(message.effort) == 0
    np.testing.assert_array_equal(message.velocity, [1.0, -1.0])


def test_naoqi_type_is_registered_from_the_shipped_msg_file():
    typestore = jazzy_typestore()
    assert typestore is jazzy_typestore()
    assert EXTRA_TYPES == {NAOQI: 'JointAnglesWithSpeed.msg'}
    _, fields = typestore.fielddefs[NAOQI]
    assert [name for name, _ in fields] == ['header', 'joint_names', 'joint_angles', 'speed',
                                            'relative']
    definition, _ = typestore.generate_msgdef(NAOQI, ros_version=2)
    assert definition.startswith('std_msgs/Header header\nstring[] joint_names\n'
                                 'float32[] joint_angles\nfloat32 speed\nuint8 relative')
    assert 'MSG: std_msgs/Header' in definition
    assert typestore.hash_rihs01(NAOQI).startswith('RIHS01_')
    assert 'float32[] joint_angles' in message_text('JointAnglesWithSpeed.msg')


def test_naoqi_bytes_hold_float32_angles_and_uint8_relative():
    value = JointAngles(1.0, ('RShoulderPitch',), np.array([0.1]), 0.5, relative=True)
    data = to_cdr(value, JOINT_ANGLES_WITH_SPEED)
    message = deserialize(data, JOINT_ANGLES_WITH_SPEED)
    assert message.joint_angles.dtype == np.float32 and message.relative == 1
    assert message.speed == 0.5 and message.joint_names == ['RShoulderPitch']
    # The message ends with float32 speed then uint8 relative.
    assert data[-5:] == struct.pack('<fB', 0.5, 1)


def test_k4abt_marker_bytes_decode_like_driver_output():
    value = values()[3][0]
    message = deserialize(to_cdr(value, MARKER_ARRAY), MARKER_ARRAY)
    assert len(message.markers) == 21
    assert [m.id for m in message.markers[-2:]] == [119, 403]
    assert message.markers[-1].header.frame_id == 'depth_camera_link'
    decoded = decode(message, MARKER_ARRAY)
    assert decoded.body_ids == (1, 4) and np.isnan(decoded.joints[1, 0]).all()


def test_skeleton_markers_serialize():
    data = to_cdr(Skeleton(1.0, 'base_link', np.zeros((15, 3))), MARKER_ARRAY)
    message = deserialize(data, MARKER_ARRAY)
    assert [m.type for m in message.markers] == [7, 5]


def test_malformed_bytes_raise_wire_error():
    data = to_cdr(values()[0][0], POSE_ARRAY)
    for bad in (b'', b'\x00', b'\x07\x07\x00\x00' + data[4:], data[:len(data) // 2],
                data + b'\x00' * 16):
        with pytest.raises(WireError, match='geometry_msgs/msg/PoseArray'):
            from_cdr(bad, POSE_ARRAY, Skeleton)
    with pytest.raises(WireError, match='no domain type decodes nope_msgs/msg/Nope'):
        from_cdr(data, 'nope_msgs/msg/Nope')
    with pytest.raises(WireError, match='unknown message type'):
        deserialize(data, 'nope_msgs/msg/Nope')


@pytest.mark.parametrize('index', range(len(values())))
def test_truncated_or_corrupted_bytes_never_raise_anything_but_wire_error(index):
    value, ros_type = values()[index]
    data = to_cdr(value, ros_type)
    rng = np.random.default_rng(index)
    broken = [data[:n] for n in range(0, len(data), max(1, len(data) // 40))]
    for _ in range(40):
        flipped = bytearray(data)
        for position in rng.integers(4, len(data), size=3):
            flipped[position] = rng.integers(0, 256)
        broken.append(bytes(flipped))
    for bad in broken:
        try:
            from_cdr(bad, ros_type, type(value))
        except WireError:
            pass


def test_rclpy_messages_serialize_to_the_same_bytes():
    """With rclpy: rclpy's bytes for the rclpy backend's messages equal ours but for padding.

    Fast CDR 2 (rmw_fastrtps 8.4, Jazzy) leaves alignment padding unwritten and
    rclpy.serialization's length may run past the payload, so the bytes that differ must be
    ones that carry nothing: rosbags decodes rclpy's payload to the same value and rclpy
    decodes ours to the same message.
    """
    pytest.importorskip('rclpy')
    from rclpy.serialization import deserialize_message, serialize_message
    from handshake_ros.wire.backend import RclpyBackend
    backend = RclpyBackend()
    for value, ros_type in values():
        if ros_type == JOINT_ANGLES_WITH_SPEED:
            try:
                backend.message_class(ros_type)
            except WireError:
                continue            # naoqi_bridge_msgs not installed on this machine
        message = encode(value, ros_type, backend)
        theirs, ours = bytes(serialize_message(message)), to_cdr(value, ros_type)
        assert len(theirs) >= len(ours) and theirs[:2] == ours[:2], ros_type
        payload = theirs[:len(ours)]
        differing = [i for i in range(4, len(ours)) if payload[i] != ours[i]]
        # Our padding is zero; that the differing bytes carry nothing is shown by rclpy's
        # payload decoding to the same value (a content byte would change it).
        assert all(ours[i] == 0 for i in differing), ros_type
        assert_same(value, from_cdr(payload, ros_type, type(value)))
        assert deserialize_message(ours, type(message)) == message, ros_type
        assert_same(value, decode(message, ros_type, type(value)))
