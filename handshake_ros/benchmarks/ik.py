"""Per-frame cost of the task-space IK on a reaching controller's target stream.

The targets are the hand positions of a smooth arm motion: minimum-jerk reaches between
postures around the profile's rest pose, sampled as the hand moves 1-3 cm per frame (the
speed drifts smoothly), plus 3 mm of noise, with Sigma_x = 1e-4 I m^2. The prior (its
mean a plausible posture, Sigma_y = v I with v in 0.05-0.3 rad^2) is, by `prior`:

- 'fixed' (the default): the rest pose with v = 0.15 for every frame, the same arrays;
- 'reach': one per reach, as `ReachingController` passes its goal marginal: the reach's
  final posture off by 0.1 rad (a ProMP predicts it close, not exactly), v drawn in
  0.05-0.3, the same arrays for the frames of the reach (it jumps, warm-started, between
  reaches, which a controller resetting per interaction does not do: the hard case);
- 'frame': new arrays every frame (the posture that produced the target off by a slowly
  drifting 0.1 rad, v drifting in 0.05-0.3), as when conditioning at a new phase each
  frame: no covariance repeats, so none of the solver's caching applies.

Each solve is warm-started from the previous one. A benchmark, not a test: the numbers
depend on the machine.
"""
import numpy as np

from handshake_ros.core.latency import time_call
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.robots.task_space_ik import reference_solve, TaskSpaceIk

#: Calls `time_call` makes before it starts timing.
WARMUP = 20
TARGET_VARIANCE = 1e-4
NOISE_M = 0.003
PRIORS = ('fixed', 'reach', 'frame')


def reaching_stream(kinematics, rest, frames, seed=0, prior='fixed'):
    """`frames` (target, target_cov, prior_mean, prior_cov) tuples along a smooth motion."""
    if prior not in PRIORS:
        raise ValueError(f'prior must be one of {", ".join(PRIORS)}, got {prior!r}')
    rng = np.random.default_rng(seed)
    lower, upper = kinematics.lower, kinematics.upper
    margin = 0.05 * (upper - lower)
    low, high = lower + margin, upper - margin
    phase = rng.uniform(0.0, 2 * np.pi)
    speed = 0.02 + 0.01 * np.sin(2 * np.pi * np.arange(frames) / 40.0 + phase)
    posture = np.clip(rest, low, high)
    hand = kinematics.forward(posture)
    postures, hands, goals, walked = [posture], [hand], [], 0.0
    while len(postures) < frames:
        goal = np.clip(rest + rng.uniform(-0.7, 0.7, rest.shape), low, high)
        goals.append((goal, len(postures)))
        start = posture
        for s in min_jerk(np.linspace(0.0, 1.0, 400)[1:]):
            posture = start + s * (goal - start)
            point = kinematics.forward(posture)
            walked += np.linalg.norm(point - hand)
            hand = point
            if walked >= speed[len(postures)]:
                postures.append(posture), hands.append(hand)
                walked = 0.0
                if len(postures) == frames:
                    break
    targets = np.array(hands) + rng.normal(0.0, NOISE_M, (frames, 3))
    target_cov = TARGET_VARIANCE * np.eye(3)
    eye = np.eye(rest.shape[0])
    if prior == 'frame':
        drift = rng.uniform(0.0, 2 * np.pi, (1, rest.shape[0]))
        offsets = 0.1 * np.sin(2 * np.pi * np.arange(frames)[:, None] / 90.0 + drift)
        means = np.clip(np.array(postures) + offsets, lower, upper)
        variances = 0.175 + 0.125 * np.sin(2 * np.pi * np.arange(frames) / 150.0)
        return [(targets[i], target_cov, means[i], variances[i] * eye) for i in range(frames)]
    if prior == 'fixed':
        return [(targets[i], target_cov, rest, 0.15 * eye) for i in range(frames)]
    priors = [(postures[0], 0.2 * eye)] * frames
    for goal, first in goals:
        mean = np.clip(goal + rng.normal(0.0, 0.1, goal.shape), lower, upper)
        reach = (mean, rng.uniform(0.05, 0.3) * eye)
        priors[first:] = [reach] * (frames - first)
    return [(targets[i], target_cov) + priors[i] for i in range(frames)]


def benchmark_ik(profile_name='pepper', frames=2000, seed=0, prior='fixed'):
    """p50/p99 microseconds of one warm-started `TaskSpaceIk.solve` and of the earlier
    public approach (L-BFGS-B with finite differences, on frames // 10 frames, also
    warm-started), their p50 ratio and the mean iterations per solve."""
    frames = int(frames)
    if frames < 10:
        raise ValueError(f'frames must be at least 10, got {frames}')
    profile = load_profile(profile_name)
    kinematics = profile.kinematics()
    stream = reaching_stream(kinematics, profile.rest, frames + WARMUP, seed, prior)
    ik = TaskSpaceIk(kinematics)
    inputs = iter(stream)
    iterations = []

    def solve():
        iterations.append(ik.solve(*next(inputs)).iterations)

    ours = time_call(solve, frames, warmup=WARMUP)
    reference_frames = max(1, frames // 10)
    inputs = iter(stream[:reference_frames + WARMUP])
    last = [None]

    def reference():
        last[0] = reference_solve(kinematics, *next(inputs), start=last[0])

    theirs = time_call(reference, reference_frames, warmup=WARMUP)
    return {'ik_solve': ours, 'ik_reference_lbfgsb': theirs,
            'ik_speedup_p50': round(theirs['p50_us'] / ours['p50_us'], 1),
            'ik_mean_iterations': round(float(np.mean(iterations[WARMUP:])), 2),
            'ik_p99_iterations': float(np.percentile(iterations[WARMUP:], 99))}


def main():
    for name in ('pepper', 'romeo'):
        for prior in PRIORS:
            print(name, prior, benchmark_ik(name, prior=prior))


if __name__ == '__main__':
    main()
