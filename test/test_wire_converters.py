"""Converters at message level: every (domain, ROS type) pair, layouts and field errors."""
import array
import dataclasses
import warnings

import numpy as np
import pytest

from handshake_ros.core.kinect_joints import UPPER, UPPER_BODY_JOINTS
from handshake_ros.core.messages import (ArmTrajectory, CameraBodies, HandPoint, JointAngles,
                                         JointStates, Skeleton)
from handshake_ros.nodes.topics import (GRAPH_TOPICS, JOINT_ANGLES_WITH_SPEED, JOINT_STATE,
                                        JOINT_TRAJECTORY, MARKER_ARRAY, NAOQI_JOINT_ANGLES,
                                        POINT_STAMPED, POSE_ARRAY)
from handshake_ros.wire.backend import (RclpyBackend, RosbagsBackend, split_seconds,
                                        to_nanoseconds)
from handshake_ros.wire.converters import (CODECS, decode, encode, K4ABT_FRAME_ID,
                                           SKELETON_BONES, SKELETON_NS)
from handshake_ros.wire.errors import WireError
from handshake_ros.wire.typestore import jazzy_typestore

RNG = np.random.default_rng(7)
BACKEND = RosbagsBackend(jazzy_typestore())


def skeleton():
    return Skeleton(stamp=12.25, frame_id='base_link', joints=RNG.normal(size=(15, 3)))


def camera(layout='kinect_v2', bodies=2, body_ids=None):
    count = {'kinect_v2': 25, 'upper_body': 15, 'k4abt': 32}[layout]
    return CameraBodies(stamp=3.5, frame_id='kinect', layout=layout,
                        body_ids=tuple(range(bodies)) if body_ids is None else body_ids,
                        joints=RNG.normal(size=(bodies, count, 3)))


def samples():
    """One value per decodable pair (and layout), as (value, ros_type)."""
    return [
        (skeleton(), POSE_ARRAY),
        (camera('kinect_v2', 2), POSE_ARRAY),
        (camera('upper_body', 1), POSE_ARRAY),
        (camera('k4abt', 2, body_ids=(3, 7)), MARKER_ARRAY),
        (HandPoint(stamp=4.0, frame_id='base_link', point=np.array([0.4, -0.2, 0.1])),
         POINT_STAMPED),
        (JointStates(stamp=5.5, names=('RShoulderPitch', 'RElbowRoll'),
                     positions=np.array([0.1, 0.5]), velocities=np.array([0.0, -0.2])),
         JOINT_STATE),
        (ArmTrajectory(stamp=6.0, names=('a', 'b', 'c'), times=np.array([0.1, 0.2, 0.35]),
                       positions=RNG.normal(size=(3, 3))), JOINT_TRAJECTORY),
        (JointAngles(stamp=7.0, names=('RShoulderPitch', 'RShoulderRoll'),
                     angles=np.array([0.25, -0.5]), speed=0.2, relative=False),
         JOINT_ANGLES_WITH_SPEED),
    ]


def assert_same(a, b, rtol=1e-12):
    """Field-by-field equality of two domain values (arrays with NaN where NaN)."""
    assert type(a) is type(b)
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            np.testing.assert_allclose(np.asarray(y, float), np.asarray(x, float), rtol=rtol,
                                       atol=1e-12, err_msg=field.name)
            assert np.shape(x) == np.shape(y), field.name
        elif isinstance(x, float):
            assert y == pytest.approx(x, abs=1e-9), field.name
        else:
            assert x == y, field.name


def pair_id(item):
    return item.rsplit('/', 1)[-1] if isinstance(item, str) else type(item).__name__


@pytest.mark.parametrize('value, ros_type', samples(), ids=pair_id)
def test_every_decodable_pair_round_trips_at_message_level(value, ros_type):
    message = encode(value, ros_type, BACKEND)
    assert message.__msgtype__ == ros_type
    rtol = 1e-6 if ros_type == JOINT_ANGLES_WITH_SPEED else 1e-12   # float32 on the wire
    assert_same(value, decode(message, ros_type, type(value)), rtol=rtol)


