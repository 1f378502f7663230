"""The composed mode as a real ROS 2 process: `handshake_pipeline` runs several nodes on
one executor (ros_runtime.run_nodes). Its own module, so that no other graph of the
real-ROS tier is running beside it (test_ros_processes keeps two graphs up for its
module)."""
import signal
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')

from test_ros_processes import (command_lag_s, final_error, FINISHED, Graph,  # noqa: E402
                                LAUNCH_REPLAY_OVERRIDES, positions, RELIABLE, REPLAY_S,
                                START_S, values, within_limits)

from handshake_ros.nodes import topics  # noqa: E402
from handshake_ros.robots.robot_profile import load_profile  # noqa: E402
from handshake_ros.runtimes.node_processes import NodeProcess, ros_environment  # noqa: E402
from handshake_ros.runtimes.parameters_file import default_parameters_file  # noqa: E402


def test_the_composed_pipeline_runs_three_nodes_in_one_process(recording):
    """handshake_pipeline: skeleton_ingest, hand_predictor and promp_conditioner on one
    executor drive the fake robot as the three processes do, and stop on SIGINT."""
    graph = Graph()
    try:
        graph.start('fake_robot', robot='pepper')
        names = ['skeleton_ingest', 'hand_predictor', 'promp_conditioner']
        pipeline = NodeProcess.composed(names, graph.env, default_parameters_file(), {
            name: {'robot': 'pepper'} for name in names} | {
            'skeleton_ingest': {'robot': 'pepper', 'responder_recording': str(recording)}})
        graph.nodes['pipeline'] = pipeline
        graph.probe.listen(topics.ARM_COMMAND, RELIABLE)
        graph.probe.listen(topics.JOINT_STATES)
        graph.probe.listen(topics.SKELETON)
        assert graph.nodes['fake_robot'].wait_ready(START_S) is not None
        assert pipeline.wait_all_ready(3, START_S) is not None, pipeline.output
        graph.probe.wait_matched({name: 1 for name in graph.probe.subscriptions})
        replay = graph.start('skeleton_replay', input=str(recording), robot='pepper',
                             **LAUNCH_REPLAY_OVERRIDES)
        assert replay.wait_for('finished', REPLAY_S) is not None, replay.output
        time.sleep(0.5)
        published = int(FINISHED.search(replay.output).group(1))
        profile = load_profile('pepper')
        commands = values(graph, topics.ARM_COMMAND.name)
        gaps = np.diff([c.stamp for c in commands]) * 30.0
        print(f'composed: {len(commands)} commands for {published} frames; first at '
              f'{commands[0].stamp - values(graph, topics.SKELETON.name)[0].stamp:.3f} s '
              f'after the first skeleton; gaps (frames) '
              f'{np.round(gaps[gaps > 1.5]).astype(int).tolist()}')
        # One thread does the three nodes' work: on a machine busy with other processes
        # (the other real-ROS tests' twelve nodes) it fell more than the camera topic's
        # depth (5) behind and lost 28 % of the frames; alone it lost none.
        assert len(commands) >= 0.9 * published, (len(commands), published)
        assert within_limits(profile, positions(commands))
        measured = np.array([s.positions for s in values(graph, topics.JOINT_STATES.name)])
        assert np.abs(measured - measured[0]).max() > 0.2, 'the arm did not reach'
        assert final_error(graph, recording, profile,
                           command_lag_s(graph) + 1.0 / profile.control_rate) < 0.05
        pipeline.process.send_signal(signal.SIGINT)
        assert pipeline.wait(10.0) == 0, pipeline.output
        assert 'Traceback' not in pipeline.output, pipeline.output
    finally:
        graph.close()


def test_a_composed_node_that_cannot_start_stops_the_process_with_one_line():
    pipeline = NodeProcess.composed(['skeleton_ingest', 'promp_conditioner'],
                                    ros_environment(), default_parameters_file(),
                                    {'promp_conditioner': {'method': 'teleport'}})
    try:
        assert pipeline.wait(START_S) == 1, pipeline.output
        fatal = [line for line in pipeline.lines if 'cannot start' in line]
        assert len(fatal) == 1 and "'method'" in fatal[0], pipeline.output
        assert 'Traceback' not in pipeline.output, pipeline.output
    finally:
        pipeline.finish()
