"""Recording defects that real NTU files show, so every extraction filter is exercised.

Each defect records what it did (`detail`) and the rejection reason episode
extraction is expected to give (None: the episode must survive it unchanged).
"""
import numpy as np

from handshake_ros.core.kinect_joints import KINECT
from handshake_ros.synth.kinect_sensor import NOT_TRACKED, SensedBody

DEFECT_KINDS = ('left_hand', 'tracking_loss', 'jump', 'third_body', 'swapped_order',
                'missing_skeleton')
EXPECTED_REJECTION = {
    'none': None,
    'left_hand': 'left_hand',
    'tracking_loss': 'untracked_joints',
    'jump': 'discontinuity',
    'third_body': None,
    'swapped_order': None,
    'missing_skeleton': 'missing_skeleton',
}
_RIGHT_ARM = [KINECT[n] for n in ('ShoulderRight', 'ElbowRight', 'WristRight', 'HandRight',
                                  'HandTipRight', 'ThumbRight')]


def _inside_reach(rng, onset, contact, length):
    """A start frame so that [start, start + length) lies inside the reach."""
    low, high = onset + 3, max(onset + 4, contact - length - 1)
    return int(rng.integers(low, high))


def tracking_loss(rng, bodies, onset, contact):
    """Kinect loses some joints of one person for a few frames mid-reach."""
    who = int(rng.integers(0, 2))
    length = int(rng.integers(3, 9))
    start = _inside_reach(rng, onset, contact, length)
    joints = list(range(bodies[who].xyz.shape[1])) if rng.random() < 0.3 else _RIGHT_ARM
    body = bodies[who]
    span = slice(start, start + length)
    body.tracking[span, joints] = NOT_TRACKED
    body.xyz[span, joints] = body.xyz[start - 1, joints] + rng.normal(0, 0.03, (length, 1, 3))
    return {'body': who, 'start_frame': start, 'frames': length, 'joints': len(joints)}


def jump(rng, bodies, onset, contact):
    """The skeleton (or its right arm) jumps by 0.3-0.6 m for 1-3 frames mid-reach."""
    who = int(rng.integers(0, 2))
    length = int(rng.integers(1, 4))
    start = _inside_reach(rng, onset, contact, length)
    joints = list(range(bodies[who].xyz.shape[1])) if rng.random() < 0.5 else _RIGHT_ARM
    direction = rng.standard_normal(3)
    size = rng.uniform(0.3, 0.6)
    bodies[who].xyz[start:start + length, joints] += size * direction / np.linalg.norm(direction)
    return {'body': who, 'start_frame': start, 'frames': length, 'size_m': round(size, 3)}


def third_body(rng, bodies, next_id):
    """A short-lived extra skeleton behind the pair (a passer-by or a false detection)."""
    frames = len(bodies[0].xyz)
    length = int(rng.integers(5, 21))
    start = int(rng.integers(0, frames - length))
    source = bodies[int(rng.integers(0, 2))]
    shift = np.array([rng.uniform(-1.0, 1.0), 0.0, rng.uniform(1.2, 2.0)])
    present = np.zeros(frames, dtype=bool)
    present[start:start + length] = True
    ghost = SensedBody(body_id=next_id, xyz=source.xyz + shift, tracking=source.tracking.copy(),
                       present=present, gripping=np.zeros(frames, dtype=bool))
    bodies.append(ghost)
    return {'body_id': next_id, 'start_frame': start, 'frames': length}


def swapped_order(rng, order, onset, contact):
    """Kinect lists the two bodies the other way round from some frame on."""
    at = int(rng.integers(onset, contact))
    for k in range(at, len(order)):
        order[k] = order[k][::-1]
    return {'from_frame': at}


def missing_skeleton(bodies):
    """Like the NTU samples whose skeletons are missing: frames with no body."""
    for body in bodies:
        body.present[:] = False
    return {}
