import numpy as np
import pytest

from handshake_ros.core.arm_chain import arm_angles, arm_forward


def random_postures(rng, n):
    """Angles inside the chain's unique range: roll in (-pi/2, pi/2), elbow in (0, pi)."""
    return np.column_stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(-1.5, 1.5, n),
                            rng.uniform(-np.pi, np.pi, n), rng.uniform(0.05, np.pi - 0.05, n)])


@pytest.mark.parametrize('side', ['right', 'left'])
def test_extraction_inverts_forward_kinematics(side):
    rng = np.random.default_rng(0)
    angles = random_postures(rng, 2000)
    shoulder = rng.normal(size=(2000, 3))
    elbow, wrist = arm_forward(angles, 0.3, 0.25, side)
    recovered = arm_angles(shoulder, shoulder + elbow, shoulder + wrist, side=side,
                           hold_undefined_twist=False)
    wrapped = np.angle(np.exp(1j * (recovered - angles)))
    assert np.abs(wrapped).max() < 1e-9
    elbow2, wrist2 = arm_forward(recovered, 0.3, 0.25, side)
    assert np.abs(elbow2 - elbow).max() < 1e-9 and np.abs(wrist2 - wrist).max() < 1e-9


def test_twist_is_signed():
    angles = np.array([[0.3, -0.2, -0.7, 1.0], [0.3, -0.2, 0.7, 1.0]])
    elbow, wrist = arm_forward(angles, 0.3, 0.25)
    yaw = arm_angles(np.zeros(3), elbow, wrist)[:, 2]
    assert yaw == pytest.approx([-0.7, 0.7], abs=1e-12)


def test_zero_pose_points_forward_and_left_arm_mirrors():
    elbow, wrist = arm_forward(np.zeros(4), 0.3, 0.25)
    assert wrist == pytest.approx([0.55, 0.0, 0.0])
    # Pitch down and roll outwards: the right arm goes down and to the right (-y).
    _, right = arm_forward([0.5, -0.4, 0.0, 0.0], 0.3, 0.25, 'right')
    _, left = arm_forward([0.5, -0.4, 0.0, 0.0], 0.3, 0.25, 'left')
    assert right[2] < 0 and right[1] < 0 and left[1] == pytest.approx(-right[1])


def test_twist_held_through_a_straight_arm():
    angles = np.array([[0.2, -0.3, 0.9, 0.8], [0.2, -0.3, 0.0, 0.0], [0.2, -0.3, -1.1, 0.0],
                       [0.2, -0.3, -0.4, 0.6]])
    elbow, wrist = arm_forward(angles, 0.3, 0.25)
    yaw = arm_angles(np.zeros(3), elbow, wrist)[:, 2]
    assert yaw == pytest.approx([0.9, 0.9, 0.9, -0.4], abs=1e-9)
    # Straight from the first frame on: the first defined twist fills the start.
    yaw = arm_angles(np.zeros(3), elbow[2::-1], wrist[2::-1])[:, 2]
    assert yaw == pytest.approx([0.9, 0.9, 0.9], abs=1e-9)


def test_degenerate_arm_is_an_error():
    with pytest.raises(ValueError, match='zero-length'):
        arm_angles(np.zeros(3), np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match='side'):
        arm_forward(np.zeros(4), 0.3, 0.25, side='middle')


def test_pitch_held_when_the_arm_points_sideways():
    angles = np.array([[0.4, -1.2, 0.3, 0.8], [0.9, -np.pi / 2, 0.3, 0.8],
                       [0.7, -1.3, 0.2, 0.7]])
    elbow, wrist = arm_forward(angles, 0.3, 0.25)
    recovered = arm_angles(np.zeros(3), elbow, wrist)
    assert recovered[1, 0] == pytest.approx(0.4, abs=1e-9)
    elbow2, wrist2 = arm_forward(recovered, 0.3, 0.25)
    assert np.abs(elbow2 - elbow).max() < 1e-9 and np.abs(wrist2 - wrist).max() < 1e-9