def test_every_graph_topic_has_an_encoder():
    for topic in (*GRAPH_TOPICS, NAOQI_JOINT_ANGLES):
        assert (topic.domain_type, topic.ros_type) in CODECS, topic.name


def test_skeleton_pose_array_layout():
    value = skeleton()
    message = encode(value, POSE_ARRAY, BACKEND)
    assert message.header.frame_id == 'base_link'
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (12, 250_000_000)
    assert len(message.poses) == len(UPPER_BODY_JOINTS) == 15
    hand = message.poses[UPPER['HandRight']]
    assert UPPER['HandRight'] == 11
    assert (hand.position.x, hand.position.y, hand.position.z) == tuple(value.joints[11])
    for pose in message.poses:
        q = pose.orientation
        assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)


@pytest.mark.parametrize('count', [0, 14, 16, 30])
def test_skeleton_with_wrong_pose_count_names_the_field(count):
    message = encode(skeleton(), POSE_ARRAY, BACKEND)
    message.poses = (message.poses * 2)[:count]
    with pytest.raises(WireError, match=f'poses: expected 15 poses, got {count}'):
        decode(message, POSE_ARRAY, Skeleton)


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_skeleton_with_non_finite_position_names_pose_and_axis(bad):
    message = encode(skeleton(), POSE_ARRAY, BACKEND)
    message.poses[4].position.y = bad
    with pytest.raises(WireError, match=r'poses\[4\]\[1\]: not finite'):
        decode(message, POSE_ARRAY, Skeleton)


def test_skeleton_encode_rejects_bad_shapes_and_nan():
    with pytest.raises(WireError, match=r'Skeleton.joints: expected shape \(15, 3\)'):
        encode(Skeleton(0.0, 'b', np.zeros((14, 3))), POSE_ARRAY, BACKEND)
    joints = np.zeros((15, 3))
    joints[2, 0] = np.nan
    with pytest.raises(WireError, match=r'Skeleton.joints\[2\]\[0\]'):
        encode(Skeleton(0.0, 'b', joints), POSE_ARRAY, BACKEND)


def test_skeleton_markers_show_joints_and_bones():
    value = skeleton()
    message = encode(value, MARKER_ARRAY, BACKEND)
    spheres, bones = message.markers
    assert spheres.type == 7 and bones.type == 5     # SPHERE_LIST, LINE_LIST
    assert {spheres.ns, bones.ns} == {SKELETON_NS}
    assert spheres.header.frame_id == 'base_link' and spheres.action == 0
    assert 0 < spheres.lifetime.sec + spheres.lifetime.nanosec * 1e-9 <= 1.0
    assert spheres.pose.orientation.w == 1.0
    assert len(spheres.points) == len(spheres.colors) == 15
    assert spheres.points[11].x == value.joints[11, 0]
    assert len(bones.points) == 2 * len(SKELETON_BONES)
    assert len({spheres.id, bones.id}) == 2
    with pytest.raises(WireError, match='display only'):
        decode(message, MARKER_ARRAY, Skeleton)


def test_camera_pose_array_layouts_follow_the_pose_count():
    for layout, bodies, poses in (('kinect_v2', 3, 75), ('upper_body', 2, 30),
                                  ('upper_body', 1, 15), ('kinect_v2', 1, 25)):
        value = camera(layout, bodies, body_ids=tuple(range(100, 100 + bodies)))
        message = encode(value, POSE_ARRAY, BACKEND)
        assert len(message.poses) == poses
        decoded = decode(message, POSE_ARRAY, CameraBodies)
        assert decoded.layout == layout
        assert decoded.body_ids == tuple(range(bodies))      # ids do not travel
        np.testing.assert_array_equal(decoded.joints, value.joints)


def test_camera_pose_array_keeps_nan_as_missing_and_rejects_infinity():
    value = camera('kinect_v2', 1)
    value.joints[0, 5] = np.nan
    decoded = decode(encode(value, POSE_ARRAY, BACKEND), POSE_ARRAY, CameraBodies)
    assert np.isnan(decoded.joints[0, 5]).all() and np.isfinite(decoded.joints[0, 4]).all()
    message = encode(camera('kinect_v2', 1), POSE_ARRAY, BACKEND)
    message.poses[3].position.z = np.inf
    with pytest.raises(WireError, match=r'poses\[3\]\[2\]: infinite'):
        decode(message, POSE_ARRAY, CameraBodies)


