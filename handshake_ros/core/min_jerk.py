"""Minimum-jerk time scaling (Flash & Hogan 1985), the classic model of human reaching."""
import numpy as np


def min_jerk(tau):
    """Progress s in [0, 1] for normalised time tau (clipped to [0, 1])."""
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return t ** 3 * (10.0 - 15.0 * t + 6.0 * t ** 2)
