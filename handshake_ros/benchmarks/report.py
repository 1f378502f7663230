"""How the measuring tools (tools/*.py) end: the figures with the machine they were
measured on (its load says how far to trust a latency), printed and optionally saved."""
import json
import os
from pathlib import Path
import statistics
import timeit

import numpy as np

#: Runs of the speed probe's workload; the median is reported.
PROBE_REPEATS = 7


def speed_probe_us():
    """Median microseconds of a fixed workload made of what this package's per-frame
    latency is made of: interpreter work on floats and calls of numpy on 4x4 arrays.

    The same code measured minutes apart on a shared virtual machine runs at speeds up to
    twice apart, with the load average saying nothing of it. A rough gauge, taken for a
    fraction of a second beside a benchmark: a probe twice as slow marks a slow spell,
    an equal one does not prove an equal machine over the whole run."""
    matrix = np.eye(4) + 0.1

    def work():
        total = 0.0
        for value in range(400):
            total += value * 0.5
        for _ in range(40):
            np.matmul(matrix, matrix)
        return total

    timer = timeit.Timer(work)
    return round(statistics.median(timer.repeat(PROBE_REPEATS, number=20)) / 20 * 1e6, 1)


def machine():
    """The machine's cores, load and speed probe (see `speed_probe_us`) now."""
    return {'cpus': os.cpu_count(), 'load_1min': round(os.getloadavg()[0], 2),
            'speed_probe_us': speed_probe_us()}


def write_report(result, json_path=None):
    """Add `machine` to `result`, print it as JSON, and write it to `json_path` if given."""
    result['machine'] = machine()
    text = json.dumps(result, indent=1)
    print(text)
    if json_path:
        Path(json_path).write_text(text + '\n')
