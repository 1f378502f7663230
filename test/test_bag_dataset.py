"""`handshake dataset --bag`: camera bags (written here) give the episodes their NTU files give."""
import json

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer

from handshake_ros.cli.main import main
from handshake_ros.core.k4abt_joints import K4ABT_UPPER_BODY_INDICES, OPTICAL_FROM_KINECT_V2
from handshake_ros.core.kinect_joints import UPPER_BODY_INDICES
from handshake_ros.core.messages import CameraBodies, JointStates
from handshake_ros.dataset.bag_recordings import (BAG_PERFORMER_BASE, bag_performers,
                                                  build_bag_dataset, find_bags,
                                                  JumpTolerantIds, read_camera_stream)
from handshake_ros.dataset.episode_store import load_episodes
from handshake_ros.dataset.extraction import extract_episode, ExtractionSettings, Rejection
from handshake_ros.nodes.topics import camera_topic, JOINT_STATE, MARKER_ARRAY, POSE_ARRAY
from handshake_ros.ntu.file_names import ntu_file_name, parse_ntu_name
from handshake_ros.ntu.skeleton_file import read_skeleton, write_skeleton
from handshake_ros.synth.corpus import generate_recording
from handshake_ros.wire.bags import BAG_VERSION, BagRecorder, write_camera_bag
from handshake_ros.wire.cdr import backend, serialize, to_cdr
from handshake_ros.wire.errors import BagError
from handshake_ros.wire.typestore import jazzy_typestore

SETTINGS = ExtractionSettings()
FPS = 30.0
#: One recording of every kind the synthetic corpus makes (seed 3).
KINDS = ('none', 'none', 'left_hand', 'tracking_loss', 'jump', 'third_body', 'swapped_order',
         'missing_skeleton')
LAYOUT_TYPES = {'kinect_v2': POSE_ARRAY, 'upper_body': POSE_ARRAY, 'k4abt': MARKER_ARRAY}
FRAME_IDS = {'kinect_v2': 'kinect_v2_camera', 'upper_body': 'kinect_v2_camera',
             'k4abt': 'depth_camera_link'}


@pytest.fixture(scope='module')
def corpus(tmp_path_factory):
    """(NtuRecording, NTU decision) per kind: episode or rejection reason. A body whose
    joints are all lost is in an NTU file (untracked joints) but not in a bag, which does
    not list it: there the decision is a missing body."""
    folder = tmp_path_factory.mktemp('ntu')
    recordings = []
    for index, kind in enumerate(KINDS):
        frames, truth = generate_recording(3, index, (1, 2, 1, index + 1, 58), kind)
        path = folder / ntu_file_name(1, 2, 1, index + 1, 58)
        write_skeleton(path, frames)
        recording = read_skeleton(path)
        try:
            decision, _ = extract_episode(recording, parse_ntu_name(path), SETTINGS)
        except Rejection as rejection:
            decision = rejection.reason
        if kind == 'tracking_loss' and truth['defect_detail']['joints'] == 25:
            decision = 'missing_body'
        recordings.append((recording, decision))
    return recordings


def camera_frames(recording, layout, start_s=0.0):
    """The frames a tracker of `layout` would publish: untracked joints not reported (NaN),
    K4ABT in its optical frame with small ids (the MarkerArray id holds body * 100)."""
    ids = sorted({body.body_id for frame in recording.frames for body in frame.bodies})
    frames = []
    for k, frame in enumerate(recording.frames):
        kinect = np.array([np.where(body.joint_tracking[:, None] > 0, body.xyz, np.nan)
                           for body in frame.bodies]).reshape(-1, 25, 3)
        if layout == 'kinect_v2':
            joints = kinect
        elif layout == 'upper_body':
            joints = kinect[:, UPPER_BODY_INDICES]
        else:
            joints = np.full((len(kinect), 32, 3), np.nan)
            joints[:, K4ABT_UPPER_BODY_INDICES] = (kinect[:, UPPER_BODY_INDICES]
                                                   @ OPTICAL_FROM_KINECT_V2.T)
        body_ids = (tuple(ids.index(body.body_id) + 1 for body in frame.bodies)
                    if layout == 'k4abt' else tuple(range(len(frame.bodies))))
        frames.append(CameraBodies(stamp=start_s + k / FPS, frame_id=FRAME_IDS[layout],
                                   layout=layout, body_ids=body_ids, joints=joints))
    return frames


