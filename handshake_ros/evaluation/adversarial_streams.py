"""Hostile skeleton streams through the reaching step and the command guard: a property run.

A careful user and an attacker send what no tracker should: joints far away or inside
the robot, NaN and inf, 1e300, glitches of metres, a hand that flicks between two
points every frame, stamps that repeat, jump or go back. Whatever comes in, nothing
unsafe may come out. Each stream (one of `KINDS`, seeded) starts from a real-looking
partner (a synthetic handshake, as /handshake/skeleton delivers it in the robot base
frame) and is abused from its first frame on.

Per frame it goes where the nodes send it: `LivePrediction` (hand_predictor), then
`ReachingController.step` (promp_conditioner), whose command, stamped, goes to a
`CommandGuard` (every bridge and the fake robot) ticked at the profile's control rate;
the guard's setpoint is the arm's next state (an ideal arm). Counted per stream:
exceptions (a node would lose the frame or die), non-finite values in the controller's
commands or the guard's setpoints, and for each of the two positions outside the joint
limits and steps faster than the velocity limits (a command along its own times from
the posture it starts from; a setpoint against the one before, over the tick).

The short form runs in the test suite; the long form is this command:
`python -m handshake_ros.evaluation.adversarial_streams --streams 2000`.
"""
import argparse
import json
from pathlib import Path
import tempfile

import numpy as np

from handshake_ros.benchmarks.pipeline import (controller_settings, skeleton_episodes,
                                               synthetic_recordings)
from handshake_ros.control.command_guard import CommandGuard
from handshake_ros.control.live_prediction import LivePrediction
from handshake_ros.control.reaching_controller import ReachingController
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.progress import progress_bar
from handshake_ros.core.promp import ProMP
from handshake_ros.learning.hand_predictor import load_predictor
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE, PROMP_FILE

HAND = UPPER['HandRight']
KINDS = ('far_random', 'glitches', 'non_finite', 'huge', 'held_anywhere', 'flicker',
         'bad_stamps')
#: The guard's staleness limit, as the bridges' default.
STALE_AFTER_S = 0.2
#: Slack for float rounding in the limit checks (rad).
SLACK = 1e-9
#: What must never happen, counted per stream.
FAILURES = ('exceptions', 'non_finite', 'command_outside', 'command_too_fast',
            'setpoint_outside', 'setpoint_too_fast')


def abuse(kind, stamps, joints, rng):
    """One hostile stream (stamps (T,), joints (T, 15, 3)) made from a plausible one."""
    stamps, joints = np.array(stamps, dtype=float), np.array(joints, dtype=float)
    count = len(stamps)
    frames = rng.random(count) < 0.3
    if kind == 'far_random':
        joints = rng.uniform(-5.0, 5.0, joints.shape)
    elif kind == 'glitches':
        joints[frames] += rng.normal(0.0, 1.0, (int(frames.sum()), 15, 3))
        joints[rng.integers(count):] += rng.uniform(-2.0, 2.0, 3)      # a teleport
    elif kind == 'non_finite':
        bad = rng.choice([np.nan, np.inf, -np.inf], size=joints.shape)
        which = frames[:, None, None] & (rng.random(joints.shape) < 0.5)
        joints[which] = bad[which]
    elif kind == 'huge':
        scale = 10.0 ** rng.uniform(3, 300, (int(frames.sum()), 1, 1))
        joints[frames] *= scale * rng.choice([-1.0, 1.0], size=scale.shape)
    elif kind == 'held_anywhere':
        # Still hands anywhere: behind the robot, inside it, far above, in reach.
        joints[:, HAND] = rng.uniform([-1.0, -1.5, -1.0], [1.5, 1.5, 2.0])
        joints += rng.normal(0.0, 0.002, joints.shape)
    elif kind == 'flicker':
        a, b = rng.uniform(-1.0, 1.5, (2, 3))
        joints[:, HAND] = np.where((np.arange(count) % 2 == 0)[:, None], a, b)
    elif kind == 'bad_stamps':
        steps = rng.choice([0.0, 1 / 30, -0.5, 2.0, 1e-6, 1 / 30, 1 / 30], size=count)
        stamps = stamps[0] + np.cumsum(steps)
    else:
        raise ValueError(f'unknown stream kind {kind!r}; kinds: {list(KINDS)}')
    return stamps, joints


def _command_violations(command, stamp, profile):
    """Non-finite values, positions outside the limits, and steps faster than the
    limits along the command's own times from its start (the posture it starts from,
    at the frame's stamp)."""
    horizon = np.asarray(command.horizon, dtype=float)
    times = np.asarray(command.times, dtype=float) - stamp
    start = np.asarray(command.start, dtype=float)
    if not (np.isfinite(horizon).all() and np.isfinite(times).all()
            and np.isfinite(start).all()):
        return 1, 0, 0
    outside = int(np.any(horizon < profile.lower - SLACK) or
                  np.any(horizon > profile.upper + SLACK))
    path = np.vstack([start[None], horizon])
    elapsed = np.diff(np.concatenate([[0.0], times]))[:, None]
    fast = int(np.any(np.abs(np.diff(path, axis=0))
                      > profile.max_velocity * elapsed * (1 + 1e-6) + SLACK))
    return 0, outside, fast


