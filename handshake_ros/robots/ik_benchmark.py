"""Per-frame cost of the task-space IK on a reaching controller's target stream.

The targets are the hand positions of a smooth arm motion (minimum-jerk moves between
postures around the profile's rest pose), spaced 1-3 cm apart along the path, plus 3 mm
of noise; Sigma_x = 1e-4 I m^2. The prior mean is the posture that produced the target
off by a slowly drifting 0.1 rad (a ProMP's prediction is close, not exact) and the
prior covariance a new isotropic array every frame whose variance drifts within
0.05-0.3 rad^2 (as a ProMP marginal at a new phase). Each solve is warm-started from the
previous one. A benchmark, not a test: the numbers depend on the machine.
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


def reaching_stream(kinematics, rest, lower, upper, frames, seed=0):
    """`frames` (target, target_cov, prior_mean, prior_cov) tuples along a smooth motion."""
    rng = np.random.default_rng(seed)
    margin = 0.05 * (upper - lower)
    low, high = lower + margin, upper - margin
    postures, hands = [], []
    walked, spacing = 0.0, rng.uniform(0.01, 0.03)
    posture = np.clip(rest, low, high)
    hand = kinematics.forward(posture)
    postures.append(posture), hands.append(hand)
    while len(postures) < frames:
        goal = np.clip(rest + rng.uniform(-0.7, 0.7, rest.shape), low, high)
        start = posture
        for s in min_jerk(np.linspace(0.0, 1.0, 400)[1:]):
            posture = start + s * (goal - start)
            point = kinematics.forward(posture)
            walked += np.linalg.norm(point - hand)
            hand = point
            if walked >= spacing:
                postures.append(posture), hands.append(hand)
                walked, spacing = 0.0, rng.uniform(0.01, 0.03)
                if len(postures) == frames:
                    break
    steps = np.arange(frames)[:, None]
    phase = rng.uniform(0.0, 2 * np.pi, (1, rest.shape[0]))
    offsets = 0.1 * np.sin(2 * np.pi * steps / 90.0 + phase)
    variances = 0.175 + 0.125 * np.sin(2 * np.pi * np.arange(frames) / 150.0)
    target_cov = TARGET_VARIANCE * np.eye(3)
    targets = np.array(hands) + rng.normal(0.0, NOISE_M, (frames, 3))
    means = np.clip(np.array(postures) + offsets, lower, upper)
    return [(targets[i], target_cov, means[i], variances[i] * np.eye(rest.shape[0]))
            for i in range(frames)]


def benchmark_ik(profile_name='pepper', frames=2000, seed=0):
    """p50/p99 microseconds of one warm-started `TaskSpaceIk.solve` and of the earlier
    public approach (L-BFGS-B with finite differences, on frames // 10 frames, also
    warm-started), their p50 ratio and the mean LM iterations per solve."""
    frames = int(frames)
    if frames < 10:
        raise ValueError(f'frames must be at least 10, got {frames}')
    profile = load_profile(profile_name)
    kinematics = profile.kinematics()
    stream = reaching_stream(kinematics, profile.rest, kinematics.lower, kinematics.upper,
                             frames + WARMUP, seed)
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
            'ik_mean_iterations': round(float(np.mean(iterations[WARMUP:])), 2)}


def main():
    for name in ('pepper', 'romeo'):
        print(name, benchmark_ik(name))


if __name__ == '__main__':
    main()
