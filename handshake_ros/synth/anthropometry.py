"""Person models for synthetic recordings: Kinect v2 joints from height and segment ratios.

Segment ratios follow the classic stature proportions (Drillis & Contini 1966, as in
Winter's Biomechanics tables): upper arm 0.186 H, forearm 0.146 H, shoulder height
0.818 H, hip height about 0.53 H. Kinect's joints sit inside the body, so the
shoulder joints are narrower than the biacromial breadth. Each person gets its own
ratios (a few per cent around these) so a performer is recognisable across files.

Modelled: trunk, head and legs as a rigid standing posture; both arms through the
canonical 4-DoF chain of `core.arm_chain` (so joint angles and skeleton agree);
hand, hand tip and thumb rigidly attached to the forearm (straight wrist).
Not modelled: wrist flexion, finger motion, soft-tissue motion, leg motion.
"""
from dataclasses import dataclass

import numpy as np

from handshake_ros.core.arm_chain import arm_forward
from handshake_ros.core.kinect_joints import KINECT, NUM_KINECT_JOINTS

#: Trunk, head and leg joints in the body frame, in units of stature, origin SpineBase.
_TRUNK_LAYOUT = {
    'SpineBase': (0.0, 0.0, 0.0),
    'SpineMid': (-0.005, 0.0, 0.145),
    'SpineShoulder': (0.0, 0.0, 0.29),
    'Neck': (0.005, 0.0, 0.325),
    'Head': (0.015, 0.0, 0.405),
    'ShoulderLeft': (-0.005, 0.105, 0.275),
    'ShoulderRight': (-0.005, -0.105, 0.275),
    'HipLeft': (0.0, 0.082, -0.03),
    'HipRight': (0.0, -0.082, -0.03),
    'KneeLeft': (0.01, 0.07, -0.245),
    'KneeRight': (0.01, -0.07, -0.245),
    'AnkleLeft': (-0.01, 0.07, -0.49),
    'AnkleRight': (-0.01, -0.07, -0.49),
    'FootLeft': (0.05, 0.075, -0.515),
    'FootRight': (0.05, -0.075, -0.515),
}
_SPINE_BASE_HEIGHT = 0.53  # of stature, above the floor


@dataclass(frozen=True)
class Person:
    """One synthetic person: stature and the body-frame layout of its joints."""

    height: float
    upper_arm: float
    forearm: float
    wrist_to_hand: float      # Kinect Hand joint: mid-palm
    wrist_to_hand_tip: float
    spine_base_height: float
    trunk: np.ndarray         # (25, 3) body-frame positions; arm rows are overwritten

    @property
    def reach(self):
        """Shoulder to Hand joint with the arm straight."""
        return self.upper_arm + self.forearm + self.wrist_to_hand

    def shoulder(self, side):
        return self.trunk[KINECT['ShoulderRight' if side == 'right' else 'ShoulderLeft']]


def sample_person(rng, height):
    """A person of the given stature with individual segment ratios (a few per cent)."""
    jitter = 1.0 + 0.03 * rng.standard_normal(4)
    layout = np.zeros((NUM_KINECT_JOINTS, 3))
    for name, xyz in _TRUNK_LAYOUT.items():
        layout[KINECT[name]] = np.asarray(xyz) * height
    layout[:, 1] *= jitter[2]  # breadth varies between people
    return Person(
        height=float(height),
        upper_arm=0.186 * height * jitter[0],
        forearm=0.146 * height * jitter[1],
        wrist_to_hand=0.045 * height,
        wrist_to_hand_tip=0.10 * height,
        spine_base_height=_SPINE_BASE_HEIGHT * height * jitter[3] ** 0.25,
        trunk=layout,
    )


def pose_joints(person, right_angles, left_angles):
    """Body-frame Kinect joints (T, 25, 3) for arm angles (T, 4) of both arms."""
    right_angles = np.asarray(right_angles, dtype=float)
    steps = len(right_angles)
    joints = np.repeat(person.trunk[None], steps, axis=0)
    for side, angles in (('right', right_angles), ('left', np.asarray(left_angles, float))):
        suffix = 'Right' if side == 'right' else 'Left'
        shoulder = person.shoulder(side)
        elbow, wrist = arm_forward(angles, person.upper_arm, person.forearm, side)
        forearm_dir = (wrist - elbow) / person.forearm
        # The thumb points up out of the palm in a handshake grip: take body-up
        # made orthogonal to the forearm.
        up = np.array([0.0, 0.0, 1.0]) - forearm_dir * forearm_dir[:, 2:3]
        up /= np.maximum(np.linalg.norm(up, axis=1, keepdims=True), 1e-9)
        joints[:, KINECT['Elbow' + suffix]] = shoulder + elbow
        joints[:, KINECT['Wrist' + suffix]] = shoulder + wrist
        joints[:, KINECT['Hand' + suffix]] = shoulder + wrist + person.wrist_to_hand * forearm_dir
        joints[:, KINECT['HandTip' + suffix]] = (shoulder + wrist
                                                 + person.wrist_to_hand_tip * forearm_dir)
        joints[:, KINECT['Thumb' + suffix]] = (shoulder + wrist + 0.04 * person.height
                                               * (0.7 * forearm_dir + 0.7 * up))
    return joints
