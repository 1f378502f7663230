import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from handshake_ros.core.body_frame import body_axes, estimate_body_frame
from handshake_ros.core.kinect_joints import UPPER, UPPER_BODY_INDICES
from handshake_ros.synth.anthropometry import pose_joints, sample_person


def upper_body_in(rotation, origin, frames=12, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    person = sample_person(rng, 1.75)
    rest = np.array([1.4, -0.1, 1.5, 0.2])
    body = pose_joints(person, np.tile(rest, (frames, 1)), np.tile(rest, (frames, 1)))
    body = body[:, list(UPPER_BODY_INDICES)]
    return body @ rotation.T + origin + noise * rng.standard_normal(body.shape)


def test_axes_are_orthonormal_and_right_handed():
    rng = np.random.default_rng(1)
    for _ in range(50):
        r = body_axes(*rng.normal(size=(4, 3)))
        assert r.T @ r == pytest.approx(np.eye(3), abs=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_axes_of_a_body_scaled_far_beyond_any_room_are_the_same_axes():
    # A hostile stream's body 1e100 m across: the forward axis is 1e200 long, whose
    # square overflows; the frame is still the one of the same body at human size.
    joints = np.random.default_rng(2).normal(size=(4, 3))
    np.testing.assert_allclose(body_axes(*(joints * 1e100)), body_axes(*joints), atol=1e-12)
    with pytest.raises(ValueError, match='degenerate'):
        body_axes(*(joints * 1e200))        # the cross product itself overflows


def test_recovers_a_known_pose_and_round_trips_points():
    rotation = Rotation.from_euler('zyx', [2.0, 0.1, -0.05]).as_matrix()
    origin = np.array([0.3, -1.0, 3.0])
    joints = upper_body_in(rotation, origin)
    frame = estimate_body_frame(joints)
    assert frame.origin == pytest.approx(joints[0, UPPER['SpineBase']])
    assert frame.rotation == pytest.approx(rotation, abs=1e-9)
    points = np.random.default_rng(2).normal(size=(5, 3))
    assert frame.from_body(frame.to_body(points)) == pytest.approx(points)
    # The person's own left shoulder is to its left (+y) and its head up (+z).
    local = frame.to_body(joints[0])
    assert local[UPPER['ShoulderLeft'], 1] > 0.1 and local[UPPER['Head'], 2] > 0.5


def test_median_over_frames_ignores_a_glitch():
    rotation = Rotation.from_euler('z', 0.5).as_matrix()
    joints = upper_body_in(rotation, np.zeros(3), noise=0.003)
    joints[3] += np.array([0.0, 0.5, 0.0])  # one frame jumps by half a metre
    frame = estimate_body_frame(joints)
    angle = Rotation.from_matrix(frame.rotation.T @ rotation).magnitude()
    assert angle < np.radians(2.0)
    single = estimate_body_frame(joints[3:4])
    assert np.linalg.norm(single.origin - frame.origin) > 0.4


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match='upper-body'):
        estimate_body_frame(np.zeros((4, 25, 3)))
    with pytest.raises(ValueError, match='degenerate'):
        estimate_body_frame(np.zeros((4, 15, 3)))
