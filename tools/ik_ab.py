"""The task-space IK of this tree against the one of an earlier commit, alternated solve by
solve in one process, so that both see the same spells of a shared machine (whose speed
drifts by up to two from one minute to the next: a run of each, one after the other,
compares the spells rather than the code):

    python tools/ik_ab.py --against HEAD~1 --json /tmp/ik_ab.json

Streams: `controller`, the solves a ReachingController makes on the bench's synthetic
handshakes (bounded by the reachable set, mostly out of reach), and `fixed`, the Pepper
stream of `handshake bench`'s ik_solve_pepper (benchmarks/ik.py). Also reports whether
the two give the same solutions, bit for bit. The earlier solver is read with
`git show` and imports the rest of this tree, so the commits must agree on its
neighbours' interfaces.
"""
import argparse
import importlib.util
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

from handshake_ros.benchmarks.ik import reaching_stream
from handshake_ros.benchmarks.pipeline import (controller_settings, frame_stream,
                                               ReachingPipeline, run_pipeline,
                                               single_threaded, skeleton_episodes,
                                               synthetic_recordings)
from handshake_ros.benchmarks.report import write_report
from handshake_ros.core.promp import ProMP
from handshake_ros.learning.hand_predictor import load_predictor
from handshake_ros.robots import task_space_ik
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE, PROMP_FILE

MODULE = 'handshake_ros/robots/task_space_ik.py'
ROOT = Path(__file__).resolve().parents[1]


def earlier_module(revision, folder):
    """task_space_ik as it was at `revision`, imported under another name."""
    try:
        source = subprocess.run(['git', 'show', f'{revision}:{MODULE}'], cwd=ROOT,
                                check=True, capture_output=True, text=True).stdout
    except subprocess.CalledProcessError as error:
        raise SystemExit(f'ik_ab: git show {revision}:{MODULE}: '
                         f'{error.stderr.strip()}') from None
    path = Path(folder) / 'task_space_ik_earlier.py'
    path.write_text(source)
    spec = importlib.util.spec_from_file_location('task_space_ik_earlier', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def controller_solves(frames, folder):
    """(args, kwargs, new interaction) of each solve a ReachingController makes on
    `frames` frames of the bench's synthetic handshakes."""
    model_dir = default_model_dir()
    model = load_predictor(model_dir / PREDICTOR_FILE)
    promp = ProMP.load(model_dir / PROMP_FILE)
    profile = load_profile('pepper')
    episodes = skeleton_episodes(synthetic_recordings(folder), profile, None)
    solves, solve = [], task_space_ik.TaskSpaceIk.solve

    def recorded(ik, *args, **kwargs):
        solves.append((args, kwargs, ik._last is None))
        return solve(ik, *args, **kwargs)

    task_space_ik.TaskSpaceIk.solve = recorded
    try:
        run_pipeline(ReachingPipeline(model, promp, profile, controller_settings(profile)),
                     frame_stream(episodes, frames), profile)
    finally:
        task_space_ik.TaskSpaceIk.solve = solve
    return solves, 8     # ControllerSettings.ik_iterations


def fixed_solves(frames):
    profile = load_profile('pepper')
    stream = reaching_stream(profile.kinematics(), profile.rest, frames, 0, 'fixed')
    return [(args, {}, False) for args in stream], 30


def alternate(solves, iterations, earlier):
    """Per-solve microseconds of the earlier and this tree's solver, alternated, and
    whether every solution agrees bit for bit."""
    kinematics = load_profile('pepper').kinematics()
    solvers = (earlier.TaskSpaceIk(kinematics, max_iterations=iterations),
               task_space_ik.TaskSpaceIk(kinematics, max_iterations=iterations))
    times, same, clock = ([], []), True, time.perf_counter_ns
    for index, (args, kwargs, new) in enumerate(solves):
        # Each goes first every other solve: the second call of a pair finds the caches
        # warm (measured: an A/A run gave the second 2-4 % lower p50 and up to 10 % p99).
        solutions = [None, None]
        for k in ((0, 1) if index % 2 == 0 else (1, 0)):
            if new:
                solvers[k].reset()
            start = clock()
            solutions[k] = solvers[k].solve(*args, **kwargs)
            times[k].append(clock() - start)
        same = same and all(np.array_equal(getattr(solutions[0], name),
                                           getattr(solutions[1], name))
                            for name in ('joints', 'position'))
    figures = {}
    for name, spent in zip(('earlier', 'this'), times):
        spent = np.array(spent) / 1000.0
        figures[name] = {'p50_us': round(float(np.median(spent)), 1),
                         'p99_us': round(float(np.percentile(spent, 99)), 1)}
    figures['p50_ratio'] = round(figures['this']['p50_us'] / figures['earlier']['p50_us'], 3)
    figures['p99_ratio'] = round(figures['this']['p99_us'] / figures['earlier']['p99_us'], 3)
    figures['same_solutions'] = bool(same)
    return figures


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--against', default='HEAD~1',
                        help='git revision of the earlier solver (default: %(default)s)')
    parser.add_argument('--frames', type=int, default=3000,
                        help='bench frames for the controller stream, solves for the fixed '
                             'one (default: %(default)s)')
    parser.add_argument('--repeats', type=int, default=3,
                        help='alternated passes over each stream (default: %(default)s)')
    parser.add_argument('--json', help='write the figures here')
    args = parser.parse_args(argv)
    if args.frames < 100 or args.repeats < 1:
        parser.error('--frames must be >= 100 and --repeats >= 1')
    with tempfile.TemporaryDirectory() as folder, single_threaded():
        earlier = earlier_module(args.against, folder)
        recordings = Path(folder) / 'recordings'
        streams = {'controller': controller_solves(args.frames, recordings),
                   'fixed': fixed_solves(args.frames)}
        result = {'against': args.against, 'frames': args.frames,
                  'streams': {name: [alternate(solves, iterations, earlier)
                                     for _ in range(args.repeats)]
                              for name, (solves, iterations) in streams.items()}}
    for name, passes in result['streams'].items():
        print(f'{name}: p50 this/earlier ' + ', '.join(f'{p["p50_ratio"]:.3f}' for p in passes)
              + '; p99 ' + ', '.join(f'{p["p99_ratio"]:.3f}' for p in passes)
              + f'; same solutions: {all(p["same_solutions"] for p in passes)}',
              file=sys.stderr)
    write_report(result, args.json)
    return 0


if __name__ == '__main__':
    sys.exit(main())
