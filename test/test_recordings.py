"""Recordings of the simulated graph: one mcap file with /tf_static and wall-clock stamps,
which a replay reads its camera pose back from."""
import time

import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from scipy.spatial.transform import Rotation

from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.messages import HandPoint
from handshake_ros.nodes.responder_placement import recording_truth
from handshake_ros.nodes.topics import PREDICTION
from handshake_ros.ntu.camera_frames import NTU_CAMERA_FRAME
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.parameters_file import default_parameters_file
from handshake_ros.runtimes.simulation_graph import (chained_transform, GraphRecording,
                                                     replay_recording, static_transforms)
from handshake_ros.wire.bags import read_bag

PARAMETERS = default_parameters_file()


@pytest.fixture(scope='module')
def recorded(recording, tmp_path_factory):
    """(replay result, path) of one recorded replay of the NTU file."""
    path = tmp_path_factory.mktemp('recorded') / 'run.mcap'
    before = time.time()
    result = replay_recording(recording, 'pepper', PARAMETERS, record=path)
    return result, path, before


def test_the_recording_relates_the_camera_to_the_base_frame(recording, recorded):
    result, path, _ = recorded
    pepper = load_profile('pepper')
    truth = recording_truth(recording, pepper)
    transforms = static_transforms(path)
    assert set(transforms) == {(pepper.base_frame, NTU_CAMERA_FRAME)}
    rotation, translation = transforms[(pepper.base_frame, NTU_CAMERA_FRAME)]
    np.testing.assert_allclose(translation, truth.camera_xyz, atol=1e-9)
    np.testing.assert_allclose(rotation, Rotation.from_euler('xyz', truth.camera_rpy)
                               .as_matrix(), atol=1e-9)
    # The skeleton the ingest published is the camera frame moved by that transform.
    messages = list(read_bag(path, ['/skeleton/bodies', '/handshake/skeleton']))
    camera = next(m.value for m in messages if m.topic_name == '/skeleton/bodies')
    base = next(m.value for m in messages if m.topic_name == '/handshake/skeleton')
    assert base.stamp == camera.stamp
    assert camera.frame_id == NTU_CAMERA_FRAME and base.frame_id == pepper.base_frame
    hand = UPPER['HandRight']           # 11 in Kinect v2's 25 joints as in our 15
    np.testing.assert_allclose(rotation @ camera.joints[0][11] + translation,
                               base.joints[hand], atol=1e-6)


def test_the_recording_is_stamped_on_the_wall_clock(recorded):
    result, path, before = recorded
    with Reader(path) as reader:    # every message, the display-only markers too
        bag_times = np.array([t for _, t, _ in reader.messages()]) * 1e-9
    assert len(bag_times) == result['recording']['messages']
    messages = list(read_bag(path))
    stamps = np.array([m.value.stamp for m in messages
                       if m.topic_name != '/handshake/skeleton_markers'])
    assert before - 1 <= bag_times.min() and bag_times.max() <= time.time() + 60
    assert stamps.min() >= before - 1         # headers too, not seconds after 1970
    joint_states = [m for m in messages if m.topic_name == '/joint_states']
    assert all(abs(m.value.stamp - m.stamp_s) < 1e-6 for m in joint_states)


def test_replaying_a_recording_finds_its_camera_pose(recording, recorded):
    _, path, _ = recorded
    truth = recording_truth(recording, load_profile('pepper'))
    # No parameters file of its own: the pose comes back from the bag's /tf_static ...
    again = replay_recording(path, 'pepper', PARAMETERS, camera_from_parameters=False)
    assert again['camera_pose'] == '/tf_static'
    # ... and drives the robot as the hand-made pose does.
    by_hand = replay_recording(path, 'pepper', PARAMETERS, {'skeleton_ingest': {
        'camera_xyz': truth.camera_xyz, 'camera_rpy': truth.camera_rpy}})
    assert by_hand['camera_pose'] == 'overrides'
    assert again['frames'] == by_hand['frames']
    assert again['closest_m'] == pytest.approx(by_hand['closest_m'], abs=1e-4)
    assert again['closest_m'] < 0.03


def test_transforms_chain_either_way_round():
    turn = Rotation.from_euler('z', np.pi / 2).as_matrix()
    transforms = {('base', 'mount'): (np.eye(3), np.array([0.1, 0.0, 1.0])),
                  ('camera', 'mount'): (turn, np.array([0.0, 0.2, 0.0]))}
    rotation, translation = chained_transform(transforms, 'base', 'camera')
    point = np.array([0.3, -0.4, 0.5])         # in the camera frame
    in_mount = turn.T @ (point - [0.0, 0.2, 0.0])
    np.testing.assert_allclose(rotation @ point + translation, in_mount + [0.1, 0.0, 1.0])
    assert chained_transform(transforms, 'base', 'elsewhere') is None


def test_a_recording_never_replaces_a_file_and_keeps_what_it_recorded(tmp_path):
    taken = tmp_path / 'taken.mcap'
    taken.write_text('mine')
    with pytest.raises(FileExistsError, match='taken.mcap'):
        GraphRecording(taken, [PREDICTION], 'base', lambda frame, stamp: None)
    assert taken.read_text() == 'mine'
    path = tmp_path / 'broken.mcap'
    with pytest.raises(RuntimeError):
        with GraphRecording(path, [PREDICTION], 'base', lambda frame, stamp: None,
                            start_s=1.7e9) as recording:
            recording.write(PREDICTION, 0.5, HandPoint(0.5, 'base', np.zeros(3)))
            raise RuntimeError('the run failed')
    # What was recorded is there, and nothing else is left beside it.
    assert sorted(p.name for p in tmp_path.iterdir()) == ['broken.mcap', 'taken.mcap']
    (message,) = read_bag(path)
    assert message.stamp_s == pytest.approx(1.7e9 + 0.5) and message.value.stamp == \
        pytest.approx(1.7e9 + 0.5)
