"""Canonical 4-DoF human arm (DESIGN.md section 6) and its exact inverse.

Chain in the body frame (x forward, y left, z up), like Pepper's right arm:
shoulder pitch about y, shoulder roll about z, upper-arm twist ("elbow yaw") about
the upper-arm axis x, elbow roll (flexion) about z. At zero the arm points forward.
The same angles drive the synthetic skeletons and are extracted from recordings, so
extraction must undo `arm_forward` exactly (the earlier public code returned an
unsigned twist, which is not invertible).

The left arm is the mirror image in the body's x-z plane: its angles are those of
the right arm after negating y.
"""
import numpy as np

#: Below this sine of the elbow angle the twist is numerically undefined.
STRAIGHT_ARM_SINE = 1e-3


def _mirror(points, side):
    if side == 'right':
        return points
    if side == 'left':
        return points * np.array([1.0, -1.0, 1.0])
    raise ValueError(f"arm side must be 'right' or 'left', got {side!r}")


def arm_forward(angles, upper_arm_length, forearm_length, side='right'):
    """Elbow and wrist (..., 3) relative to the shoulder for angles (..., 4)."""
    a = np.asarray(angles, dtype=float)
    p, r, yaw, e = (a[..., i] for i in range(4))
    cp, sp, cr, sr = np.cos(p), np.sin(p), np.cos(r), np.sin(r)
    # Upper arm: R_y(p) R_z(r) e_x.
    u = np.stack([cr * cp, sr, -cr * sp], axis=-1)
    # Forearm in the frame after the shoulder: R_x(yaw) R_z(e) e_x, then R_y(p) R_z(r).
    v = np.stack([np.cos(e), np.sin(e) * np.cos(yaw), np.sin(e) * np.sin(yaw)], axis=-1)
    w_x = v[..., 0] * cr - v[..., 1] * sr
    w_y = v[..., 0] * sr + v[..., 1] * cr
    f = np.stack([w_x * cp + v[..., 2] * sp, w_y, -w_x * sp + v[..., 2] * cp], axis=-1)
    elbow = upper_arm_length * u
    wrist = elbow + forearm_length * f
    return _mirror(elbow, side), _mirror(wrist, side)


def _hold_where_undefined(yaw, defined):
    """Carry the last defined twist through straight-arm frames (axis 0 is time)."""
    if yaw.ndim == 0:
        return yaw if defined else np.zeros_like(yaw)
    out = yaw.copy()
    flat_out = out.reshape(len(out), -1)
    flat_def = defined.reshape(len(defined), -1)
    for k in range(flat_out.shape[1]):
        idx = np.flatnonzero(flat_def[:, k])
        if len(idx) == 0:
            flat_out[:, k] = 0.0
            continue
        # Index of the last defined frame at or before each frame; the first defined
        # value also fills the frames before it.
        last = np.maximum.accumulate(np.where(flat_def[:, k], np.arange(len(out)), -1))
        last[last < 0] = idx[0]
        flat_out[:, k] = flat_out[last, k]
    return out


def arm_angles(shoulder, elbow, wrist, side='right', hold_undefined_twist=True):
    """Angles (..., 4) of the canonical chain from joint positions in the body frame.

    Where the elbow is straight the twist is undefined, and where the upper arm points
    straight sideways the pitch is; with `hold_undefined_twist` the previous frame's
    value is kept (axis 0 is time), otherwise the twist is set to 0 and the pitch is
    whatever atan2 gives.
    """
    s = np.asarray(shoulder, dtype=float)
    u = _mirror(np.asarray(elbow, dtype=float) - s, side)
    f = _mirror(np.asarray(wrist, dtype=float) - np.asarray(elbow, dtype=float), side)
    u_len = np.linalg.norm(u, axis=-1)
    f_len = np.linalg.norm(f, axis=-1)
    if np.any(u_len < 1e-9) or np.any(f_len < 1e-9):
        raise ValueError('arm_angles: zero-length upper arm or forearm')
    roll = np.arcsin(np.clip(u[..., 1] / u_len, -1.0, 1.0))
    pitch = np.arctan2(-u[..., 2], u[..., 0])
    # Arm straight out sideways: pitch is undefined; keep the previous one. Any pitch
    # is exact there, because the forearm angles below are taken relative to it.
    sideways = np.hypot(u[..., 0], u[..., 2]) / u_len <= STRAIGHT_ARM_SINE
    if hold_undefined_twist:
        pitch = _hold_where_undefined(pitch, ~sideways)
    cp, sp, cr, sr = np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    # f' = R_z(-roll) R_y(-pitch) f: the forearm seen from the upper arm.
    w_x = f[..., 0] * cp - f[..., 2] * sp
    w_z = f[..., 0] * sp + f[..., 2] * cp
    fx = w_x * cr + f[..., 1] * sr
    fy = -w_x * sr + f[..., 1] * cr
    bend = np.hypot(fy, w_z)
    elbow_roll = np.arctan2(bend, fx)
    yaw = np.arctan2(w_z, fy)
    defined = bend / f_len > STRAIGHT_ARM_SINE
    yaw = _hold_where_undefined(yaw, defined) if hold_undefined_twist else np.where(
        defined, yaw, 0.0)
    return np.stack([pitch, roll, yaw, elbow_roll], axis=-1)
