"""Final postures the arm can still get to in time.

The IK's prior over the final posture is the ProMP's: how people end a reach. A slow
robot cannot always get there before the partner's hand arrives: in the time left each
joint travels at most its velocity limit times that time. The IK's joint bounds are that
box around the arm's posture (within the joint limits), so that a late arm aims for the
closest hand position it can get to by the partner's arrival instead of a posture it
would reach after it. The box shrinks with the time left to one frame's travel once
the reach is due, so the arm keeps closing in after the partner has arrived; for a fast
robot it is wider than the joint limits and changes nothing.

A Gaussian N(q, diag((v_max t_left)^2)) multiplying the ProMP's prior, tried first, is
too soft for this: against a target of 1 mm it only moves the spare degree of freedom,
and Elenoide's elbow still went for postures it reached 0.2-0.3 s after its partner's
hand arrived (closed loop 0.0235 m over the reachable synthetic partners, 0.0132 m with
the bounds).
"""
import numpy as np


def reachable_bounds(state, max_velocity, time_left, lower, upper):
    """(lower, upper) joint bounds (n,) of the postures within the joint limits that
    `state` can get to in `time_left` seconds at `max_velocity`."""
    reach = np.asarray(max_velocity, dtype=float) * time_left
    return (np.minimum(np.maximum(state - reach, lower), upper),
            np.minimum(np.maximum(state + reach, lower), upper))
