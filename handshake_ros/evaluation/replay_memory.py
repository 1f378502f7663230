"""Memory of a long replay: does the in-process graph run for hours without growing?

One recording is looped through the whole simulation graph (skeleton_replay with
`loop`, each play a new interaction) for a given number of camera frames. Reported:
the process's peak RSS before and after (`ru_maxrss`), its current RSS and the traced
Python allocations (tracemalloc, numpy buffers included; pybullet and Pinocchio memory
is not traced) after the first 10 % of the frames and at the end (each after a
full garbage collection), their growth in between, the tracemalloc peak, and the
frames published against the skeletons and commands that came out (in-process nothing
should be lost).
"""
import gc
import resource
import sys
import time
import tracemalloc

from handshake_ros.benchmarks.pipeline import looped_graph

#: Share of the frames after which the baseline of the growth is taken.
BASELINE_SHARE = 0.1


def _peak_rss_mb():
    """Peak resident set size of this process so far, MB (kB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024 if sys.platform == 'darwin' else 1024)


def current_rss_mb():
    """Resident set size now, MB (/proc on Linux; else the peak, which cannot shrink)."""
    try:
        with open('/proc/self/statm', encoding='ascii') as statm:
            pages = int(statm.read().split()[1])
    except (OSError, ValueError, IndexError):
        return _peak_rss_mb()
    return pages * resource.getpagesize() / (1024 * 1024)


def _retained(trace):
    """(RSS MB, traced bytes) after a full collection: what the replay holds on to, not
    the cyclic garbage the collector has yet to free."""
    gc.collect()
    return current_rss_mb(), tracemalloc.get_traced_memory()[0] if trace else 0


def replay_memory(path, profile, frames=3000, model_dir=None, trace=True):
    """Loop `path` through the graph for `frames` camera frames; the numbers above."""
    frames = int(frames)
    if frames < 10:
        raise ValueError(f'replay frames must be at least 10, got {frames}')
    peak_before = _peak_rss_mb()
    graph = looped_graph(path, profile, model_dir)
    if trace:
        tracemalloc.start()
    start = time.perf_counter()
    try:
        replay = graph.nodes['skeleton_replay']
        period = replay.port.parameter('tick_s')
        baseline_at = max(1, int(round(BASELINE_SHARE * frames)))
        baseline = None
        while replay.frames_published < frames:
            graph.run_for(period)
            if baseline is None and replay.frames_published >= baseline_at:
                baseline = _retained(trace)
        end = _retained(trace)
        traced_peak = tracemalloc.get_traced_memory()[1] if trace else 0
        seconds = time.perf_counter() - start
        dropped = {name: dict(node.drops.counts) for name, node in graph.nodes.items()
                   if getattr(node, 'drops', None) is not None and node.drops.counts}
        published = dict(graph.published)
        frames_published = replay.frames_published
    finally:
        if trace:
            tracemalloc.stop()
        graph.close()
    mb = 1024 * 1024
    traced = {'traced_at_baseline_mb': round(baseline[1] / mb, 2),
              'traced_at_end_mb': round(end[1] / mb, 2),
              'traced_growth_mb': round((end[1] - baseline[1]) / mb, 3),
              'traced_peak_mb': round(traced_peak / mb, 2)}
    if not trace:
        traced = dict.fromkeys(traced)
    return {
        'frames': frames_published, 'seconds': round(seconds, 1), 'traced': trace,
        'skeletons': published.get('/handshake/skeleton', 0),
        'commands': published.get('/handshake/arm_command', 0),
        'dropped': dropped,
        'rss_peak_before_mb': round(peak_before, 1),
        'rss_peak_after_mb': round(_peak_rss_mb(), 1),
        'baseline_frame': baseline_at,
        'rss_at_baseline_mb': round(baseline[0], 1), 'rss_at_end_mb': round(end[0], 1),
        'rss_growth_mb': round(end[0] - baseline[0], 1), **traced,
    }
