"""Target of the reach (paper Eq. target_location): from the predicted to the tracked hand.

    h*_t = (1 - s) * h_pred + s * h_tracked,   s = sigmoid((t - alpha) / tau),

t the time since the partner's motion onset. alpha = 0.67 s (about 20 frames at 30 fps,
the paper's value) centres the switch on the middle of a reach; tau of one frame makes
it quick but smooth.
"""
import math

import numpy as np

DEFAULT_ALPHA_S = 0.67
DEFAULT_TAU_S = 1.0 / 30.0


def tracked_weight(elapsed, alpha=DEFAULT_ALPHA_S, tau=DEFAULT_TAU_S):
    """Weight of the tracked hand, in (0, 1); 0.5 at `alpha`."""
    x = (float(elapsed) - alpha) / tau
    if x >= 0:
        return 1.0 / (1.0 + math.exp(-x))
    z = math.exp(x)
    return z / (1.0 + z)


def blend_target(predicted, tracked, elapsed, alpha=DEFAULT_ALPHA_S, tau=DEFAULT_TAU_S):
    """The conditioning target; without a prediction it is the tracked hand."""
    tracked = np.asarray(tracked, dtype=float)
    if predicted is None:
        return tracked.copy()
    weight = tracked_weight(elapsed, alpha, tau)
    return (1.0 - weight) * np.asarray(predicted, dtype=float) + weight * tracked
