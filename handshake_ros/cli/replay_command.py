"""`handshake replay`: the whole node graph in-process on a recording, with the fake robot.

The graph, the readers and the fake robot are imported when the command runs
(cli/main.py)."""
import json
import logging
from pathlib import Path
import sys
import time

from handshake_ros.control.controller_settings import METHODS
from handshake_ros.core.atomic_files import check_can_write, staged_files
from handshake_ros.core.progress import progress_bar
from handshake_ros.ntu.file_names import SKELETON_SUFFIX
from handshake_ros.share_files import available_profiles


#: How the table names where a bag's camera pose came from.
CAMERA_POSE_TEXT = {'/tf_static': "the bag's /tf_static", 'parameters': '--params',
                    'overrides': 'the overrides'}


def add_parser(sub):
    parser = sub.add_parser(
        'replay', help='run the node graph in-process on a recording with the fake robot',
        description='Run skeleton_replay -> skeleton_ingest -> hand_predictor -> '
                    'promp_conditioner -> fake_robot in the in-process runtime (simulated '
                    'clock, messages CDR-encoded as on ROS) on an NTU .skeleton file, a '
                    'folder of them (each run on its own) or a rosbag2 bag, and print per '
                    'recording the final error, arrival and onset delays. For NTU files the '
                    "robot stands at the responder's place (profile placement); a bag's "
                    "camera pose comes from its /tf_static (a recording's has it), else "
                    'from --params.')
    parser.add_argument('--input', required=True, metavar='PATH',
                        help='.skeleton file, folder of .skeleton files, or rosbag2 bag')
    parser.add_argument('--robot', default=None,
                        help="robot profile (default: the parameters file's, pepper in the "
                             f'shipped one; shipped profiles: {", ".join(available_profiles())})')
    parser.add_argument('--method', default='promp_lstm', choices=METHODS,
                        help='controller method (default: %(default)s)')
    parser.add_argument('--params', metavar='FILE', default=None,
                        help='ros__parameters YAML (default: the shipped '
                             'config/handshake.yaml)')
    parser.add_argument('--record', metavar='OUT.mcap',
                        help='write every topic of the graph, /tf_static and wall-clock '
                             'stamps into the one mcap file OUT.mcap (never replaced; a '
                             'single recording only), for ros2 bag play, Foxglove or '
                             '--input')
    parser.add_argument('--realtime', action='store_true',
                        help='pace the simulated clock to the wall clock')
    parser.add_argument('--json', metavar='FILE',
                        help='also write the results as JSON (step latency as p50/p99 ms)')
    parser.add_argument('--show-placement', action='store_true',
                        help='print the parameters file with skeleton_ingest and '
                             'skeleton_replay set to put the robot at the responder of an '
                             'NTU file (for `ros2 launch ... params:=`) and exit')
    parser.set_defaults(run=run)


def _recordings(path):
    from handshake_ros.dataset.build import skeleton_files
    from handshake_ros.nodes.skeleton_replay import is_bag
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f'--input {path} does not exist')
    if is_bag(path) or path.suffix == SKELETON_SUFFIX:
        return [path]
    return skeleton_files(path)


def _wall_clock_pacer():
    start = time.monotonic()

    def pace(graph_time):
        delay = start + graph_time - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    return pace


def _show_placement(recordings, args):
    """The parameters file with the robot placed at the recording's responder."""
    import yaml

    from handshake_ros.nodes.skeleton_replay import is_bag
    from handshake_ros.robots.robot_profile import load_profile
    from handshake_ros.runtimes.parameters_file import default_parameters_file
    from handshake_ros.runtimes.simulation_graph import (camera_overrides, configured_robot,
                                                         recording_truth)
    if len(recordings) != 1 or is_bag(recordings[0]):
        raise ValueError('--show-placement takes one NTU .skeleton file')
    path = args.params or default_parameters_file()
    robot = args.robot or configured_robot(path)
    truth = recording_truth(recordings[0], load_profile(robot))
    parameters = yaml.safe_load(Path(path).read_text(encoding='utf-8')) or {}
    for node, values in camera_overrides(truth).items():
        parameters.setdefault(node, {}).setdefault('ros__parameters', {}).update(values)
    print(f'# {path} with the robot ({robot}) at the responder of {recordings[0]}')
    print(yaml.safe_dump(parameters, sort_keys=False).rstrip())
    return 0


