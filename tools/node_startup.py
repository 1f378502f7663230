"""Seconds from a node's process start to its `... running` line (subscriptions made),
with the shipped parameters on a private DDS domain: each console script alone, and the
launch file's graph started all at once (the nodes then share the cores).

    python tools/node_startup.py --repeats 5 --json results/node_startup.json

Needs requirements-ros.txt.
"""
import argparse
from pathlib import Path
import statistics
import sys
import tempfile

from handshake_ros.benchmarks.pipeline import synthetic_recordings
from handshake_ros.benchmarks.report import write_report
from handshake_ros.runtimes.node_processes import NodeProcess, ros_environment
from handshake_ros.runtimes.parameters_file import default_parameters_file

NODES = ('skeleton_replay', 'skeleton_ingest', 'hand_predictor', 'promp_conditioner',
         'fake_robot', 'pepper_bridge', 'elenoide_bridge')
GOAL_S = 2.0


#: What `ros2 launch handshake_ros handshake.launch.py source:=replay` starts.
LAUNCHED = ('skeleton_replay', 'skeleton_ingest', 'hand_predictor', 'promp_conditioner',
            'fake_robot')


def _parameters(name, recording):
    if name == 'skeleton_replay':
        return {'input': recording, 'wait_for_subscribers': 0}
    if name == 'pepper_bridge':     # its default mode needs naoqi_bridge_msgs (no wheel)
        return {'mode': 'joint_trajectory'}
    return None


def start_together(names, recording):
    """Ready seconds of each of `names`, all started at once."""
    env = ros_environment()
    processes = [NodeProcess(name, env, default_parameters_file(),
                             _parameters(name, recording)) for name in names]
    try:
        ready = {p.name: p.wait_ready(60.0) for p in processes}
        for process in processes:
            if ready[process.name] is None:
                raise RuntimeError(f'{process.name} did not start:\n{process.output}')
        return {name: round(seconds, 3) for name, seconds in ready.items()}
    finally:
        for process in processes:
            process.stop(timeout_s=5.0)
            process.finish()


def _summary(runs):
    return {'median_s': round(statistics.median(runs), 2), 'max_s': max(runs), 'runs_s': runs}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeats', type=int, default=5,
                        help='starts per node (default: %(default)s)')
    parser.add_argument('--nodes', nargs='+', default=list(NODES), choices=NODES,
                        help='nodes to start (default: all)')
    parser.add_argument('--json', help='write the figures here')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        recording = str(synthetic_recordings(Path(folder), 2, seed=5)[0])
        result = {'command': 'python tools/node_startup.py ' + ' '.join(sys.argv[1:]),
                  'goal_s': GOAL_S, 'alone': {}, 'launched_together': {}}
        for name in args.nodes:
            runs = [start_together([name], recording)[name] for _ in range(args.repeats)]
            result['alone'][name] = _summary(runs)
            print(f'alone: {name:<18} median {statistics.median(runs):.2f} s, max '
                  f'{max(runs):.2f} s', file=sys.stderr)
        together = [start_together(LAUNCHED, recording) for _ in range(args.repeats)]
        for name in LAUNCHED:
            runs = [run[name] for run in together]
            result['launched_together'][name] = _summary(runs)
            print(f'together: {name:<18} median {statistics.median(runs):.2f} s, max '
                  f'{max(runs):.2f} s', file=sys.stderr)
    write_report(result, args.json)
    return 0


if __name__ == '__main__':
    sys.exit(main())