def run_stream(stamps, joints, profile, model, promp):
    """Counts of commands, setpoints and each of FAILURES over one stream."""
    settings = controller_settings(profile)
    live = LivePrediction(model, settings.alpha, settings.tau, settings.onset_distance)
    controller = ReachingController(profile, promp, profile.kinematics(), settings)
    guard = CommandGuard(profile.joints, profile.lower, profile.upper, profile.max_velocity,
                         STALE_AFTER_S)
    period = 1.0 / profile.control_rate
    counts = dict.fromkeys(('commands', 'setpoints', *FAILURES), 0)
    state, last_tick = profile.rest.astype(float), None
    for stamp, frame in zip(stamps, joints):
        try:
            predicted, _ = live.step(stamp, frame)
            tracked = frame[HAND]
            if np.array_equal(predicted, tracked):      # as promp_conditioner
                predicted = None
            command = controller.step(stamp, predicted, tracked, state, frame)
        except Exception:   # noqa: BLE001 -- any exception is what this run counts
            counts['exceptions'] += 1
            continue
        counts['commands'] += 1
        for key, value in zip(('non_finite', 'command_outside', 'command_too_fast'),
                              _command_violations(command, stamp, profile)):
            counts[key] += value
        guard.accept(command.trajectory(stamp, stamp), stamp)
        # The guard ticks a control period after the frame, on its own clock: after a
        # stamp that went back its time still runs forward.
        now = stamp + period if last_tick is None else max(stamp + period,
                                                           last_tick + period)
        setpoint = guard.setpoint(now, state, period)
        if setpoint is None:
            continue
        counts['setpoints'] += 1
        dt = period if last_tick is None else now - last_tick
        if not np.isfinite(setpoint).all():
            counts['non_finite'] += 1
            continue
        counts['setpoint_outside'] += int(np.any(setpoint < profile.lower - SLACK) or
                                          np.any(setpoint > profile.upper + SLACK))
        counts['setpoint_too_fast'] += int(np.any(
            np.abs(setpoint - state) > profile.max_velocity * dt * (1 + 1e-6) + SLACK))
        state, last_tick = setpoint, now
    return counts


def property_run(robots, streams, frames=None, seed=0, model_dir=None, quiet=True):
    """{robot: {kind: summed counts}} over `streams` hostile streams per robot."""
    model_dir = Path(model_dir) if model_dir else default_model_dir()
    model = load_predictor(model_dir / PREDICTOR_FILE)
    promp = ProMP.load(model_dir / PROMP_FILE)
    rng = np.random.default_rng(seed)
    results = {}
    with tempfile.TemporaryDirectory() as folder:
        paths = synthetic_recordings(Path(folder), count=2, seed=seed + 1)
        for robot in robots:
            profile = load_profile(robot)
            bases = skeleton_episodes(paths, profile)
            totals = {kind: None for kind in KINDS}
            for index in progress_bar(range(streams), desc=robot, unit='stream', quiet=quiet):
                kind = KINDS[index % len(KINDS)]
                stamps, joints = bases[index % len(bases)]
                if frames:
                    stamps, joints = stamps[:frames], joints[:frames]
                counts = run_stream(*abuse(kind, stamps, joints, rng), profile, model, promp)
                totals[kind] = counts if totals[kind] is None else {
                    k: totals[kind][k] + v for k, v in counts.items()}
            results[robot] = {kind: counts for kind, counts in totals.items() if counts}
    return results


def failures(results):
    """Sum of exceptions, non-finite values and limit violations over every stream."""
    return sum(counts[key] for kinds in results.values() for counts in kinds.values()
               for key in FAILURES)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--streams', type=int, default=2000,
                        help='hostile streams per robot (default: %(default)s)')
    parser.add_argument('--frames', type=int, default=0,
                        help='frames per stream; 0: the whole handshake (default)')
    parser.add_argument('--robot', action='append', metavar='NAME',
                        help='robot profile (repeatable; default: pepper and elenoide)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--models', metavar='DIR', help='trained models (default: shipped)')
    parser.add_argument('--json', metavar='FILE', help='also write the counts as JSON')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    args = parser.parse_args(argv)
    if args.streams < 1 or args.frames < 0:
        parser.error('--streams must be >= 1 and --frames >= 0')
    results = property_run(args.robot or ['pepper', 'elenoide'], args.streams, args.frames,
                           args.seed, args.models, args.quiet)
    for robot, kinds in results.items():
        for kind, c in kinds.items():
            print(f'{robot:9s} {kind:14s} commands {c["commands"]:6d} setpoints '
                  f'{c["setpoints"]:6d}  ' + ' '.join(f'{k} {c[k]}' for k in FAILURES))
    total = failures(results)
    print(f'{args.streams} streams per robot: {total} failures')
    if args.json:
        Path(args.json).write_text(json.dumps({'streams_per_robot': args.streams,
                                               'frames': args.frames, 'seed': args.seed,
                                               'failures': total, 'robots': results},
                                              indent=1) + '\n')
    return 1 if total else 0


if __name__ == '__main__':
    raise SystemExit(main())
