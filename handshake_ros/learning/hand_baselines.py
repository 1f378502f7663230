"""Simple final-hand predictors the LSTM has to beat (evaluated like it, per frame)."""
import numpy as np

#: Frames used for the velocity estimate of the constant-velocity baseline.
VELOCITY_FRAMES = 3


def last_observed(hand):
    """The hand stays where it is now: (T, 3) -> (T, 3)."""
    return np.asarray(hand, dtype=float).copy()


def constant_velocity(hand, expected_length):
    """The hand keeps its recent velocity until the expected end of the reach."""
    hand = np.asarray(hand, dtype=float)
    steps = np.arange(len(hand))
    back = np.maximum(steps - VELOCITY_FRAMES, 0)
    span = np.maximum(steps - back, 1)[:, None]
    velocity = (hand - hand[back]) / span
    remaining = np.maximum(expected_length - 1 - steps, 0)[:, None]
    return hand + velocity * remaining
