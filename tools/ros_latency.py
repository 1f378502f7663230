"""Camera stamp -> arm command over DDS, on the real ROS graph (needs requirements-ros.txt).

    python tools/ros_latency.py --frames 1000 --json results/ros_latency.json

Starts fake_robot, skeleton_ingest, hand_predictor and promp_conditioner as their own
processes (console scripts, config/handshake.yaml, a private DDS domain; with
--composed the three between camera and bridge share one process, handshake_pipeline),
then skeleton_replay looping one NTU recording at its recorded rate (a synthetic handshake
unless --input names one) until --frames camera frames have gone out. A probe node in
this process hears /handshake/skeleton (stamped with the camera frame's stamp) and
/handshake/arm_command; each command is paired with the newest skeleton stamp not after
the command's own stamp. Reported per command, in ms: `published` = the command's stamp
(promp_conditioner's clock when it sent it) minus the camera stamp, and `received` = when
the probe got it (one more DDS hop, as a bridge would) minus the camera stamp. All
processes share this machine's clock.
"""
import argparse
import os
from pathlib import Path
import shlex
import sys
import tempfile
import threading
import time

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from rclpy.signals import SignalHandlerOptions

from handshake_ros.benchmarks.pipeline import synthetic_recordings
from handshake_ros.benchmarks.report import write_report
from handshake_ros.core.messages import Skeleton
from handshake_ros.nodes import topics
from handshake_ros.runtimes.node_processes import NodeProcess, ros_environment
from handshake_ros.runtimes.parameters_file import default_parameters_file
from handshake_ros.runtimes.ros_entry_points import PIPELINE
from handshake_ros.wire.backend import join_seconds, RclpyBackend
from handshake_ros.wire.converters import decode

GRAPH = ('fake_robot', 'skeleton_ingest', 'hand_predictor', 'promp_conditioner')


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--frames', type=int, default=1000,
                        help='camera frames to measure over (default: %(default)s)')
    parser.add_argument('--input', help='NTU .skeleton file to loop (default: a synthetic '
                                        'handshake)')
    parser.add_argument('--robot', default='pepper', help='robot profile (default: pepper)')
    parser.add_argument('--composed', action='store_true',
                        help='run skeleton_ingest, hand_predictor and promp_conditioner in '
                             'one process (handshake_pipeline) instead of one each')
    parser.add_argument('--json', help='write the figures here (e.g. results/ros_latency.json)')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        recording = args.input or str(synthetic_recordings(Path(folder), 2, seed=5)[0])
        result = measure(recording, args.robot, args.frames, args.composed)
    # The command as run, so that a results file says how to make it again.
    result['command'] = shlex.join(['python', 'tools/ros_latency.py',
                                    *(sys.argv[1:] if argv is None else argv)])
    write_report(result, args.json)
    return 0


def measure(recording, robot, frames, composed=False):
    env = ros_environment()
    params = default_parameters_file()
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = env['ROS_AUTOMATIC_DISCOVERY_RANGE']
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']),
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('latency_probe', context=context)
    skeleton_stamps, commands = [], []
    backend = RclpyBackend()

    def on_skeleton(message):
        skeleton_stamps.append(decode(message, topics.SKELETON.ros_type, Skeleton).stamp)

    def on_command(message):
        arrival = time.time()
        commands.append((arrival, join_seconds(message.header.stamp.sec,
                                               message.header.stamp.nanosec)))
    node.create_subscription(backend.message_class(topics.SKELETON.ros_type),
                             topics.SKELETON.name, on_skeleton, qos_profile_sensor_data)
    node.create_subscription(backend.message_class(topics.ARM_COMMAND.ros_type),
                             topics.ARM_COMMAND.name, on_command, QoSProfile(depth=100))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=_spin, args=(executor,), daemon=True)
    spinner.start()
    processes = []
    try:
        overrides = {name: {'robot': robot} for name in GRAPH}
        overrides['skeleton_ingest']['responder_recording'] = recording
        if composed:
            processes.append(NodeProcess('fake_robot', env, params, overrides['fake_robot']))
            processes.append(NodeProcess.composed(
                list(PIPELINE), env, params, {n: overrides[n] for n in PIPELINE}))
        else:
            processes += [NodeProcess(name, env, params, overrides[name]) for name in GRAPH]
        ready = {p.name: p.wait_all_ready(p.name.count('+') + 1, 300.0) for p in processes}
        if None in ready.values():
            raise RuntimeError(f'nodes did not start: {ready}')
        replay = NodeProcess('skeleton_replay', env, params, {
            'input': recording, 'robot': robot, 'loop': True, 'gap_s': 0.0,
            'exclude_body_ids': 'responder', 'wait_for_subscribers': 2,
            'wait_for_topics': '/handshake/skeleton:3,/handshake/prediction:1'})
        processes.append(replay)
        deadline = time.monotonic() + frames / 30.0 * 3 + 120.0
        while len(skeleton_stamps) < frames and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(0.5)
    finally:
        for process in processes:
            process.stop(timeout_s=5.0)
            process.finish()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    result = _figures(np.array(skeleton_stamps), commands, ready)
    result['mode'] = 'composed' if composed else 'one process per node'
    return result


def _spin(executor):
    try:
        executor.spin()
    except ExternalShutdownException:
        pass


def _figures(camera, commands, ready):
    """p50/p99 (ms) of both latencies over the commands paired with a camera frame."""
    camera = np.sort(camera)
    published, received = [], []
    for arrival, stamp in commands:
        k = np.searchsorted(camera, stamp + 1e-9) - 1
        if k >= 0:
            published.append(stamp - camera[k])
            received.append(arrival - camera[k])

    def percentiles(values):
        values = np.array(values) * 1e3
        return {'p50_ms': round(float(np.percentile(values, 50)), 2),
                'p99_ms': round(float(np.percentile(values, 99)), 2),
                'max_ms': round(float(values.max()), 2)}
    return {'frames': int(len(camera)), 'commands': len(published),
            'published': percentiles(published), 'received': percentiles(received),
            'nodes_ready_s': {name: round(seconds, 2) for name, seconds in ready.items()}}


if __name__ == '__main__':
    sys.exit(main())