@pytest.mark.parametrize('count', [1, 14, 24, 26, 40])
def test_camera_pose_array_with_other_lengths_is_an_error(count):
    message = BACKEND.make(POSE_ARRAY, header=BACKEND.header(1.0, 'k'),
                           poses=[BACKEND.make('geometry_msgs/msg/Pose')] * count)
    with pytest.raises(WireError, match=f'poses: expected a multiple of 25 .* got {count}'):
        decode(message, POSE_ARRAY, CameraBodies)


def test_camera_pose_array_refuses_ambiguous_upper_body_counts_and_k4abt():
    with pytest.raises(WireError, match='kinect_v2 bodies'):
        encode(camera('upper_body', 5), POSE_ARRAY, BACKEND)
    with pytest.raises(WireError, match='layout'):
        encode(camera('k4abt', 1), POSE_ARRAY, BACKEND)


def driver_markers(bodies, frame_id=K4ABT_FRAME_ID, stamp=9.0):
    """A MarkerArray as the Azure Kinect driver publishes: {body_id: {joint: xyz}}."""
    ids = tuple(sorted(bodies))
    joints = np.full((len(ids), 32, 3), np.nan)
    for b, body_id in enumerate(ids):
        for joint, xyz in bodies[body_id].items():
            joints[b, joint] = xyz
    value = CameraBodies(stamp=stamp, frame_id=frame_id, layout='k4abt', body_ids=ids,
                         joints=joints)
    return encode(value, MARKER_ARRAY, BACKEND)


def test_k4abt_markers_follow_the_driver_convention():
    message = driver_markers({2: {0: (0.1, 0.2, 1.5), 31: (0.0, 0.1, 1.4)}})
    first, last = message.markers
    assert (first.id, last.id) == (200, 231)
    assert first.type == 2 and first.action == 0          # SPHERE, ADD
    assert first.header.frame_id == 'depth_camera_link'
    assert (first.header.stamp.sec, first.header.stamp.nanosec) == (9, 0)
    assert (first.scale.x, first.scale.y, first.scale.z) == (0.05, 0.05, 0.05)
    assert (first.lifetime.sec, first.lifetime.nanosec) == (0, 250_000_000)
    assert (first.color.r, first.color.g, first.color.b, first.color.a) == (0, 0, 1, 1)
    assert (first.pose.position.x, first.pose.position.z) == (0.1, 1.5)


def test_k4abt_markers_with_missing_joints_decode_to_nan_grouped_by_sorted_body_id():
    message = driver_markers({7: {0: (1.0, 2.0, 3.0)}, 1: {5: (0.5, 0.5, 2.0), 6: (0, 0, 2)}})
    message.markers = message.markers[::-1]        # order of markers does not matter
    value = decode(message, MARKER_ARRAY)
    assert isinstance(value, CameraBodies) and value.layout == 'k4abt'
    assert value.body_ids == (1, 7) and value.joints.shape == (2, 32, 3)
    assert value.frame_id == 'depth_camera_link' and value.stamp == 9.0
    np.testing.assert_array_equal(value.joints[0, 5], [0.5, 0.5, 2.0])
    np.testing.assert_array_equal(value.joints[1, 0], [1.0, 2.0, 3.0])
    assert np.isnan(value.joints[0, 0]).all() and np.isnan(value.joints[1, 31]).all()
    assert np.isfinite(value.joints).all(axis=2).sum() == 3


def test_k4abt_markers_with_bad_joint_index_raise_naming_the_marker():
    message = driver_markers({0: {0: (0, 0, 1)}, 1: {1: (0, 0, 1)}})
    message.markers[1].id = 132
    with pytest.raises(WireError, match=r'markers\[1\]\.id: 132 gives joint index 32'):
        decode(message, MARKER_ARRAY)
    message.markers[1].id = -5
    with pytest.raises(WireError, match=r'markers\[1\]\.id: -5'):
        decode(message, MARKER_ARRAY)
    message.markers[1].id = 0
    with pytest.raises(WireError, match='duplicate marker id 0'):
        decode(message, MARKER_ARRAY)


