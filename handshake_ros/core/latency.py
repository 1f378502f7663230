"""Latency of a call in microseconds (p50, p99): the one timer all benchmarks share."""
import time

import numpy as np


def time_call(call, repeats, warmup=20):
    """Run `call()` warmup + repeats times; percentiles of the timed repeats."""
    for _ in range(warmup):
        call()
    samples = np.empty(repeats)
    for index in range(repeats):
        start = time.perf_counter_ns()
        call()
        samples[index] = time.perf_counter_ns() - start
    return {'p50_us': round(float(np.median(samples)) / 1e3, 2),
            'p99_us': round(float(np.percentile(samples, 99)) / 1e3, 2), 'repeats': repeats}
