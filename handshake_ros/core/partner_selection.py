"""Which of the tracked people is the robot's handshake partner.

The partner is the nearest person facing the robot, and stays the partner while
tracked: a bystander walking closer for a moment must not take over the robot's arm
mid-reach. The choice changes only when the partner has not been seen (present with
valid joints) for `lost_timeout` seconds of stamps, or clearly turned away or walked
off: release thresholds are the acquire thresholds plus a margin (hysteresis), so a
partner at the edge of the limits does not flicker in and out.

Geometry in the robot base frame (REP-103: z up, robot origin at 0). Distance and
facing use the floor plane (x, y): base_link heights differ between robots and the
tilt of the line to a torso-high origin says nothing about where a person faces.
The person's forward axis is the body frame's x (core.body_frame.body_axes) from this
frame's SpineBase, SpineShoulder and shoulders.

Body ids must name the same person from frame to frame. The Azure Kinect driver's ids do;
a PoseArray carries none (the wire decodes ids 0..B-1, the order in the array), so for
such streams `ProximityIds` gives each body the id of the nearest body of the last frames
that it could have reached at a human speed.
"""
from dataclasses import dataclass
import math

import numpy as np

from handshake_ros.core.kinect_joints import UPPER

NO_BODIES = 'no_bodies'              # nobody tracked
NO_VALID_BODIES = 'no_valid_bodies'  # people tracked, but none with usable joints
NO_PARTNER = 'no_partner'            # nobody near enough and facing the robot
PARTNER_LOST = 'partner_lost'        # the partner is not in this frame (within timeout)
PARTNER_INVALID = 'partner_invalid'  # the partner is here but its joints are unusable
REASONS = (NO_BODIES, NO_VALID_BODIES, NO_PARTNER, PARTNER_LOST, PARTNER_INVALID)
_SPINE_BASE, _SPINE_SHOULDER = UPPER['SpineBase'], UPPER['SpineShoulder']
_SHOULDER_LEFT, _SHOULDER_RIGHT = UPPER['ShoulderLeft'], UPPER['ShoulderRight']
_FACING_JOINTS = np.array([_SPINE_BASE, _SHOULDER_LEFT, _SHOULDER_RIGHT, _SPINE_SHOULDER])


@dataclass(frozen=True)
class SelectionConfig:
    max_distance: float = 2.5              # m, SpineBase from the robot origin (floor plane)
    max_facing_angle: float = math.radians(45.0)   # forward axis vs the line to the robot
    lost_timeout: float = 0.5              # s of stamps without the partner before a switch
    distance_margin: float = 0.25          # m beyond max_distance before the partner is let go
    angle_margin: float = math.radians(20.0)

    def __post_init__(self):
        for name in ('max_distance', 'max_facing_angle', 'lost_timeout', 'distance_margin',
                     'angle_margin'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f'SelectionConfig.{name} must be finite and >= 0, '
                                 f'got {value!r}')


@dataclass(frozen=True)
class Selection:
    """The outcome for one frame: `index` into the frame's bodies, or a `reason`."""

    body_id: int = None
    index: int = None
    reason: str = None
    switched: bool = False     # a new partner was chosen in this frame


def distance_and_facing(upper_body):
    """Floor-plane distance (B,) of each SpineBase to the origin, and the angle (B,)
    between each person's forward axis and the direction to the origin (pi where the
    axes are degenerate or not finite, so such a body never counts as facing)."""
    joints = np.asarray(upper_body, dtype=float)
    if joints.ndim == 2:
        joints = joints[None]
    distances, angles = [], []
    # In floats, body by body: a frame holds a person or two, and numpy's per-call cost
    # on (B,) arrays was most of the partner choice (21 against 5 us a frame). Float
    # arithmetic propagates NaN and inf as numpy's does, without warnings.
    for base, left, right, top in np.take(joints, _FACING_JOINTS, axis=1).tolist():
        bx, by, bz = base
        distance = math.hypot(bx, by)
        lx, ly, lz = left[0] - right[0], left[1] - right[1], left[2] - right[2]
        sx, sy, sz = top[0] - bx, top[1] - by, top[2] - bz
        # The floor-plane part of lateral x spine, against the direction (-bx, -by) to
        # the robot; atan2 of the 2D cross and dot products is accurate near 0, where
        # arccos is not.
        fx, fy = ly * sz - lz * sy, lz * sx - lx * sz
        angle = abs(math.atan2(fy * bx - fx * by, -(fx * bx + fy * by)))
        if not (math.isfinite(angle) and math.hypot(fx, fy) * distance >= 1e-9):
            angle = math.pi
        distances.append(distance if math.isfinite(distance) else math.inf)
        angles.append(angle)
    return np.array(distances), np.array(angles)


