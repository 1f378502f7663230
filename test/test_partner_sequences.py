import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from handshake_ros.core.kinect_joints import UPPER, UPPER_BODY_INDICES
from handshake_ros.dataset.extraction import Episode
from handshake_ros.learning.partner_sequences import observed_step, partner_sequences
from handshake_ros.synth.anthropometry import pose_joints, sample_person


def test_each_person_is_a_partner_in_its_own_start_frame():
    person = sample_person(np.random.default_rng(0), 1.7)
    t = np.linspace(0, 1, 20)[:, None]
    right = np.array([1.4, -0.1, 1.5, 0.2]) + t * np.array([-0.6, -0.2, 0.2, 0.7])
    body = pose_joints(person, right, np.tile([1.4, -0.1, 1.5, 0.2], (20, 1)))
    body = body[:, list(UPPER_BODY_INDICES)]
    worlds = []
    for yaw, shift in ((0.3, [1.0, 0.0, 3.0]), (np.pi + 0.3, [0.2, 0.1, 3.2])):
        worlds.append(body @ Rotation.from_euler('y', yaw).as_matrix().T + shift)
    episode = Episode(source='S001C001P007R001A058', performer=7, setup=1, camera=1,
                      replication=1, joints=np.stack(worlds, axis=1),
                      tracking=np.full((20, 2, 15), 2, np.int8), body_ids=(1, 2),
                      onset_frame=0, contact_frame=19, person_onset_frames=(0, 3))
    sequences = partner_sequences([episode])
    assert [s.person for s in sequences] == [0, 1]
    expected = body - body[0, UPPER['SpineBase']]
    for s in sequences:
        # Same posture seen from two cameras: identical in the person's own frame.
        assert s.joints == pytest.approx(expected, abs=1e-9)
        assert s.label == pytest.approx(expected[-1, UPPER['HandRight']], abs=1e-9)
        assert s.hand == pytest.approx(expected[:, UPPER['HandRight']], abs=1e-9)
        assert s.performer == 7


def test_observed_step():
    assert [observed_step(40, f) for f in (0.25, 0.5, 0.75, 1.0)] == [9, 19, 29, 39]
    assert observed_step(3, 0.01) == 0
