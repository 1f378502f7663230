"""Checks of one tracked frame; each returns a short fixed reason string or None.

The reasons double as drop-counter keys and log words, so they are fixed strings (see
REASONS), never formatted text. A node drops a frame that fails a check and counts the
reason; nothing here raises on bad data.
"""
import math

import numpy as np

NAN = 'nan'                          # inf, or a joint with only some coordinates NaN
MISSING_JOINTS = 'missing_joints'    # a joint the tracker did not report (all NaN)
JUMP = 'jump'                        # a joint faster than any human moves
OUT_OF_ORDER = 'out_of_order'        # stamp not after the last frame's
STALE = 'stale'                      # stamp too far in the past of the clock
FUTURE = 'future'                    # stamp too far ahead of the clock
BAD_STAMP = 'bad_stamp'              # not a finite number
REASONS = (NAN, MISSING_JOINTS, JUMP, OUT_OF_ORDER, STALE, FUTURE, BAD_STAMP)

#: 5 m/s: faster than the hand of a fast human reach, slower than a tracking swap.
DEFAULT_MAX_JOINT_SPEED = 5.0


def check_joints(joints):
    """'nan' or 'missing_joints' for (J, 3) joints of one body, else None.

    A tracker marks a joint it did not report with three NaNs (CameraBodies); anything
    else non-finite (inf, one NaN coordinate) is corrupt data.
    """
    joints = np.asarray(joints, dtype=float)
    finite = np.isfinite(joints)
    if finite.all():
        return None
    missing = np.isnan(joints).all(axis=-1)
    if not (finite | missing[..., None]).all():
        return NAN
    return MISSING_JOINTS


def check_stamp(stamp, last_stamp, now, max_age_s):
    """A reason when a frame's stamp is unusable, else None.

    `last_stamp`: stamp of the last frame that passed this check (None at the start); a
    repeated stamp is out of order too (the same frame twice). `max_age_s` bounds
    `now - stamp` both ways (stale, future); 0 switches the age checks off, e.g. to
    replay a recording whose stamps are not on the graph's clock.
    """
    try:
        stamp = float(stamp)
    except (TypeError, ValueError):
        return BAD_STAMP
    if not math.isfinite(stamp):
        return BAD_STAMP
    if last_stamp is not None and stamp <= last_stamp:
        return OUT_OF_ORDER
    if max_age_s > 0:
        if now - stamp > max_age_s:
            return STALE
        if stamp - now > max_age_s:
            return FUTURE
    return None


def joint_speeds(joints, stamp, last_joints, last_stamp):
    """Speed (J,) of every joint since the last accepted frame, m/s; inf if dt <= 0."""
    dt = float(stamp) - float(last_stamp)
    distance = np.linalg.norm(np.asarray(joints, float) - np.asarray(last_joints, float),
                              axis=-1)
    if dt <= 0:
        return np.full(distance.shape, np.inf)
    return distance / dt


def check_jump(joints, stamp, last_joints, last_stamp, max_speed=DEFAULT_MAX_JOINT_SPEED):
    """'jump' when any joint moved faster than `max_speed` since the last accepted frame
    of the same person ('out_of_order' if that frame is not older), else None.

    Compared with the last *accepted* frame, so a single glitch is rejected and the
    allowed displacement grows with the gap: a genuine relocation is accepted again
    after distance / max_speed seconds.
    """
    if last_joints is None or last_stamp is None:
        return None
    dt = float(stamp) - float(last_stamp)
    if dt <= 0:
        return OUT_OF_ORDER
    # In floats, a C call a joint (math.dist): numpy's per-call cost on 15 joints was
    # most of the check. A joint not finite in either frame is no evidence of a jump.
    reach = max_speed * dt
    for a, b in zip(np.asarray(joints, float).tolist(), np.asarray(last_joints, float).tolist()):
        if math.dist(a, b) > reach:     # False for NaN
            return JUMP
    return None
