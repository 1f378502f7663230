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


#: A longer gap between the replay's own frames (in frame periods) is a stalled input.
MAX_INPUT_GAP_FRAMES = 3


def _replay(graph, recording, name):
    """Replay the recording once into the running graph; (frames published, the gaps
    between the skeletons' stamps in frame periods)."""
    for heard in graph.probe.heard.values():
        heard.clear()
    replay = graph.nodes[name] = NodeProcess(
        'skeleton_replay', graph.env, default_parameters_file(),
        {'input': str(recording), 'robot': 'pepper', **LAUNCH_REPLAY_OVERRIDES})
    assert replay.wait_for('finished', REPLAY_S) is not None, replay.output
    time.sleep(0.5)
    stamps = [s.stamp for s in values(graph, topics.SKELETON.name)]
    return int(FINISHED.search(replay.output).group(1)), np.diff(stamps) * 30.0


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
        for attempt in range(2):
            published, input_gaps = _replay(graph, recording, f'skeleton_replay_{attempt}')
            # The replay process itself (the input, not the pipeline) went unscheduled
            # for a while on a busy machine: the partner's hand then jumps by that much
            # in one frame and the arm, held to its velocity limits, falls behind (a
            # 10-frame stall left it 6 cm off). Such a run does not test the pipeline:
            # once more, with the probe's record cleared.
            if not (input_gaps > MAX_INPUT_GAP_FRAMES).any():
                break
        profile = load_profile('pepper')
        commands = values(graph, topics.ARM_COMMAND.name)
        gaps = np.diff([c.stamp for c in commands]) * 30.0
        print(f'composed: {len(commands)} commands for {published} frames; first at '
              f'{commands[0].stamp - values(graph, topics.SKELETON.name)[0].stamp:.3f} s '
              f'after the first skeleton; gaps (frames) '
              f'{np.round(gaps[gaps > 1.5]).astype(int).tolist()}, in the skeletons '
              f'{np.round(input_gaps[input_gaps > 1.5]).astype(int).tolist()} (attempt '
              f'{attempt + 1})')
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
