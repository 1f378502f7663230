"""Our ProMP beside movement_primitives' (DFKI; PyPI movement-primitives), same task and
process: fit, mean trajectory and joint-space conditioning, p50/p99 of each and the ratios.

The task is made identical where the libraries allow it: 4 DoF, 200 demos x 40 steps,
8 RBFs per DoF with movement_primitives' own basis (centres on linspace(0, 1, 8), width
-1 / (8 K^2 ln 0.7), normalised; ours is built with that width and is the same to 1e-16),
the same DoF-major weight layout. The fits are different estimators (ours: per-demo ridge
least squares and the sample covariance; theirs: EM on a hierarchical model), so their
results are only compared loosely (`fit_mean_trajectory_max_abs`). The mean trajectory and
the conditioning run on one and the same weight distribution (ours, fitted, handed to
movement_primitives), at the same phases, values and observation noise (theirs gets our
OBSERVATION_FLOOR added, which ours adds inside), so their results must agree to
round-off: see `AGREEMENT_TOLERANCE`. The two sides run in alternating blocks of calls, so
both see the same load on a shared machine (`time_pair`).

movement_primitives is a bench and test dependency only; without it the benchmark returns
{'skipped': reason}. `python -m handshake_ros.benchmarks.promp_peer` prints the figures.
"""
import argparse
from importlib import metadata
import json
import sys
import time

import numpy as np

from handshake_ros.benchmarks.promp import synthetic_demos
from handshake_ros.core.promp import OBSERVATION_FLOOR, ProMP
from handshake_ros.core.rbf_basis import RbfBasis

PEER = 'movement_primitives'
PEER_REQUIREMENT = 'movement-primitives==0.9.1'
DOF, DEMOS, STEPS, BASIS_COUNT = 4, 200, 40, 8
#: movement_primitives' RBF width for K bases (its `overlap` 0.7), as a variance.
PEER_WIDTH = -1.0 / (8.0 * BASIS_COUNT ** 2 * np.log(0.7))
#: Joint-space observation variance (rad^2): the controller's current-state observation,
#: one variance for every joint (ControllerSettings.state_variance).
OBSERVATION_VARIANCE = 1e-4
#: Most the two sides' conditioned mean trajectories (rad) or weight covariances may
#: differ. Both evaluate the same closed-form Gaussian conditioning in float64 on a
#: 32-dim weight vector (theirs with inv and C - K H C, ours with a Cholesky solve and the
#: Joseph form): round-off amplified by the condition number of the 4x4 innovation
#: matrix (< 1e4 here) stays below ~1e-12; measured ~1e-16. 1e-9 leaves margin and is
#: still a million times below anything a joint could resolve.
AGREEMENT_TOLERANCE = 1e-9
#: Distinct (phase, value) observations the conditioning cycles through.
_OBSERVATIONS = 64


def _peer_class():
    """movement_primitives' ProMP class, or None when it is not installed."""
    try:
        from movement_primitives.promp import ProMP as PeerProMP
    except ImportError:
        return None
    return PeerProMP


def _percentiles(samples_ns):
    samples = np.asarray(samples_ns, dtype=float)
    return {'p50_us': round(float(np.median(samples)) / 1e3, 2),
            'p99_us': round(float(np.percentile(samples, 99)) / 1e3, 2),
            'repeats': len(samples)}


def time_pair(ours, peer, repeats, warmup=20, block=50):
    """Latency of ours(i) and peer(i) in microseconds, in alternating blocks of `block`
    calls (ours, then peer, on the same i), so that a busy spell of a shared machine hits
    both sides alike while each runs warm, as a benchmark of it alone would; the
    percentiles of `core.latency.time_call`. {'ours': {p50_us, p99_us, repeats}, 'theirs':
    ..., 'speedup_p50': theirs / ours, 'speedup_p99': ...}.

    Alternating single calls instead would time each side with the other's data in the
    caches: that slowed ours by ~40 % and theirs by ~15 % here, a cost of the benchmark
    rather than of either library.
    """
    for index in range(warmup):
        ours(index)
        peer(index)
    samples = np.empty((2, repeats))
    clock = time.perf_counter_ns
    for first in range(0, repeats, block):
        indices = range(first, min(first + block, repeats))
        for side, call in enumerate((ours, peer)):
            row = samples[side]
            for index in indices:
                start = clock()
                call(index)
                row[index] = clock() - start
    result = {'ours': _percentiles(samples[0]), 'theirs': _percentiles(samples[1])}
    for stat in ('p50_us', 'p99_us'):
        result[f'speedup_{stat[:3]}'] = round(result['theirs'][stat] / result['ours'][stat], 2)
    return result