def test_k4abt_delete_markers_are_ignored_and_empty_arrays_mean_nobody():
    message = driver_markers({4: {3: (0, 0, 2)}})
    delete_all = BACKEND.make('visualization_msgs/msg/Marker', action=3, id=999)
    delete = BACKEND.make('visualization_msgs/msg/Marker', action=2, id=4199)
    message.markers = [delete_all, *message.markers, delete]
    value = decode(message, MARKER_ARRAY)
    assert value.body_ids == (4,)
    empty = decode(BACKEND.make(MARKER_ARRAY, markers=[delete_all]), MARKER_ARRAY)
    assert empty.body_ids == () and empty.joints.shape == (0, 32, 3)


def test_k4abt_markers_in_mixed_frames_are_an_error():
    message = driver_markers({0: {0: (0, 0, 1), 1: (0, 0, 1)}})
    message.markers[1].header.frame_id = 'rgb_camera_link'
    with pytest.raises(WireError, match=r'markers\[1\]\.header\.frame_id'):
        decode(message, MARKER_ARRAY)


def test_joint_state_fields_and_checks():
    value = JointStates(stamp=1.0, names=('a', 'b'), positions=np.array([1.0, 2.0]),
                        velocities=np.zeros(0))
    message = encode(value, JOINT_STATE, BACKEND)
    assert message.name == ['a', 'b'] and len(message.effort) == 0
    assert message.position.dtype == np.float64 and len(message.velocity) == 0
    assert decode(message, JOINT_STATE).velocities.shape == (0,)
    message.position = np.array([1.0])
    with pytest.raises(WireError, match='name: 2 names but 1 positions'):
        decode(message, JOINT_STATE)
    message.position = np.array([1.0, np.nan])
    with pytest.raises(WireError, match=r'position\[1\]: not finite'):
        decode(message, JOINT_STATE)
    message.position = np.array([1.0, 2.0])
    message.velocity = np.array([1.0, 2.0, 3.0])
    with pytest.raises(WireError, match='velocity: expected 0 or 2 values'):
        decode(message, JOINT_STATE)
    message.velocity = np.array([np.inf, 0.0])
    with pytest.raises(WireError, match=r'velocity\[0\]'):
        decode(message, JOINT_STATE)
    # ros2_control behind a position-only controller: velocity and effort all NaN.
    message.velocity, message.effort = np.full(2, np.nan), np.full(2, np.nan)
    state = decode(message, JOINT_STATE)
    np.testing.assert_array_equal(state.positions, [1.0, 2.0])
    assert state.velocities.shape == (0,)       # unknown, not a reason to drop the state


def test_trajectory_fields_and_checks():
    value = ArmTrajectory(stamp=2.5, names=('j1', 'j2'), times=np.array([0.5, 1.25]),
                          positions=np.array([[0.1, 0.2], [0.3, 0.4]]))
    message = encode(value, JOINT_TRAJECTORY, BACKEND)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (2, 500_000_000)
    assert message.joint_names == ['j1', 'j2']
    assert (message.points[1].time_from_start.sec,
            message.points[1].time_from_start.nanosec) == (1, 250_000_000)
    np.testing.assert_array_equal(message.points[0].positions, [0.1, 0.2])
    message.points[1].positions = np.array([0.3])
    with pytest.raises(WireError, match=r'points\[1\]\.positions: expected 2 values'):
        decode(message, JOINT_TRAJECTORY)
    message.points[1].positions = np.array([0.3, np.nan])
    with pytest.raises(WireError, match=r'points\[1\]\.positions\[1\]'):
        decode(message, JOINT_TRAJECTORY)
    message.points[1].positions = np.array([0.3, 0.4])
    message.points[1].time_from_start = BACKEND.duration(0.5)
    with pytest.raises(WireError, match='increase strictly'):
        decode(message, JOINT_TRAJECTORY)
    with pytest.raises(WireError, match='increase strictly'):
        encode(dataclasses.replace(value, times=np.array([0.5, 0.5])), JOINT_TRAJECTORY,
               BACKEND)
    with pytest.raises(WireError, match=r'ArmTrajectory.positions: expected shape \(2, 2\)'):
        encode(dataclasses.replace(value, positions=np.zeros((2, 3))), JOINT_TRAJECTORY,
               BACKEND)
    # A first point at 0 is where the trajectory starts (as MoveIt sends); before 0 is not.
    starting = dataclasses.replace(value, times=np.array([0.0, 1.25]))
    np.testing.assert_array_equal(
        decode(encode(starting, JOINT_TRAJECTORY, BACKEND), JOINT_TRAJECTORY).times, [0, 1.25])
    with pytest.raises(WireError, match=r'times\[0\]: times must be >= 0 s'):
        encode(dataclasses.replace(value, times=np.array([-0.5, 1.25])), JOINT_TRAJECTORY,
               BACKEND)


