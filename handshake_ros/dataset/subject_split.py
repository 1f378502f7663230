"""Train/test split by performer (NTU subject id), so no person is seen in both halves."""
import math

import numpy as np


def split_by_performer(performers, test_fraction=0.2, seed=0):
    """Indices (train, test) of episodes; a seeded shuffle of the distinct performers."""
    performers = np.asarray(performers)
    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f'a split fraction must be in (0, 1), got {test_fraction}')
    unique = np.unique(performers)
    if len(unique) < 2:
        raise ValueError(f'a by-performer split needs at least 2 performers, got {len(unique)}')
    shuffled = np.random.default_rng(seed).permutation(unique)
    n_test = min(len(unique) - 1, max(1, math.ceil(test_fraction * len(unique))))
    test_mask = np.isin(performers, shuffled[:n_test])
    return np.flatnonzero(~test_mask), np.flatnonzero(test_mask)