def write_bag(path, frames, layout, storage='mcap'):
    write_camera_bag(path, frames, topic='/camera/skeletons', ros_type=LAYOUT_TYPES[layout],
                     storage=storage)
    return path


def assert_same_episode(got, expected, layout, frame_offset=0):
    """The bag's episode is the NTU one: same frames, joints (in the bag's camera frame),
    which joints are tracked (a bag knows no 'inferred'), onsets and contact."""
    joints = expected.joints
    if layout == 'k4abt':
        joints = joints @ OPTICAL_FROM_KINECT_V2.T
    np.testing.assert_allclose(got.joints, joints, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got.tracking > 0, expected.tracking > 0)
    assert got.onset_frame == expected.onset_frame + frame_offset
    assert got.contact_frame == expected.contact_frame + frame_offset
    assert got.person_onset_frames == tuple(f + frame_offset
                                            for f in expected.person_onset_frames)


#: Which recordings of the corpus each layout is checked on (MarkerArrays are slow to write
#: and read, so K4ABT gets one of each decision kind: episode, a third body, two rejections).
ALL, SOME = tuple(range(len(KINDS))), (0, 2, 3, 5)


@pytest.mark.parametrize('layout, storage, chosen', [('kinect_v2', 'mcap', ALL),
                                                     ('upper_body', 'sqlite3', ALL),
                                                     ('k4abt', 'mcap', SOME)])
def test_each_bag_gives_the_decision_and_episode_of_its_ntu_file(tmp_path, corpus, layout,
                                                                 storage, chosen):
    corpus = [corpus[k] for k in chosen]
    bags = [write_bag(tmp_path / f'bag{k}', camera_frames(recording, layout), layout, storage)
            for k, (recording, _) in enumerate(corpus)]
    episodes, report, fps = build_bag_dataset(bags, SETTINGS)
    assert fps == FPS
    assert report['bags_seen'] == report['interactions'] == len(corpus)
    assert [b['performer'] for b in report['bags']] == [BAG_PERFORMER_BASE + k + 1
                                                        for k in range(len(corpus))]
    assert {b['frame_id'] for b in report['bags'] if b['frame_id']} == {FRAME_IDS[layout]}
    kept = iter(episodes)
    for (recording, expected), decision in zip(corpus, report['files']):
        assert decision['frames'] == [0, len(recording.frames) - 1]
        if isinstance(expected, str):
            assert decision['reason'] == expected
        else:
            assert decision['status'] == 'episode'
            assert_same_episode(next(kept), expected, layout)
    ntu_rejections = sorted(e for _, e in corpus if isinstance(e, str))
    assert sorted(d['reason'] for d in report['files'] if 'reason' in d) == ntu_rejections
    assert len(ntu_rejections) == (4 if chosen == ALL else 2)    # rejections are exercised
    assert next(kept, None) is None


@pytest.mark.parametrize('layout, pause_s, then', [
    ('kinect_v2', 1.0, 1), ('k4abt', 1.0, 1),   # another pair comes after a pause
    ('kinect_v2', 0.0, 1),                      # ... at once
    ('kinect_v2', 0.0, 0)])                     # the same pair, tracked on, shakes again
def test_two_handshakes_in_one_bag_give_two_episodes(tmp_path, corpus, layout, pause_s, then):
    (first, first_episode), (second, second_episode) = corpus[0], corpus[then]
    pause = int(pause_s * FPS)
    frames = camera_frames(first, layout)
    per_body = 32 if layout == 'k4abt' else 25
    nobody = CameraBodies(0.0, FRAME_IDS[layout], layout, (), np.zeros((0, per_body, 3)))
    frames += [CameraBodies(**{**nobody.__dict__, 'stamp': (len(frames) + k) / FPS})
               for k in range(pause)]
    offset = len(frames)
    frames += camera_frames(second, layout, start_s=offset / FPS)
    bag = write_bag(tmp_path / 'session', frames, layout)
    episodes, report, _ = build_bag_dataset([bag], SETTINGS, performers=[7])
    assert [d['status'] for d in report['files']] == ['episode', 'episode']
    assert [d['interaction'] for d in report['files']] == [1, 2]
    first_range, second_range = (d['frames'] for d in report['files'])
    assert first_range[0] == 0 and second_range[1] == len(frames) - 1
    assert first_range[1] + 1 == second_range[0]
    # The cut lies after the first handshake's contact and before the second's onset.
    assert first_episode.contact_frame < second_range[0] <= offset + second_episode.onset_frame
    assert_same_episode(episodes[0], first_episode, layout)
    assert_same_episode(episodes[1], second_episode, layout, frame_offset=offset)
    assert [e.performer for e in episodes] == [7, 7]
    assert [e.source for e in episodes] == ['session#1', 'session#2']
    assert [e.replication for e in episodes] == [1, 2]
    if then == 0:
        assert episodes[0].body_ids == episodes[1].body_ids    # followed across both


