"""A person's body frame (DESIGN.md section 4): origin SpineBase, x forward, y left, z up.

The LSTM sees the partner in this frame fixed at the start of an episode, so it has
to be estimated robustly: from the median joint positions of several frames, not
from one noisy frame.
"""
from dataclasses import dataclass
import math

import numpy as np

from handshake_ros.core.column_median import column_median
from handshake_ros.core.kinect_joints import UPPER

#: Frames used by default to estimate a body frame (1/3 s at 30 fps).
DEFAULT_FRAME_WINDOW = 10
#: The trunk joints the frame is made of: SpineBase, SpineShoulder, the shoulders.
_TRUNK = np.array([UPPER['SpineBase'], UPPER['SpineShoulder'], UPPER['ShoulderLeft'],
                   UPPER['ShoulderRight']])


@dataclass(frozen=True)
class BodyFrame:
    """Rigid frame of a person; `rotation` columns are the body axes in the source frame."""

    origin: np.ndarray
    rotation: np.ndarray

    def to_body(self, points):
        """Express points (..., 3) given in the source frame in the body frame."""
        return (np.asarray(points, dtype=float) - self.origin) @ self.rotation

    def from_body(self, points):
        """Inverse of `to_body`."""
        return np.asarray(points, dtype=float) @ self.rotation.T + self.origin


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def body_axes(spine_base, spine_shoulder, shoulder_left, shoulder_right):
    """Orthonormal right-handed axes (x forward, y left, z up) from four joints.

    In plain floats: on 3-vectors numpy's cross and norm cost microseconds a call."""
    left, right = np.asarray(shoulder_left, float), np.asarray(shoulder_right, float)
    top, bottom = np.asarray(spine_shoulder, float), np.asarray(spine_base, float)
    y = [a - b for a, b in zip(left.tolist(), right.tolist())]
    spine = [a - b for a, b in zip(top.tolist(), bottom.tolist())]
    x = list(_cross(y, spine))
    # Lengths by math.hypot, which does not overflow: the squares of a body 1e160 m away
    # (a hostile stream) would, and the frame would then be called degenerate.
    for name, v in (('shoulder axis', y), ('spine', spine), ('forward axis', x)):
        length = math.hypot(*v)
        if not math.isfinite(length) or length < 1e-6:
            raise ValueError(f'cannot build a body frame: degenerate {name} {np.array(v)}')
    length = math.hypot(*x)
    x = [value / length for value in x]
    along = x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
    y = [b - a * along for a, b in zip(x, y)]
    length = math.hypot(*y)
    y = [value / length for value in y]
    z = _cross(x, y)
    return np.array([x, y, z]).T.copy()


def estimate_body_frame(upper_body, window=DEFAULT_FRAME_WINDOW):
    """Body frame from the median of the first `window` frames of (T, 15, 3) joints.

    The median over frames rejects single-frame tracking glitches; only trunk joints
    are used, since they barely move while the arm starts to reach.
    """
    joints = np.asarray(upper_body, dtype=float)
    if joints.ndim == 2:
        joints = joints[None]
    if joints.ndim != 3 or joints.shape[1:] != (len(UPPER), 3) or len(joints) == 0:
        raise ValueError(f'expected (T, {len(UPPER)}, 3) upper-body joints, got {joints.shape}')
    # np.median's numbers, of the four joints used only (numpy's median of all 15 took
    # a tenth of the frame that starts the LSTM).
    base, top, left, right = column_median(joints[:max(1, int(window)), _TRUNK])
    return BodyFrame(origin=base, rotation=body_axes(base, top, left, right))
