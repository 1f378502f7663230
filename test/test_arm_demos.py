import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from handshake_ros.core.kinect_joints import UPPER_BODY_INDICES
from handshake_ros.dataset.extraction import Episode
from handshake_ros.learning.arm_demos import arm_demos, person_arm_angles
from handshake_ros.synth.anthropometry import pose_joints, sample_person


def posed(angles, seed=0):
    person = sample_person(np.random.default_rng(seed), 1.8)
    body = pose_joints(person, angles, np.tile([1.4, -0.1, 1.5, 0.2], (len(angles), 1)))
    rotation = Rotation.from_euler('zyx', [2.5, -0.2, 0.1]).as_matrix()
    return body[:, list(UPPER_BODY_INDICES)] @ rotation.T + np.array([0.4, 0.9, 3.1])


def test_angles_of_a_posed_skeleton_in_any_frame_are_recovered():
    t = np.linspace(0, 1, 40)[:, None]
    angles = np.array([1.4, -0.1, 1.5, 0.2]) + t * np.array([-0.6, -0.3, 1.0, 0.9])
    recovered = person_arm_angles(posed(angles))
    assert np.abs(recovered - angles).max() < 1e-9


def test_twist_crossing_pi_is_unwrapped_not_jumping():
    t = np.linspace(0, 1, 30)
    angles = np.column_stack([np.full(30, 0.8), np.full(30, -0.3), 2.8 + 0.8 * t,
                              np.full(30, 1.0)])
    twist = person_arm_angles(posed(angles))[:, 2]
    assert np.abs(np.diff(twist)).max() < 0.1
    # The same angles up to one whole turn, placed so that the median is in (-pi, pi].
    assert twist == pytest.approx(angles[:, 2] - 2 * np.pi, abs=1e-9)
    assert -np.pi < np.median(twist) <= np.pi


def test_demos_pick_people_and_start_at_their_own_onset():
    t = np.linspace(0, 1, 12)[:, None]
    initiator = np.array([1.4, -0.1, 1.5, 0.2]) + t * np.array([-0.5, -0.2, 0.3, 0.8])
    responder = np.array([1.3, -0.2, 1.4, 0.3]) + t * np.array([-0.3, -0.1, 0.2, 0.6])
    joints = np.stack([posed(initiator, 0), posed(responder, 1)], axis=1)
    episode = Episode(source='S001C001P001R001A058', performer=1, setup=1, camera=1,
                      replication=1, joints=joints, tracking=np.full((12, 2, 15), 2, np.int8),
                      body_ids=(1, 2), onset_frame=10, contact_frame=21,
                      person_onset_frames=(10, 13))
    [mine] = arm_demos([episode])
    assert mine == pytest.approx(responder[3:], abs=1e-9)
    [first] = arm_demos([episode], 'initiator')
    assert first == pytest.approx(initiator, abs=1e-9)
    assert len(arm_demos([episode, episode], 'both')) == 4
    with pytest.raises(ValueError, match='people'):
        arm_demos([episode], 'everyone')


def test_a_demo_starting_on_the_other_side_of_pi_stays_on_the_main_turn():
    angles = np.column_stack([np.full(20, 0.8), np.full(20, -0.3),
                              np.r_[-3.1, np.linspace(3.05, 2.5, 19)], np.full(20, 1.0)])
    twist = person_arm_angles(posed(angles))[:, 2]
    assert twist[1:] == pytest.approx(angles[1:, 2], abs=1e-9)
    assert twist[0] == pytest.approx(-3.1 + 2 * np.pi, abs=1e-9)
