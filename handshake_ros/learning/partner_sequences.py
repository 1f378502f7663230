"""Training sequences for the hand predictor: each person of an episode as the partner.

The partner's joints are expressed in its own body frame estimated at the start of
the episode (DESIGN.md section 8), and the label of a sequence is its own final
right-hand position in that frame.
"""
from dataclasses import dataclass

import numpy as np

from handshake_ros.core.body_frame import estimate_body_frame
from handshake_ros.core.kinect_joints import UPPER


@dataclass
class PartnerSequence:
    joints: np.ndarray   # (T, 15, 3) partner body frame
    label: np.ndarray    # (3,) final right hand
    performer: int
    source: str
    person: int          # 0 initiator, 1 responder

    @property
    def hand(self):
        return self.joints[:, UPPER['HandRight']]


def partner_sequences(episodes, people=(0, 1)):
    """One PartnerSequence per episode and person."""
    out = []
    for episode in episodes:
        for person in people:
            joints = episode.joints[:, person]
            local = estimate_body_frame(joints).to_body(joints)
            out.append(PartnerSequence(joints=local, label=local[-1, UPPER['HandRight']].copy(),
                                       performer=episode.performer, source=episode.source,
                                       person=person))
    return out


def observed_step(length, fraction):
    """Index of the last frame seen after observing `fraction` of a sequence."""
    return max(0, int(np.ceil(fraction * length)) - 1)