def raw_bag(path, topic, ros_type, payloads, storage=StoragePlugin.MCAP):
    """A bag of the given CDR payloads (time, bytes): what a faulty recorder might leave."""
    writer = Writer(path, version=BAG_VERSION, storage_plugin=storage)
    writer.open()
    connection = writer.add_connection(topic, ros_type, typestore=jazzy_typestore())
    for time, data in payloads:
        writer.write(connection, int(round(time * 1e9)), data)
    writer.close()
    return path


def seven_poses(time):
    """A PoseArray no camera layout has (7 poses): decodes as CDR, not as bodies."""
    make = backend().make
    poses = [make('geometry_msgs/msg/Pose', position=make('geometry_msgs/msg/Point', x=1.0,
                                                          y=0.0, z=2.0))
             for _ in range(7)]
    header = make('std_msgs/msg/Header', stamp=backend().time(time), frame_id='kinect')
    return serialize(make(POSE_ARRAY, header=header, poses=poses), POSE_ARRAY)


def test_bad_messages_in_a_good_bag_are_left_out_and_counted(tmp_path, corpus):
    recording, expected = corpus[0]
    frames = camera_frames(recording, 'kinect_v2')
    payloads = [(f.stamp, to_cdr(f, POSE_ARRAY)) for f in frames]
    payloads[2] = (frames[2].stamp, seven_poses(frames[2].stamp))
    moved = CameraBodies(**{**frames[4].__dict__, 'frame_id': 'elsewhere'})
    payloads[4] = (moved.stamp, to_cdr(moved, POSE_ARRAY))
    del payloads[6:8]                  # two frames the recorder dropped
    bag = raw_bag(tmp_path / 'bag', '/camera/skeletons', POSE_ARRAY, payloads)
    stream = read_camera_stream(bag)
    assert stream.messages == len(frames) - 2
    assert len(stream.bad_messages) == 2
    assert 'message 2 at' in stream.bad_messages[0] and '7' in stream.bad_messages[0]
    assert 'message 4 at' in stream.bad_messages[1] and 'elsewhere' in stream.bad_messages[1]
    assert len(stream.recording.frames) == len(frames)       # lost frames stay on the grid
    assert stream.gap_frames == 4
    assert [len(stream.recording.frames[k].bodies) for k in (1, 2, 4, 6, 7, 8)] == \
        [2, 0, 0, 0, 0, 2]
    episodes, report, _ = build_bag_dataset([bag], SETTINGS)
    assert report['notes']['bad_messages'] == 2 and report['notes']['gap_frames'] == 4
    assert report['bags'][0]['first_bad_message'] == stream.bad_messages[0]
    # All of it before the onset: the episode is unchanged.
    assert expected.onset_frame > 12
    assert_same_episode(episodes[0], expected, 'kinect_v2')


def run_cli(capsys, *args):
    code = main(['dataset', *map(str, args), '--quiet'])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_cli_writes_the_episode_file_and_report_of_a_folder_of_bags(tmp_path, capsys, corpus):
    folder = tmp_path / 'bags'
    folder.mkdir()
    write_bag(folder / 'a', camera_frames(corpus[0][0], 'kinect_v2'), 'kinect_v2')
    write_bag(folder / 'b.mcap', camera_frames(corpus[2][0], 'upper_body'), 'upper_body')
    (folder / 'notes.txt').write_text('not a bag\n')
    out, report_path = tmp_path / 'episodes.npz', tmp_path / 'report.json'
    code, printed, _ = run_cli(capsys, '--bag', folder, '--out', out, '--report', report_path,
                               '--performer', 41, '--performer', 42)
    assert code == 0
    assert '2 bags, 2 handshakes seen, 1 episodes' in printed and 'left_hand 1' in printed
    report = json.loads(report_path.read_text())
    assert [(d['file'], d['status'], d.get('reason')) for d in report['files']] == [
        (str(folder / 'a'), 'episode', None), (str(folder / 'b.mcap'), 'rejected', 'left_hand')]
    assert report['bags'][1]['layout'] == 'upper_body'
    data = load_episodes(out)
    assert data.fps == FPS and len(data.episodes) == 1
    assert data.episodes[0].performer == 41
    assert_same_episode(data.episodes[0], corpus[0][1], 'kinect_v2')