def _task(seed):
    """The demos, our fitted ProMP, the observations and their noise, shared by both."""
    rng = np.random.default_rng(seed)
    demos = synthetic_demos(rng, count=DEMOS, dof=DOF, frames=(STEPS, STEPS))
    promp = ProMP.fit(demos, RbfBasis(BASIS_COUNT, PEER_WIDTH), steps=STEPS)
    phases = rng.uniform(0.0, 1.0, _OBSERVATIONS)
    values = promp.mean(phases) + rng.normal(scale=0.05, size=(_OBSERVATIONS, DOF))
    spread = rng.normal(scale=1e-2, size=(DOF, DOF))
    full_cov = spread @ spread.T + OBSERVATION_VARIANCE * np.eye(DOF)
    return demos, promp, phases.tolist(), values, full_cov


def benchmark_promp_peer(repeats=2000, fit_repeats=5, seed=0):
    """Both libraries on the task above: {'peer', 'task' (in words), 'settings',
    'operations': {name: time_pair(...)}, 'conditioning_speedup_p50' (that of 'condition'),
    'agreement'}, or {'skipped': reason} without movement_primitives.

    Operations: 'fit_200x40' (fit_repeats times: theirs takes about a second),
    'mean_trajectory_100', 'condition' (one via-point, one variance for all DoFs: the
    controller's current state),
    'condition_full_cov' (one via-point, a full (D, D) covariance: an IK solution's) and
    'condition_two_via_points' (both at once, as the controller conditions every frame;
    theirs one after the other, which is how its via_points does it).
    """
    peer_class = _peer_class()
    if peer_class is None:
        return {'skipped': f'{PEER} is not installed (pip install "{PEER_REQUIREMENT}")'}
    demos, promp, phases, values, full_cov = _task(seed)
    peer = peer_class(DOF, BASIS_COUNT).from_weight_distribution(promp.mean_w.copy(),
                                                                 promp.cov_w.copy())
    variance = OBSERVATION_VARIANCE
    floor = OBSERVATION_FLOOR * np.eye(DOF)
    peer_diagonal, peer_full = variance * np.eye(DOF) + floor, full_cov + floor
    grid = np.linspace(0.0, 1.0, 100)
    times = np.linspace(0.0, 1.0, STEPS)

    def observation(index):
        index %= _OBSERVATIONS
        return phases[index], values[index]

    def ours_condition(cov):
        return lambda index: promp.condition(*observation(index), cov)

    def peer_condition(cov):
        def call(index):
            phase, value = observation(index)
            return peer.condition_position(value, cov, t=phase)
        return call

    def ours_two(index):
        phase, value = observation(index)
        return promp.condition_many([(1.0, values[-1], full_cov), (phase, value, variance)])

    def peer_two(index):
        phase, value = observation(index)
        goal = peer.condition_position(values[-1], peer_full, t=1.0)
        return goal.condition_position(value, peer_diagonal, t=phase)

    def ours_fit(_):
        return ProMP.fit(demos, promp.basis, steps=STEPS)

    def peer_fit(_):
        model = peer_class(DOF, BASIS_COUNT)
        model.imitate(np.tile(times, (DEMOS, 1)), np.stack(demos))
        return model

    operations = {
        'fit_200x40': time_pair(ours_fit, peer_fit, fit_repeats, warmup=1, block=1),
        'mean_trajectory_100': time_pair(lambda _: promp.mean_trajectory(100),
                                         lambda _: peer.mean_trajectory(grid), repeats),
        'condition': time_pair(ours_condition(variance), peer_condition(peer_diagonal),
                               repeats),
        'condition_full_cov': time_pair(ours_condition(full_cov), peer_condition(peer_full),
                                        repeats),
        'condition_two_via_points': time_pair(ours_two, peer_two, repeats),
    }
    agreement = _agreement(promp, peer, ours_condition, peer_condition, ours_two, peer_two,
                           (variance, peer_diagonal), (full_cov, peer_full), grid)
    agreement['fit_mean_trajectory_max_abs'] = float(np.abs(
        ours_fit(0).mean_trajectory(STEPS) - peer_fit(0).mean_trajectory(times)).max())
    return {'peer': f'{PEER} {metadata.version("movement-primitives")}',
            'task': f'{DOF} DoF, {DEMOS} demos x {STEPS} steps, {BASIS_COUNT} RBFs per DoF',
            'settings': {'dof': DOF, 'demos': DEMOS, 'steps': STEPS, 'basis_count': BASIS_COUNT,
                         'basis_width': PEER_WIDTH,
                         'observation_variance': OBSERVATION_VARIANCE,
                         'observations': _OBSERVATIONS},
            'operations': operations,
            'conditioning_speedup_p50': operations['condition']['speedup_p50'],
            'agreement': agreement}