def _record_path(text, recordings):
    """The --record file, checked before any work: one recording, a new .mcap file."""
    path = Path(text)
    if len(recordings) > 1:
        raise ValueError('--record takes a single recording, not a folder')
    if path.suffix != '.mcap':
        raise ValueError(f'--record {path}: the recording is one mcap file; name it *.mcap')
    if path.exists() or path.is_symlink():
        raise FileExistsError(f'--record {path}: already exists; a recording never '
                              f'overwrites, choose a new path')
    if not path.parent.is_dir():
        raise FileNotFoundError(f'--record {path}: folder {path.parent} does not exist')
    return path


def json_result(result):
    """A result dict as JSON takes it: the per-frame latencies as their summary."""
    from handshake_ros.runtimes.simulation_graph import latency_summary_ms
    out = {k: v for k, v in result.items() if k not in ('step_latency_s', 'series')}
    out['step_latency_ms'] = latency_summary_ms(result['step_latency_s'])
    return out


def _write_json(path, results):
    """Whole or not at all (core.atomic_files)."""
    text = json.dumps([json_result(r) for r in results], indent=1) + '\n'
    with staged_files(path) as (staged,):
        staged.write_text(text)


def _result_lines(path, result):
    """The table row of one recording, and what else happened to it."""
    name = Path(path).name[-34:]
    if 'final_error_m' in result:
        yield (f'{name:<34} {result["final_error_m"]:>11.4f} '
               f'{result["arrival_delay_s"]:>9.3f} {result["onset_delay_s"]:>8.3f} '
               f'{result["frames"]:>6}')
    else:
        yield (f'{name:<34} closest {result["closest_m"]:.4f} m, last '
               f'{result["final_distance_m"]:.4f} m, {result["frames"]} frames (camera '
               f'pose from {CAMERA_POSE_TEXT[result["camera_pose"]]})')
    if result['dropped']:
        yield f'  dropped frames: {result["dropped"]}'
    if 'recording' in result:
        written = result['recording']
        yield (f'recorded {written["messages"]} messages on {written["topics"]} topics '
               f'to {written["path"]} (one mcap file: ros2 bag play, Foxglove and '
               f'handshake replay --input open it)')


def run(args):
    from handshake_ros.runtimes.parameters_file import default_parameters_file
    from handshake_ros.runtimes.simulation_graph import replay_recording
    recordings = _recordings(args.input)
    if args.show_placement:
        return _show_placement(recordings, args)
    record = _record_path(args.record, recordings) if args.record else None
    json_path = Path(args.json) if args.json else None
    if json_path is not None:
        check_can_write(json_path)      # before the work, not after it
    logging.getLogger('handshake_ros.sim.fake_robot').setLevel(logging.ERROR)
    parameters = args.params or default_parameters_file()
    overrides = {'promp_conditioner': {'method': args.method}}
    results = []
    # A folder shows its progress (stderr, on a terminal); the table goes on under the bar.
    bar = progress_bar(total=len(recordings), desc='replay', unit='recording',
                       quiet=len(recordings) == 1)
    with bar:
        for path in recordings:
            result = replay_recording(path, args.robot, parameters, overrides, record=record,
                                      pace=_wall_clock_pacer() if args.realtime else None,
                                      camera_from_parameters=args.params is not None)
            if not results:     # after the first run: an input refused shows no table
                bar.write(f'{"recording":<34} {"final err m":>11} {"arrival s":>9} '
                          f'{"onset s":>8} {"frames":>6}', file=sys.stdout)
            results.append(result)
            for line in _result_lines(path, result):
                bar.write(line, file=sys.stdout)
            bar.update()
    if json_path is not None:
        _write_json(json_path, results)
        print(f'wrote {json_path}')