def test_bad_bags_are_one_line_errors_naming_bag_and_topic(tmp_path, capsys, corpus):
    out, report = tmp_path / 'e.npz', tmp_path / 'r.json'
    frames = camera_frames(corpus[0][0], 'kinect_v2')[:20]
    good = write_bag(tmp_path / 'good', frames, 'kinect_v2')
    not_a_bag = tmp_path / 'junk.mcap'
    not_a_bag.write_bytes(b'\x89MCAP0\r\n' + b'\x00' * 64)
    undecodable = raw_bag(tmp_path / 'undecodable', '/camera/skeletons', POSE_ARRAY,
                          [(k / FPS, seven_poses(k / FPS)) for k in range(5)])
    joints = raw_bag(tmp_path / 'joints', '/joint_states', JOINT_STATE,
                     [(0.0, to_cdr(JointStates(0.0, ('a',), np.zeros(1), np.zeros(0)),
                                   JOINT_STATE))])
    two = tmp_path / 'two'
    write_camera_bag(two, frames, topic='/left/bodies')
    cases = [
        ((not_a_bag,), 'junk.mcap: not a readable rosbag2 bag'),
        ((tmp_path / 'missing.mcap',), 'missing.mcap'),
        ((good, '--topic', '/nope'), 'good: topic /nope is not in the bag; it has '
                                     '/camera/skeletons (geometry_msgs/msg/PoseArray)'),
        ((joints, '--topic', '/joint_states'), 'joints: topic /joint_states holds '
                                               'sensor_msgs/msg/JointState, not camera'),
        ((joints,), 'joints: no skeleton topic'),
        ((undecodable,), 'undecodable: topic /camera/skeletons message 0 at'),
        ((good, '--ntu-dir', tmp_path), '--ntu-dir is for NTU folders'),
        ((good, '--performer', 1, '--performer', 2, '--performer', 3), '3 --performer values '
                                                                       'for 1 bags'),
    ]
    for arguments, message in cases:
        code, _, err = run_cli(capsys, '--bag', *arguments, '--out', out, '--report', report)
        assert code == 2, arguments
        assert message in err, (arguments, err)
        assert err.count('\n') == 1, err
    assert not out.exists() and not report.exists()      # nothing written on an error
    # Two camera topics: the error lists them; --topic picks one.
    both = tmp_path / 'both'
    topics = [camera_topic(name, POSE_ARRAY) for name in ('/left/bodies', '/right/bodies')]
    with BagRecorder(both, topics) as recorder:
        for frame in frames:
            for topic in topics:
                recorder.write(topic.name, frame.stamp, frame)
    with pytest.raises(BagError, match=r'both: 2 skeleton topics \(/left/bodies, '
                                       r'/right/bodies\).*--topic'):
        read_camera_stream(both)
    assert read_camera_stream(both, '/right/bodies').topic == '/right/bodies'
    assert read_camera_stream(two).topic == '/left/bodies'


def test_bags_of_different_frame_rates_cannot_share_an_episode_file(tmp_path, corpus):
    frames = camera_frames(corpus[0][0], 'kinect_v2')
    fast = write_bag(tmp_path / 'fast', frames, 'kinect_v2')
    slow = write_bag(tmp_path / 'slow', [CameraBodies(**{**f.__dict__, 'stamp': 2 * f.stamp})
                                         for f in frames], 'kinect_v2')
    assert read_camera_stream(slow).fps == FPS / 2
    with pytest.raises(ValueError, match=r'different frame rates \(.*fast 30.00 Hz, .*slow '
                                         r'15.00 Hz\)'):
        build_bag_dataset([fast, slow], SETTINGS)


