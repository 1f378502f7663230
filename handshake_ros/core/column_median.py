"""np.median(values, axis=0), the same numbers, for the short windows a detector updates
every frame: numpy's median spends ~16 us a call on checks and dispatch whatever the
size, a partition of a (n, 3) window ~3 us."""
import math

import numpy as np


def column_median(values):
    """Per column of (n, ...) values (n >= 1): the median over axis 0, as np.median
    computes it (the middle value, or the mean of the two middle ones); NaN where a
    column holds a NaN."""
    values = np.asarray(values, dtype=float)
    count = len(values)
    if count == 0:
        raise ValueError('column_median: no values')
    half = count // 2
    # The last index too, as numpy does: NaNs sort to the end, so it shows them.
    if count % 2:
        part = np.partition(values, (half, count - 1), axis=0)
        median = part[half].copy()
    else:
        part = np.partition(values, (half - 1, half, count - 1), axis=0)
        median = part[half - 1] + part[half]
        median /= 2
    if not math.isfinite(np.add.reduce(part[-1], axis=None)):
        median[np.isnan(part[-1])] = np.nan
    return median
