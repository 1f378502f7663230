"""A replayed NTU file places the robot at its responder with the shipped parameters.

skeleton_ingest's `responder_recording` and skeleton_replay's `exclude_body_ids:
responder` (what the launch files set for source:=replay) must give the graph exactly
what the hand-made parameters of `handshake replay --show-placement` give.
"""
import numpy as np
import pytest

from handshake_ros.nodes.responder_placement import recording_truth
from handshake_ros.nodes.skeleton_replay import responder_body_id
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.parameters_file import default_parameters_file
from handshake_ros.runtimes.simulation_graph import replay_recording, simulation_graph

OUT_OF_THE_BOX = {'skeleton_replay': {'exclude_body_ids': 'responder'}}


def out_of_the_box(recording):
    return {'skeleton_ingest': {'responder_recording': str(recording)},
            **OUT_OF_THE_BOX}


def test_the_ingest_takes_the_camera_pose_from_the_recording(recording):
    truth = recording_truth(recording, load_profile('pepper'))
    graph = simulation_graph(recording, 'pepper', default_parameters_file(),
                             out_of_the_box(recording))
    try:
        ingest = graph.nodes['skeleton_ingest']
        np.testing.assert_allclose(ingest.translation, truth.camera_xyz)
        np.testing.assert_allclose(ingest.rotation.ravel(), _rotation(truth.camera_rpy))
    finally:
        graph.close()


def _rotation(rpy):
    from scipy.spatial.transform import Rotation
    return Rotation.from_euler('xyz', rpy).as_matrix().ravel()


def test_replay_leaves_the_responder_out(recording):
    responder = responder_body_id(recording)
    assert responder == recording_truth(recording, load_profile('pepper')).responder_body_id
    seen = []
    graph = simulation_graph(recording, 'pepper', default_parameters_file(), OUT_OF_THE_BOX)
    try:
        graph.add_tap(lambda topic, time, value: seen.append(value.body_ids)
                      if topic.name == '/skeleton/bodies' else None)
        graph.run_for(2.0)
    finally:
        graph.close()
    assert seen and all(responder not in ids for ids in seen)
    assert any(ids for ids in seen)     # the partner is still there


def test_out_of_the_box_equals_the_hand_made_placement(recording):
    placed = replay_recording(recording, 'pepper', default_parameters_file())
    # replay_recording sets the hand-made camera pose first; these parameters win over it.
    shipped = replay_recording(recording, 'pepper', default_parameters_file(),
                               out_of_the_box(recording))
    for key in ('final_error_m', 'arrival_delay_s', 'onset_delay_s', 'frames', 'dropped'):
        assert shipped[key] == placed[key], key
    assert placed['final_error_m'] < 0.1


def test_a_file_without_a_handshake_stops_the_replay_with_its_name(tmp_path):
    from handshake_ros.runtimes.inprocess import InProcessGraph
    empty = tmp_path / 'S001C001P001R001A058.skeleton'
    empty.write_text('0\n')
    with InProcessGraph() as graph, pytest.raises(ValueError, match=str(empty)):
        graph.add_node('skeleton_replay', {'input': str(empty),
                                           'exclude_body_ids': 'responder'})