class PartnerSelector:
    """Sticky choice of the partner by body id over a stream of frames (stamps increase)."""

    def __init__(self, config=None):
        self.config = config or SelectionConfig()
        self.partner_id = None
        self._last_seen = None    # stamp of the last frame with the partner present and valid

    def reset(self):
        self.partner_id = None
        self._last_seen = None

    def update(self, stamp, body_ids, upper_body, valid=None):
        """Select the partner in one frame.

        `body_ids` (B,), `upper_body` (B, 15, 3) in the robot base frame, `valid` (B,)
        bools (default all True): invalid bodies are never chosen and do not count as
        seeing the partner.
        """
        cfg = self.config
        body_ids = [int(b) for b in body_ids]
        count = len(body_ids)
        valid = [True] * count if valid is None else [bool(v) for v in valid]
        if count:
            distance, angle = distance_and_facing(upper_body)
        if self.partner_id is not None:
            here = body_ids.index(self.partner_id) if self.partner_id in body_ids else None
            if here is not None and valid[here]:
                keep = (distance[here] <= cfg.max_distance + cfg.distance_margin
                        and angle[here] <= cfg.max_facing_angle + cfg.angle_margin)
                if keep:
                    self._last_seen = stamp
                    return Selection(self.partner_id, here)
                self.reset()          # clearly walked off or turned away: let go now
            elif stamp - self._last_seen <= cfg.lost_timeout:
                return Selection(reason=PARTNER_LOST if here is None else PARTNER_INVALID)
            else:
                self.reset()
        if count == 0:
            return Selection(reason=NO_BODIES)
        if not any(valid):
            return Selection(reason=NO_VALID_BODIES)
        candidates = [i for i in range(count) if valid[i]
                      and distance[i] <= cfg.max_distance and angle[i] <= cfg.max_facing_angle]
        if not candidates:
            return Selection(reason=NO_PARTNER)
        best = min(candidates, key=lambda i: (distance[i], body_ids[i]))
        self.partner_id = body_ids[best]
        self._last_seen = stamp
        return Selection(self.partner_id, best, switched=True)


def _mean_finite_distance(joints, other):
    """Mean distance of the joints (lists of [x, y, z]) finite in both, NaN if none is.

    In floats, joint by joint: math.dist is one C call a joint, and a frame's one or two
    bodies against as many tracks cost less so than numpy's per-call overhead (the ids
    took 26 us a frame for one person, 68 for two)."""
    total, count = 0.0, 0
    for a, b in zip(joints, other):
        distance = math.dist(a, b)
        if distance < math.inf:         # False for NaN
            total += distance
            count += 1
    return total / count if count else math.nan


class ProximityIds:
    """Stable ids for a stream whose messages carry none, by nearest-neighbour matching.

    A body keeps the id of a body of an earlier frame if their mean joint displacement
    (over the joints finite in both) is within `max_speed * dt + slack`: no joint of a
    human moves faster, so neither does the mean. Pairs are matched greedily from the
    closest; unmatched bodies get new ids; ids unseen for `forget_s` are forgotten.
    Deterministic: ties go to the older id.
    """

    def __init__(self, max_speed, slack=0.1, forget_s=1.0):
        self.max_speed = float(max_speed)
        self.slack = float(slack)
        self.forget_s = float(forget_s)
        self._tracks = {}         # id -> (stamp, joints as 15 [x, y, z] lists)
        self._next_id = 0

    @staticmethod
    def displacement(joints, other):
        """Mean distance of the joints finite in both (NaN if none are)."""
        return _mean_finite_distance(np.asarray(joints, float).tolist(),
                                     np.asarray(other, float).tolist())

    def assign(self, stamp, upper_body):
        """Ids (B,) for the bodies (B, 15, 3) of the frame at `stamp` (any fixed frame)."""
        bodies = np.asarray(upper_body, dtype=float).reshape(-1, len(UPPER), 3).tolist()
        self._tracks = {i: t for i, t in self._tracks.items()
                        if stamp - t[0] <= self.forget_s}
        pairs = []
        for track_id, (seen, joints) in self._tracks.items():
            gate = self.max_speed * max(stamp - seen, 0.0) + self.slack
            for b, body in enumerate(bodies):
                distance = _mean_finite_distance(body, joints)
                if distance <= gate:        # False for NaN
                    pairs.append((distance, track_id, b))
        ids = [None] * len(bodies)
        used = set()
        for _, track_id, b in sorted(pairs):
            if ids[b] is None and track_id not in used:
                ids[b] = track_id
                used.add(track_id)
        near = {b for _, _, b in pairs}      # each within a finite distance of a track
        for b, body in enumerate(bodies):
            if ids[b] is None:
                ids[b] = self._next_id
                self._next_id += 1
            # A finite distance needs a joint finite in both frames.
            if b in near or any(all(map(math.isfinite, joint)) for joint in body):
                self._tracks[ids[b]] = (stamp, body)
        return tuple(ids)