def _agreement(promp, peer, ours_condition, peer_condition, ours_two, peer_two,
               diagonal, full, grid):
    """Largest differences of the two sides' results over every observation used."""
    def difference(ours, theirs):
        return (float(np.abs(ours.mean_trajectory(100) - theirs.mean_trajectory(grid)).max()),
                float(np.abs(ours.cov_w - theirs.weight_cov).max()))

    pairs = [(ours_condition(ours_cov), peer_condition(peer_cov))
             for ours_cov, peer_cov in (diagonal, full)] + [(ours_two, peer_two)]
    means, covs = zip(*(difference(ours(index), theirs(index)) for ours, theirs in pairs
                        for index in range(_OBSERVATIONS)))
    result = {'condition_mean_max_abs': max(means), 'condition_cov_max_abs': max(covs),
              'mean_trajectory_max_abs': float(np.abs(
                  promp.mean_trajectory(100) - peer.mean_trajectory(grid)).max()),
              'tolerance': AGREEMENT_TOLERANCE}
    result['agree'] = max(result['condition_mean_max_abs'], result['condition_cov_max_abs'],
                          result['mean_trajectory_max_abs']) <= AGREEMENT_TOLERANCE
    return result


def _table(report):
    lines = [f'ProMP: ours vs {report["peer"]} (microseconds; speed-up = theirs / ours)',
             f'{"case":26s} {"ours p50":>9s} {"p99":>9s} {"theirs p50":>11s} {"p99":>9s} '
             f'{"x p50":>7s} {"x p99":>7s}']
    for name, case in report['operations'].items():
        ours, peer = case['ours'], case['theirs']
        lines.append(f'{name:26s} {ours["p50_us"]:9.1f} {ours["p99_us"]:9.1f} '
                     f'{peer["p50_us"]:11.1f} {peer["p99_us"]:9.1f} '
                     f'{case["speedup_p50"]:7.2f} {case["speedup_p99"]:7.2f}')
    agreement = report['agreement']
    lines.append(f'agreement: conditioned mean {agreement["condition_mean_max_abs"]:.1e} rad, '
                 f'covariance {agreement["condition_cov_max_abs"]:.1e}, mean trajectory '
                 f'{agreement["mean_trajectory_max_abs"]:.1e} (tolerance '
                 f'{agreement["tolerance"]:.0e}: {"agree" if agreement["agree"] else "DIFFER"}'
                 f'); fits (different estimators) {agreement["fit_mean_trajectory_max_abs"]:.1e}'
                 ' rad apart')
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m handshake_ros.benchmarks.promp_peer',
        description=f'Our ProMP against {PEER} on the same task, in this process.')
    parser.add_argument('--repeats', type=int, default=2000,
                        help='timed calls per case and side (default: %(default)s)')
    parser.add_argument('--fit-repeats', type=int, default=5,
                        help='timed fits per side (theirs takes about a second; default: '
                             '%(default)s)')
    parser.add_argument('--json', metavar='FILE', help='also write the report as JSON')
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.fit_repeats < 1:
        parser.error('--repeats and --fit-repeats must be >= 1')
    report = benchmark_promp_peer(args.repeats, args.fit_repeats)
    if args.json:
        with open(args.json, 'w') as stream:
            json.dump(report, stream, indent=2)
            stream.write('\n')
    if 'skipped' in report:
        print(f'skipped: {report["skipped"]}', file=sys.stderr)
        return 0
    print(_table(report))
    return 0


if __name__ == '__main__':
    sys.exit(main())
