"""Timing of the ProMP hot paths against their budgets (below; the README reports them).

Budgets: fit of 200 demos x 4 DoF < 5 ms, one condition (D=4, K=8) < 30 us,
mean_trajectory(100) < 10 us. A benchmark, not a test: the numbers depend on the machine.
`benchmarks/promp_peer.py` times the same operations beside movement_primitives'.
"""
import itertools

import numpy as np

from handshake_ros.core.latency import time_call
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.core.promp import ProMP
from handshake_ros.core.rbf_basis import BASIS_PRESETS


def synthetic_demos(rng, count=200, dof=4, frames=(30, 50)):
    """Smooth reaching-like joint trajectories: a minimum-jerk move plus a slow wave."""
    demos = []
    for _ in range(count):
        t = np.linspace(0.0, 1.0, rng.integers(frames[0], frames[1] + 1))[:, None]
        start, amplitude, wave, shift = rng.normal(size=(4, dof))
        demos.append(start + amplitude * min_jerk(t) + 0.1 * wave * np.sin(3.0 * t + shift))
    return demos


def benchmark_promp(repeats=2000, seed=0):
    """Median and p99 microseconds of each hot path: {case: {p50_us, p99_us, repeats}}.

    The fit runs repeats // 20 times (at least 1): about a millisecond each. 'condition' uses
    per-DoF variances (the current joint state), 'condition_full_cov' a full (D, D) matrix
    (an IK solution's Laplace covariance), both at a phase and value that change every call.
    'conditioned_mean_two' is what the controller computes every frame: the posterior mean
    given the goal at phase 1 (full covariance) and the current state (one variance).
    """
    rng = np.random.default_rng(seed)
    demos = synthetic_demos(rng)
    promp = ProMP.fit(demos, BASIS_PRESETS['k8'])
    phases = itertools.cycle(rng.uniform(0.0, 1.0, 64).tolist())
    values = promp.mean_trajectory(64) + rng.normal(scale=0.05, size=(64, promp.dof))
    variances = np.full(promp.dof, 1e-4)
    spread = rng.normal(scale=1e-2, size=(promp.dof, promp.dof))
    full_cov = spread @ spread.T + 1e-4 * np.eye(promp.dof)

    def condition(cov):
        phase = next(phases)
        return promp.condition(phase, values[int(phase * 63)], cov)

    def conditioned_mean():
        phase = next(phases)
        return promp.conditioned_mean([(1.0, values[-1], full_cov),
                                       (phase, values[int(phase * 63)], 1e-4)])

    return {
        'fit_200x4': time_call(lambda: ProMP.fit(demos, promp.basis), max(1, repeats // 20)),
        'condition': time_call(lambda: condition(variances), repeats),
        'condition_full_cov': time_call(lambda: condition(full_cov), repeats),
        'conditioned_mean_two': time_call(conditioned_mean, repeats),
        'mean_trajectory_100': time_call(lambda: promp.mean_trajectory(100), repeats),
    }
