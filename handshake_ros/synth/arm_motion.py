"""Human-like arm motion for synthetic handshakes: curved minimum-jerk hand paths and
an elbow that swings out during the reach, solved to canonical arm angles.

The hand (Kinect Hand joint) follows a path; the elbow position on its swivel circle
is chosen by a swivel angle (0 = lowest, negative = away from the body), which is how
people are usually described to place the elbow (Kondo 1991; Kim et al. 2012).
Angles come from the exact inverse of the canonical chain, so replaying them through
`arm_forward` gives the same skeleton.
"""
import numpy as np

from handshake_ros.core.arm_chain import arm_angles, arm_forward
from handshake_ros.core.min_jerk import min_jerk

_DOWN = np.array([0.0, 0.0, -1.0])


def _swivel_basis(direction, side):
    """Unit vectors (a, b) spanning the plane normal to `direction`; a is 'down'."""
    a = _DOWN - direction * (direction @ _DOWN)[..., None]
    norm = np.linalg.norm(a, axis=-1, keepdims=True)
    fallback = np.array([1.0, 0.0, 0.0]) - direction * direction[..., :1]
    a = np.where(norm > 1e-6, a / np.maximum(norm, 1e-12), fallback)
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    b = np.cross(direction, a)
    # Negative swivel points the elbow away from the body on either side.
    return a, (b if side == 'right' else -b)


def angles_for_hand(hand, swivel, person, side):
    """Arm angles (T, 4) putting the Hand joint at `hand` (T, 3), body frame.

    Targets beyond reach are pulled in to 99.5 % of the straight arm; the hand then
    lies on the line from the shoulder to the target.
    """
    shoulder = person.shoulder(side)
    rel = np.asarray(hand, dtype=float) - shoulder
    lu, lf = person.upper_arm, person.forearm + person.wrist_to_hand
    dist = np.linalg.norm(rel, axis=-1)
    direction = rel / np.maximum(dist, 1e-9)[..., None]
    dist = np.clip(dist, abs(lu - lf) + 1e-3, 0.995 * (lu + lf))
    cos_b = np.clip((lu ** 2 + dist ** 2 - lf ** 2) / (2 * lu * dist), -1.0, 1.0)
    a, b = _swivel_basis(direction, side)
    swivel = np.asarray(swivel, dtype=float)[..., None]
    elbow = lu * (cos_b[..., None] * direction
                  + np.sqrt(1 - cos_b ** 2)[..., None] * (np.cos(swivel) * a + np.sin(swivel) * b))
    hand_rel = dist[..., None] * direction
    wrist = elbow + (hand_rel - elbow) * (person.forearm / lf)
    return arm_angles(np.zeros(3), elbow, wrist, side=side)


def swivel_of(angles, person, side):
    """Swivel angle of a posture, the inverse of the swivel used by `angles_for_hand`."""
    elbow, wrist = arm_forward(angles, person.upper_arm, person.forearm, side)
    direction = wrist - elbow
    hand = wrist + direction * (person.wrist_to_hand / person.forearm)
    n = hand / np.linalg.norm(hand, axis=-1, keepdims=True)
    a, b = _swivel_basis(n, side)
    return np.arctan2(np.sum(elbow * b, axis=-1), np.sum(elbow * a, axis=-1))


def curved_path(start, end, tau, bulge):
    """Minimum-jerk hand path from start to end bowed by `bulge` (3,) at mid-course."""
    s = min_jerk(tau)[..., None]
    return start + s * (end - start) + np.sin(np.pi * s) * bulge
