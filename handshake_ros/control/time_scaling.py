"""Velocity-aware timing of the rest of a reach.

The conditioned ProMP gives the rest of the reach as a path over phase [phase, 1]; its
nominal timing advances the phase at `rate` per second, so that the reach ends when the
partner is due. A robot whose velocity limits are below what that timing asks for on
part of the path (Elenoide's pneumatic joints, say) is held back there by the command
clamp and arrives late. It can make that time up beforehand: the phase advances faster,
by the one factor that makes the rest take the nominal time again once the segments the
limits hold back are counted at their least time. If even that cannot make the
partner's arrival, the phase advances as fast as the least limited segment allows.
The command clamp then keeps every joint within its limits along the way. A robot that
the nominal timing never limits keeps it exactly.

The factor is at most MAX_SPEEDUP: near the limit of what can be made up it grows
without bound (the slow ends of the path would absorb it), and the plan would become a
jump to the final posture instead of the learnt path.

This speeds the plan up, never slows it: following the path in lockstep at the pace of
its slowest joint would hold back joints the clamp lets run ahead (measured: the
lockstep version made Elenoide's late reaches later).
"""
import numpy as np

#: Path segments over the rest of the reach on which the timing is worked out.
SEGMENTS = 24
#: The phase never advances faster than this many times its nominal rate.
MAX_SPEEDUP = 2.0


def least_segment_times(path, max_velocity):
    """Least time (s) for each segment of a joint path (N + 1, n) within the limits."""
    return np.max(np.abs(np.diff(path, axis=0)) / max_velocity, axis=1)


def speedup(widths, least_times, rate):
    """Factor in [1, MAX_SPEEDUP] on the phase rate for segments of phase `widths` (N,)
    whose least times are `least_times` (N,); see the module docstring."""
    nominal = widths / rate
    if np.all(least_times <= nominal):
        return 1.0
    free = least_times < nominal
    if not free.any():
        return 1.0
    budget = float(nominal.sum())
    if least_times.sum() >= budget:
        # A segment the arm need not move on at all allows any pace: the cap.
        fastest = nominal[free] / np.maximum(least_times[free], nominal[free] / MAX_SPEEDUP)
        return float(min(np.max(fastest), MAX_SPEEDUP))
    # total(u) = sum(max(widths * u, least_times)), the rest's duration with u seconds
    # per unit phase, grows piecewise linearly in u: solve total(u) = budget.
    # From the first kink on (below it every segment is at its least time) it is
    # strictly increasing.
    candidates = np.unique(np.append(least_times[free] / widths[free], 1.0 / rate))
    totals = np.maximum(widths[None] * candidates[:, None], least_times[None]).sum(axis=1)
    seconds_per_phase = float(np.interp(budget, totals, candidates))
    return min(1.0 / (seconds_per_phase * rate), MAX_SPEEDUP)


def horizon_phases(mean, phase, rate, max_velocity, period, steps):
    """Phases (steps,) of the next `steps` frames of the reach whose rest is the path
    `mean(phases)` -> (N, n) from `phase` to 1 at nominal `rate` (phase per second)."""
    factor = 1.0
    if phase < 1.0:
        grid = np.linspace(phase, 1.0, SEGMENTS + 1)
        factor = speedup(np.diff(grid), least_segment_times(mean(grid), max_velocity), rate)
    return np.minimum(phase + factor * rate * period * np.arange(1, steps + 1), 1.0)
