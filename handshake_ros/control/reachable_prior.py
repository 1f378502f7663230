"""Prefer final postures that the arm can still get to in time.

The IK's prior over the final posture is the ProMP's: how people end a reach. A 4-DoF
arm has a degree of freedom to spare for a hand position, and among the postures that
put the hand on the target a slow robot should prefer those it can get to before the
partner's hand arrives. In the time left each joint can travel about its velocity limit
times that time; as a Gaussian around the current posture, N(y | q, diag((v_max *
t_left)^2)), this multiplies the ProMP's prior. For a fast robot it is wide and changes
little; for a slow one it keeps the spare freedom near where the arm is. The time left
is at least one frame, so that it never outweighs the target (Sigma_x of 1 mm).
"""
import numpy as np


def reachable_prior(mean, precision, state, max_velocity, time_left):
    """Mean (n,) and covariance (n, n) of the prior N(mean, precision^-1) times the
    postures reachable from `state` within `time_left` seconds at `max_velocity`."""
    reach = 1.0 / (np.asarray(max_velocity, float) * time_left) ** 2
    cov = np.linalg.inv(precision + np.diag(reach))
    cov = 0.5 * (cov + cov.T)
    return cov @ (precision @ mean + reach * state), cov