def test_joint_angles_fields_and_checks():
    value = JointAngles(stamp=1.0, names=('RElbowRoll',), angles=np.array([0.5]), speed=0.1,
                        relative=True)
    message = encode(value, JOINT_ANGLES_WITH_SPEED, BACKEND)
    assert message.joint_angles.dtype == np.float32
    assert message.relative == 1 and message.speed == 0.1
    with pytest.raises(WireError, match=r'JointAngles.speed: must be a fraction in \[0, 1\]'):
        encode(dataclasses.replace(value, speed=1.5), JOINT_ANGLES_WITH_SPEED, BACKEND)
    message.joint_names = ['a', 'b']
    with pytest.raises(WireError, match='joint_names: 2 names but 1 joint_angles'):
        decode(message, JOINT_ANGLES_WITH_SPEED)


def test_hand_point_rejects_non_finite_points():
    message = encode(HandPoint(1.0, 'base_link', np.array([0.1, 0.2, 0.3])), POINT_STAMPED,
                     BACKEND)
    assert (message.point.x, message.point.y, message.point.z) == (0.1, 0.2, 0.3)
    message.point.z = np.nan
    with pytest.raises(WireError, match=r'point\[2\]'):
        decode(message, POINT_STAMPED)


def test_unsupported_pairs_say_what_is_supported():
    with pytest.raises(WireError, match='HandPoint does not travel as .*JointState'):
        encode(HandPoint(1.0, 'b', np.zeros(3)), JOINT_STATE, BACKEND)
    with pytest.raises(WireError, match='no domain type decodes'):
        decode(object(), 'std_msgs/msg/String')


@pytest.mark.parametrize('seconds, expected', [
    (0.0, (0, 0)), (1.5, (1, 500_000_000)), (-0.25, (-1, 750_000_000)),
    (0.9999999999, (1, 0)), (1_700_000_000.123456, (1_700_000_000, 123_456_001)),
])
def test_stamps_split_into_sec_and_nanosec_in_range(seconds, expected):
    sec, nanosec = split_seconds(seconds)
    assert 0 <= nanosec < 1_000_000_000
    if seconds > 1e9:     # float64 resolution at 1.7e9 s is ~0.24 us
        assert sec == expected[0] and abs(nanosec - expected[1]) < 300
    else:
        assert (sec, nanosec) == expected
    assert to_nanoseconds(seconds) == sec * 1_000_000_000 + nanosec


@pytest.mark.parametrize('bad', [np.nan, np.inf, 2.0**31, 'soon'])
def test_bad_stamps_are_wire_errors(bad):
    with pytest.raises(WireError, match='Skeleton.stamp'):
        encode(Skeleton(bad, 'b', np.zeros((15, 3))), POSE_ARRAY, BACKEND)


def test_rosbags_backend_fills_defaults_and_rejects_unknown_fields():
    marker = BACKEND.make('visualization_msgs/msg/Marker', id=3)
    assert marker.id == 3 and marker.ns == '' and marker.points == []
    assert marker.pose.orientation.w == 1.0            # ROS default of Quaternion.w
    assert marker.texture.data.dtype == np.uint8 and len(marker.texture.data) == 0
    with pytest.raises(WireError, match='has no field'):
        BACKEND.make('geometry_msgs/msg/Point', x=1.0, w=2.0)
    with pytest.raises(WireError, match='unknown message type'):
        BACKEND.message_class('nope_msgs/msg/Nope')