def test_performer_ids_and_bag_discovery(tmp_path):
    assert bag_performers(3) == [1001, 1002, 1003]
    assert bag_performers(3, [5]) == [5, 5, 5]
    assert bag_performers(2, [5, 9]) == [5, 9]
    with pytest.raises(ValueError, match='positive'):
        bag_performers(1, [0])
    nested = tmp_path / 'day1' / 'session'
    nested.mkdir(parents=True)
    (nested / 'metadata.yaml').write_text('')
    (nested / 'session_0.mcap').write_text('')     # part of the bag, not a bag of its own
    (tmp_path / 'b.db3').write_text('')
    assert find_bags([tmp_path]) == [tmp_path / 'b.db3', nested]
    empty = tmp_path / 'empty'
    empty.mkdir()
    with pytest.raises(FileNotFoundError, match='no rosbag2 bags'):
        find_bags([empty])
    with pytest.raises(FileNotFoundError, match='not a rosbag2 bag'):
        find_bags([tmp_path / 'b.txt'])


def test_a_jumping_skeleton_keeps_its_id_but_a_newcomer_gets_its_own():
    rng = np.random.default_rng(0)
    people = rng.normal(size=(2, 15, 3)) * 0.2 + np.array([[[0.0, 0, 2]], [[1.0, 0, 2]]])
    ids = JumpTolerantIds()
    assert ids.assign(0.0, people) == (0, 1)
    jumped = people.copy()
    jumped[1] += 0.5                    # 0.5 m in 1/30 s: no person moves so fast
    assert ids.assign(1 / 30, jumped) == (0, 1)
    assert ids.assign(2 / 30, jumped) == (0, 1)
    assert ids.assign(3 / 30, people) == (0, 1)
    stranger = people[1] + np.array([0.0, 0.0, 1.5])
    assert ids.assign(4 / 30, np.stack([people[0], people[1], stranger])) == (0, 1, 3)
    # Both the person and the skeleton it jumped to are there: two people, two ids.
    assert ids.assign(5 / 30, np.stack([people[0], people[1], jumped[1]])) == (0, 1, 2)


def test_a_bag_at_another_rate_gives_episodes_at_the_models_30_fps(tmp_path, capsys, corpus):
    frames = camera_frames(corpus[0][0], 'kinect_v2')
    # The same handshake seen by a 15 Hz tracker: every other frame.
    slow = write_bag(tmp_path / 'slow', frames[::2], 'kinect_v2')
    out, report_path = tmp_path / 'episodes.npz', tmp_path / 'report.json'
    code, printed, _ = run_cli(capsys, '--bag', slow, '--out', out, '--report', report_path)
    assert code == 0, printed
    assert json.loads(report_path.read_text())['resampled_from_fps'] == pytest.approx(15.0)
    data = load_episodes(out)
    assert data.fps == 30.0 and len(data.episodes) == 1
    source = build_bag_dataset([slow], SETTINGS)[0][0]   # as extracted, at 15 Hz
    episode = data.episodes[0]
    assert len(episode.joints) - 1 == 2 * (len(source.joints) - 1)   # the same seconds
    np.testing.assert_array_equal(episode.joints[-1], source.joints[-1])   # the contact
    np.testing.assert_array_equal(episode.joints[::2], source.joints)
    assert episode.onset_frame == 2 * source.onset_frame


@pytest.mark.parametrize('keep', [2, 3])
def test_a_slower_tracker_is_cut_as_the_30_hz_one(tmp_path, corpus, keep):
    # The same handshake seen at 15 and 10 Hz: the extraction's windows and limits
    # keep their durations (ExtractionSettings.at_rate), so the cut is the same reach.
    frames = camera_frames(corpus[0][0], 'kinect_v2')
    at_30 = build_bag_dataset([write_bag(tmp_path / 'full', frames, 'kinect_v2')],
                              SETTINGS)[0][0]
    slow = build_bag_dataset([write_bag(tmp_path / 'slow', frames[::keep], 'kinect_v2')],
                             SETTINGS)[0][0]
    # Within 0.15 s (with the windows in frames: onset 0.17 s early, contact 0.2 s late).
    for frame in ('onset_frame', 'contact_frame'):
        assert abs(getattr(slow, frame) * keep - getattr(at_30, frame)) / 30 <= 0.15, frame
