"""ProMP demonstrations: canonical right-arm angles of each person's reach.

Teleoperation-style (Fritsche et al. 2015, DESIGN.md section 6): joints in the
person's own body frame fixed at the start of the episode, then the exact inverse
of the canonical chain. One explicit step, documented here and in the model card:
the twist is unwrapped over time (np.unwrap), so a reach that crosses +-pi does not
jump by 2 pi, and then moved by whole turns so that its median lies in (-pi, pi]
(otherwise a noisy first frame decides on which turn a whole demo sits). Nothing is
smoothed.
"""
import numpy as np

from handshake_ros.core.arm_chain import arm_angles
from handshake_ros.core.body_frame import estimate_body_frame
from handshake_ros.core.kinect_joints import UPPER

ANGLE_NAMES = ('shoulder_pitch', 'shoulder_roll', 'elbow_yaw', 'elbow_roll')
PEOPLE = {'both': (0, 1), 'initiator': (0,), 'responder': (1,)}


def person_arm_angles(joints):
    """(T, 4) canonical right-arm angles from one person's (T, 15, 3) joints."""
    local = estimate_body_frame(joints).to_body(joints)
    angles = arm_angles(local[:, UPPER['ShoulderRight']], local[:, UPPER['ElbowRight']],
                        local[:, UPPER['WristRight']])
    twist = np.unwrap(angles[:, 2])
    turns = np.ceil((np.median(twist) - np.pi) / (2 * np.pi))
    angles[:, 2] = twist - 2 * np.pi * turns
    return angles


def own_reach(episode, person):
    """A person's joints (T, 15, 3) from its own motion onset to contact: the episode
    starts at the initiator's onset, so the responder's first frames are still idle."""
    start = episode.person_onset_frames[person] - episode.onset_frame
    joints = episode.joints[:, person]
    return joints[min(max(start, 0), len(joints) - 2):]


def arm_demos(episodes, people='responder'):
    """Angle trajectories of the chosen people ('responder', 'initiator' or 'both'),
    each from its own onset to contact."""
    if people not in PEOPLE:
        raise ValueError(f'people must be one of {", ".join(PEOPLE)}, got {people!r}')
    return [person_arm_angles(own_reach(e, p)) for e in episodes for p in PEOPLE[people]]