def test_rclpy_backend_sequences_use_the_typecodes_rosidl_setters_accept():
    backend = RclpyBackend()        # constructing it must not import ROS
    floats = backend.array(np.array([0.5, 1.5], dtype=np.float32), 'float32')
    doubles = backend.array([1.0, 2.0], 'float64')
    assert (floats.typecode, list(floats)) == ('f', [0.5, 1.5])
    assert (doubles.typecode, list(doubles)) == ('d', [1.0, 2.0])
    assert all(type(v) is float for v in floats)
    rows = backend.rows(np.arange(6.0).reshape(3, 2), 'float64')
    assert [(row.typecode, list(row)) for row in rows] == [('d', [0.0, 1.0]), ('d', [2.0, 3.0]),
                                                           ('d', [4.0, 5.0])]
    assert backend.rows(np.zeros((0, 4)), 'float64') == []
    empty = backend.empty('float64')
    assert (empty.typecode, len(empty)) == ('d', 0) and empty is not backend.empty('float64')
    with pytest.raises(WireError, match='2-D'):
        backend.rows([1.0, 2.0], 'float64')


def test_decode_reads_rclpy_style_array_sequences():
    """rclpy hands primitive sequences over as array.array, rosbags as numpy arrays."""
    states = encode(JointStates(1.0, ('a', 'b'), np.array([1.0, 2.0]), np.zeros(0)),
                    JOINT_STATE, BACKEND)
    states.position, states.velocity = array.array('d', [3.0, 4.0]), array.array('d')
    np.testing.assert_array_equal(decode(states, JOINT_STATE).positions, [3.0, 4.0])
    angles = encode(JointAngles(1.0, ('a',), np.array([0.5]), 0.5), JOINT_ANGLES_WITH_SPEED,
                    BACKEND)
    angles.joint_angles = array.array('f', [0.25])
    assert decode(angles, JOINT_ANGLES_WITH_SPEED).angles.tolist() == [0.25]
    trajectory = encode(ArmTrajectory(1.0, ('a',), np.array([0.5]), np.array([[0.1]])),
                        JOINT_TRAJECTORY, BACKEND)
    trajectory.points[0].positions = array.array('d', [0.75])
    assert decode(trajectory, JOINT_TRAJECTORY).positions.tolist() == [[0.75]]


def test_points_poses_and_colours_built_directly_equal_the_generic_make():
    """The per-joint messages skip `make`'s defaults lookup (every field is given)."""
    from handshake_ros.wire import cdr
    from handshake_ros.wire.converters import _colours, _poses

    backend = cdr.backend()
    rows = np.random.default_rng(2).normal(size=(15, 3))
    expected = [backend.make('geometry_msgs/msg/Pose',
                             position=backend.make('geometry_msgs/msg/Point', x=float(x),
                                                   y=float(y), z=float(z)),
                             orientation=backend.make('geometry_msgs/msg/Quaternion',
                                                      x=0.0, y=0.0, z=0.0, w=1.0))
                for x, y, z in rows]
    assert _poses(backend, rows) == expected
    colours = [(0.2, 0.6, 1.0, 1.0), (1.0, 0.3, 0.1, 1.0)]
    assert _colours(backend, colours) == [
        backend.make('std_msgs/msg/ColorRGBA', r=r, g=g, b=b, a=a) for r, g, b, a in colours]


def test_huge_finite_values_pass_without_warnings():
    """The finiteness checks neither overflow nor warn on values near float64's largest."""
    value = ArmTrajectory(stamp=1.0, names=('a', 'b'), times=np.array([0.1, 0.2]),
                          positions=np.full((2, 2), 1e308))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        decoded = decode(encode(value, JOINT_TRAJECTORY, BACKEND), JOINT_TRAJECTORY)
    np.testing.assert_array_equal(decoded.positions, value.positions)
