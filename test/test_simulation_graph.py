"""The whole graph in the in-process runtime on replayed synthetic handshakes."""
import numpy as np
import pytest
import yaml

from handshake_ros.dataset.build import skeleton_files
from handshake_ros.ntu.camera_frames import ntu_camera_frames
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.parameters_file import default_parameters_file
from handshake_ros.runtimes.simulation_graph import recording_truth, replay_recording
from handshake_ros.synth.corpus import SynthSettings, write_corpus
from handshake_ros.wire.bags import read_bag, write_camera_bag


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    folder = tmp_path_factory.mktemp('replay')
    write_corpus(folder, SynthSettings(count=4, seed=11, clean=True))
    return skeleton_files(folder)[0]


def test_ntu_replay_drives_fake_pepper_to_the_hand(recording):
    result = replay_recording(recording, 'pepper', default_parameters_file())
    assert result['robot'] == 'pepper'
    # 5 cm: this calibrated synthetic partner ends 4.4 cm from fake Pepper's hand (the
    # previous detector: 4.0 cm); Pepper's mean over the reachable held-out partners is
    # 1.7 cm (results/evaluation.json).
    assert result['final_error_m'] < 0.05
    assert result['frames'] > result['contact_frame']
    assert abs(result['arrival_delay_s']) < 1.0


def test_robot_chosen_only_by_parameter(recording, tmp_path):
    parameters = yaml.safe_load(default_parameters_file().read_text())
    parameters['/**']['ros__parameters']['robot'] = 'elenoide'
    path = tmp_path / 'elenoide.yaml'
    path.write_text(yaml.safe_dump(parameters))
    result = replay_recording(recording, parameters=path)
    assert result['robot'] == 'elenoide'
    assert result['final_error_m'] < 0.03


def test_a_robot_with_another_base_frame_gets_skeletons_in_it(recording):
    # Romeo's base frame is 'body': ingest must publish in it for the conditioner to act.
    result = replay_recording(recording, 'romeo', default_parameters_file())
    assert result['robot'] == 'romeo'
    assert result['final_error_m'] < 0.03


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_bag_of_the_same_recording_drives_the_robot_as_well(recording, tmp_path, storage):
    truth = recording_truth(recording, load_profile('pepper'))
    # What a camera would record: the partner only (the robot is not a skeleton).
    frames = []
    for _, frame in ntu_camera_frames(recording):
        keep = [i for i, b in enumerate(frame.body_ids) if b != truth.responder_body_id]
        frames.append(type(frame)(frame.stamp, frame.frame_id, frame.layout,
                                  tuple(frame.body_ids[i] for i in keep), frame.joints[keep]))
    bag = tmp_path / f'camera_{storage}'
    write_camera_bag(bag, frames, storage=storage)
    overrides = {'skeleton_ingest': {'camera_xyz': truth.camera_xyz,
                                     'camera_rpy': truth.camera_rpy}}
    result = replay_recording(bag, 'pepper', default_parameters_file(), overrides)
    ntu = replay_recording(recording, 'pepper', default_parameters_file())
    assert result['frames'] == ntu['frames']
    assert result['closest_m'] < 0.03


def test_recording_of_the_graph_reads_back(recording, tmp_path):
    out = tmp_path / 'graph.mcap'
    result = replay_recording(recording, 'pepper', default_parameters_file(), record=out)
    seen = {}
    for topic, ros_type, stamp, value in read_bag(out):
        seen.setdefault(topic, []).append((stamp, value))
    assert {'/skeleton/bodies', '/handshake/skeleton', '/handshake/prediction',
            '/handshake/target', '/handshake/arm_command', '/joint_states'} <= set(seen)
    assert len(seen['/skeleton/bodies']) == result['frames']
    commands = [value for _, value in seen['/handshake/arm_command']]
    profile = load_profile('pepper')
    positions = np.concatenate([c.positions for c in commands])
    assert np.all(positions >= profile.lower - 1e-9) and np.all(positions <= profile.upper + 1e-9)
    stamps = [stamp for stamp, _ in seen['/joint_states']]
    assert stamps == sorted(stamps)


def test_replay_at_twice_the_rate_keeps_one_stamp_per_frame(recording):
    from handshake_ros.nodes import topics
    from handshake_ros.runtimes.inprocess import InProcessGraph
    with InProcessGraph() as graph:
        replay = graph.add_node('skeleton_replay', {'input': str(recording), 'rate': 2.0})
        got = []
        graph.subscribe('probe', topics.camera_topic('/skeleton/bodies', topics.POSE_ARRAY),
                        got.append)
        graph.run_while(lambda: not replay.finished, 60.0)
        graph.run_for(0.1)                  # the last frame's delivery
    stamps = np.array([frame.stamp for frame in got])
    assert len(stamps) == replay.frames_published > 100
    np.testing.assert_allclose(np.diff(stamps), 1 / 60, atol=1e-6)


def test_replay_refuses_an_output_type_its_recording_cannot_take(recording):
    from handshake_ros.runtimes.inprocess import InProcessGraph
    with InProcessGraph() as graph, pytest.raises(ValueError, match='use output_type pose'):
        graph.add_node('skeleton_replay', {'input': str(recording),
                                           'output_type': 'marker_array'})
