"""NuiSI imports (processed arm sequences, raw Nuitrack stream pairs) on simulated reaches."""
import json

import numpy as np
import pytest

from handshake_ros.cli.main import main
from handshake_ros.core.body_frame import estimate_body_frame
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.dataset.episode_store import load_episodes, save_episodes
from handshake_ros.dataset.nuisi import (body_from_right_arm, build_nuisi_dataset,
                                         NUISI_PERFORMER_BASE, NuisiFormatError,
                                         read_nuisi_sequences)
from handshake_ros.dataset.nuisi_labels import parse_labels
from handshake_ros.dataset.nuitrack_pairs import (build_nuitrack_dataset, infer_gaps,
                                                  NUITRACK_PERFORMER_BASE)
from handshake_ros.dataset.nuitrack_text import NUITRACK, NUM_NUITRACK_JOINTS
from handshake_ros.learning.arm_demos import arm_demos
from handshake_ros.learning.partner_sequences import partner_sequences

FPS = 30.0
SHOULDER = np.array([0.08, -0.15, 0.0])
REST = {'elbow': np.array([0.0, 0.0, -0.28]), 'wrist': np.array([0.02, 0.0, -0.54])}
REACH = {'elbow': np.array([0.18, 0.06, -0.21]), 'wrist': np.array([0.42, 0.14, -0.25])}


def arm_motion(steps, reaches, rng, reach_frames=30, hold=30):
    """Right shoulder, elbow, wrist (T, 3) in the body frame: rest, then for each onset in
    `reaches` a minimum-jerk reach, a held shake (4 cm up and down), and the way back."""
    progress = np.zeros(steps)
    k = np.arange(steps)
    shake = np.zeros(steps)
    for onset in reaches:
        there = onset + reach_frames + hold
        progress = np.maximum(progress, np.where(
            k < there, min_jerk((k - onset) / reach_frames),
            1 - min_jerk((k - there) / reach_frames)))
        inside = (k >= onset + reach_frames) & (k < there)
        shake += np.where(inside, 0.02 * np.sin(2 * np.pi * (k - onset) / 10), 0.0)
    arm = {}
    for joint in ('elbow', 'wrist'):
        arm[joint] = (SHOULDER + REST[joint] + progress[:, None] * (REACH[joint] - REST[joint]))
    arm['wrist'][:, 2] += shake
    noise = lambda: rng.normal(0, 0.002, (steps, 3))  # noqa: E731
    return SHOULDER + noise(), arm['elbow'] + noise(), arm['wrist'] + noise()


def nuisi_sequence(rng, onset_a, onset_b, steps=150):
    a = arm_motion(steps, [onset_a], rng)
    b = arm_motion(steps, [onset_b], rng)
    return np.concatenate([*a, *b], axis=1)


def write_nuisi(path, sequences, labels):
    arrays = {f'seq_{i:03d}': s for i, s in enumerate(sequences)}
    np.savez(path, labels=np.array(labels), **arrays)
    return path


@pytest.fixture
def nuisi_file(tmp_path):
    rng = np.random.default_rng(4)
    sequences = [nuisi_sequence(rng, 20, 26), nuisi_sequence(rng, 30, 22),
                 nuisi_sequence(rng, 20, 20)]
    return write_nuisi(tmp_path / 'nuisi.npz', sequences, [1, 1, 0])


def test_processed_sequences_become_episodes(nuisi_file):
    episodes, report = build_nuisi_dataset(nuisi_file)
    assert report['sequences_seen'] == 3 and report['selected'] == 2
    assert report['skipped'] == {'other_label': 1}
    assert report['episodes'] == 2 and report['rejected'] == {}
    first, second = episodes
    assert first.source == 'nuisi:seq_000' and second.source == 'nuisi:seq_001'
    assert [e.performer for e in episodes] == [NUISI_PERFORMER_BASE, NUISI_PERFORMER_BASE + 1]
    # Whoever moved first is the initiator, and its onset is the true one (frames).
    assert first.body_ids == (1, 2) and second.body_ids == (2, 1)
    assert abs(first.onset_frame - 20) <= 3 and abs(second.onset_frame - 22) <= 3
    for episode in episodes:
        assert episode.onset_frame < episode.contact_frame
        assert episode.person_onset_frames[0] <= episode.person_onset_frames[1]
        hands = episode.joints[:, :, UPPER['HandRight']]
        assert np.linalg.norm(hands[-1, 0] - hands[-1, 1]) < 0.02      # they meet
        assert np.linalg.norm(hands[0, 0] - hands[0, 1]) > 0.4
        # The responder's reach ends within a few frames of the contact.
        assert abs(episode.contact_frame - max(episode.person_onset_frames) - 30) <= 4
        states = episode.tracking[0]
        assert states[:, UPPER['WristRight']].tolist() == [2, 2]
        assert states[:, UPPER['HandRight']].tolist() == [1, 1]
        # NTU camera convention: y up, so the head is above the pelvis.
        assert np.all(episode.joints[:, :, UPPER['Head'], 1]
                      > episode.joints[:, :, UPPER['SpineBase'], 1] + 0.5)


def test_body_frame_of_the_recording_is_recovered(nuisi_file):
    sequences = read_nuisi_sequences(nuisi_file)
    episodes, _ = build_nuisi_dataset(nuisi_file)
    episode = episodes[0]
    for who, body_id in enumerate(episode.body_ids):
        joints = episode.joints[:, who]
        local = estimate_body_frame(joints).to_body(joints)
        recorded = sequences[0].arms[episode.onset_frame:episode.contact_frame + 1,
                                     body_id - 1]
        # The recording's frame has its origin at SpineShoulder.
        for j, name in enumerate(('ShoulderRight', 'ElbowRight', 'WristRight')):
            own = local[:, UPPER[name]] - local[:, UPPER['SpineShoulder']]
            np.testing.assert_allclose(own, recorded[:, j], atol=0.01)


def test_hand_and_torso_estimates():
    rng = np.random.default_rng(0)
    shoulder, elbow, wrist = arm_motion(60, [10], rng)
    joints, tracking = body_from_right_arm(shoulder, elbow, wrist)
    forearm = wrist - elbow
    beyond = joints[:, UPPER['HandRight']] - wrist
    # The hand lies on the forearm line, 4-7 cm beyond the wrist.
    cosine = np.sum(beyond * forearm, axis=1) / (np.linalg.norm(beyond, axis=1)
                                                 * np.linalg.norm(forearm, axis=1))
    assert np.all(cosine > 0.999)
    assert np.all((np.linalg.norm(beyond, axis=1) > 0.04)
                  & (np.linalg.norm(beyond, axis=1) < 0.07))
    assert np.allclose(joints[:, UPPER['ShoulderLeft']], shoulder * [1.0, -1.0, 1.0])
    assert np.all(joints[:, UPPER['HandLeft'], 2] < joints[:, UPPER['ElbowLeft'], 2])
    assert np.all(joints[:, UPPER['SpineBase'], 2] < -0.4)
    assert np.all(joints[:, UPPER['Head'], 2] > 0.15)
    assert (tracking[:, UPPER['ElbowRight']] == 2).all()
    assert (tracking[:, UPPER['Head']] == 1).all()


def test_imported_episodes_train(nuisi_file, tmp_path):
    episodes, report = build_nuisi_dataset(nuisi_file)
    path = tmp_path / 'episodes.npz'
    save_episodes(path, episodes, FPS, report['settings'])
    loaded = load_episodes(path).episodes
    sequences = partner_sequences(loaded)
    assert len(sequences) == 4
    for sequence in sequences:
        assert np.isfinite(sequence.joints).all()
        # Final hand in front of the body, below the shoulder.
        assert sequence.label[0] > 0.3 and sequence.label[2] < sequence.joints[
            -1, UPPER['ShoulderRight'], 2]
    demos = arm_demos(loaded)
    assert len(demos) == 2 and all(np.isfinite(d).all() for d in demos)


def test_other_labels_on_request(nuisi_file):
    assert parse_labels(['handshake', '0']) == [0, 1]
    with pytest.raises(ValueError, match='unknown NuiSI label'):
        parse_labels(['hug'])
    episodes, report = build_nuisi_dataset(nuisi_file, labels=[0, 1])
    assert report['selected'] == 3
    assert [d['label'] for d in report['files']] == ['handshake', 'handshake', 'waving']


@pytest.mark.parametrize('arrays, message', [
    ({'labels': np.array([1]), 'seq_000': np.zeros((40, 17))},
     r"key 'seq_000': expected float \(T, 18\)"),
    ({'seq_000': np.zeros((40, 18))}, "missing key 'labels'"),
    ({'labels': np.array([1, 1]), 'seq_000': np.zeros((40, 18))}, 'seq_000 .. seq_001'),
    ({'labels': np.array([1]), 'seq_000': np.array([np.zeros(3), 'x'], dtype=object)},
     r"key 'seq_000': .*pickle"),
    ({'labels': np.array([0.5]), 'seq_000': np.zeros((40, 18))}, 'expected integers'),
    ({'labels': np.array([1]), 'seq_000': np.full((40, 18), np.nan)},
     r"key 'seq_000': non-finite value in row 0"),
])
def test_bad_npz_files_get_one_line_errors(tmp_path, arrays, message):
    path = tmp_path / 'bad.npz'
    np.savez(path, **arrays)
    with pytest.raises(NuisiFormatError, match=message) as error:
        read_nuisi_sequences(path)
    assert str(error.value).startswith(str(path)) and '\n' not in str(error.value)


def test_not_an_npz_and_cli_exit_codes(tmp_path, nuisi_file, capsys):
    text = tmp_path / 'notes.npz'
    text.write_text('not an archive\n')
    with pytest.raises(NuisiFormatError, match='notes.npz: not an npz file'):
        read_nuisi_sequences(text)
    out, report = tmp_path / 'out.npz', tmp_path / 'report.json'
    assert main(['dataset', '--nuisi', str(text), '--out', str(out),
                 '--report', str(report)]) == 2
    assert 'notes.npz: not an npz file' in capsys.readouterr().err
    assert not out.exists()
    assert main(['dataset', '--nuisi', str(nuisi_file), '--out', str(out),
                 '--report', str(report), '--nuisi-labels', 'handshake']) == 0
    assert '2 episodes written' in capsys.readouterr().out
    assert len(load_episodes(out).episodes) == 2
    assert json.loads(report.read_text())['files'][0]['status'] == 'episode'
    assert main(['dataset', '--nuisi', str(nuisi_file), '--ntu-dir', str(tmp_path),
                 '--out', str(out), '--report', str(report)]) == 2


# Raw Nuitrack streams: one camera per person, each person 1.2 m in front of it.

_BODY_TO_NUITRACK = {
    'head': ('Head',), 'neck': ('Neck',), 'torso': ('SpineMid',), 'waist': ('SpineBase',),
    'left_collar': ('SpineShoulder',), 'right_collar': ('SpineShoulder',),
    'left_shoulder': ('ShoulderLeft',), 'left_elbow': ('ElbowLeft',),
    'left_wrist': ('WristLeft',), 'left_hand': ('HandLeft',),
    'right_shoulder': ('ShoulderRight',), 'right_elbow': ('ElbowRight',),
    'right_wrist': ('WristRight',), 'right_hand': ('HandRight',),
    'left_hip': ('HipLeft',), 'right_hip': ('HipRight',),
}


def nuitrack_lines(joints, start_ms, turn, untracked=()):
    """Text lines of a person (T, 15, 3 body frame) facing a camera, turned by `turn` rad
    about the vertical; frames in `untracked` have nobody."""
    c, s = np.cos(turn), np.sin(turn)
    lines = []
    for k, frame in enumerate(joints):
        stamp = start_ms + round(k * 1000 / FPS)
        if k in untracked:
            lines.append(f'{k},{stamp},0')
            continue
        values = []
        for joint in range(NUM_NUITRACK_JOINTS):
            name = next((n for n, t in NUITRACK.items() if t == joint), None)
            if name not in _BODY_TO_NUITRACK:
                values += [joint, 0, 0, 0, 0, 0, 0, 0]
                continue
            x, y, z = frame[UPPER[_BODY_TO_NUITRACK[name][0]]]
            x, y = c * x - s * y, s * x + c * y
            # Facing the camera: forward is towards it (-depth), the person's left is
            # the camera's right (+x in Nuitrack's axes), up is up.
            real = np.array([y, z + 0.2, 1.2 - x]) * 1000
            values += [joint, 0.75, 0.5, 0.5, real[2], *real]
        lines.append(','.join(str(v) for v in [k, stamp, NUM_NUITRACK_JOINTS] + values))
    return lines


@pytest.fixture
def stream_pair(tmp_path):
    rng = np.random.default_rng(9)
    steps = 360
    people = [body_from_right_arm(*arm_motion(steps, onsets, rng))[0]
              for onsets in ([30, 200], [36, 195])]
    paths = []
    for who, (joints, turn) in enumerate(zip(people, (0.3, -0.2))):
        lines = nuitrack_lines(joints, 1693077907000, turn,
                               untracked={0, 1} if who == 0 else {0})
        path = tmp_path / f'Session_p{who + 1}.txt'
        path.write_text('\n'.join(lines) + '\n')
        paths.append(path)
    return paths


def test_raw_stream_pair_is_cut_into_interactions(stream_pair):
    episodes, report, fps = build_nuitrack_dataset(*stream_pair)
    assert fps == pytest.approx(FPS, rel=0.02)
    assert report['interactions'] == 2 and report['episodes'] == 2, report['files']
    first, second = episodes
    assert first.body_ids == (1, 2) and second.body_ids == (2, 1)
    assert abs(first.onset_frame - 30) <= 3 and abs(second.onset_frame - 195) <= 3
    for episode, decision in zip(episodes, report['files']):
        start, stop = decision['stream_frames']
        assert start <= episode.onset_frame < episode.contact_frame <= stop
        assert episode.performer == NUITRACK_PERFORMER_BASE + 1
        hands = episode.joints[:, :, UPPER['HandRight']]
        assert np.linalg.norm(hands[-1, 0] - hands[-1, 1]) < 0.02
        # Each person's own frame is recovered from their camera: the final hand sits
        # where the simulated reach put it relative to the shoulder.
        for who in (0, 1):
            joints = episode.joints[:, who]
            local = estimate_body_frame(joints).to_body(joints)
            final = local[-1, UPPER['WristRight']] - local[-1, UPPER['ShoulderRight']]
            np.testing.assert_allclose(final, REACH['wrist'], atol=0.03)
    assert first.source.startswith('nuitrack:Session_p1.txt+Session_p2.txt#1')


def test_raw_stream_cli_and_bad_line(stream_pair, tmp_path, capsys):
    out, report = tmp_path / 'raw.npz', tmp_path / 'raw.json'
    assert main(['dataset', '--nuitrack', *map(str, stream_pair), '--out', str(out),
                 '--report', str(report)]) == 0
    assert '2 interactions seen' in capsys.readouterr().out
    assert load_episodes(out).fps == pytest.approx(FPS, rel=0.02)
    lines = stream_pair[1].read_text().splitlines()
    lines[5] = lines[5].rsplit(',', 3)[0]
    stream_pair[1].write_text('\n'.join(lines) + '\n')
    assert main(['dataset', '--nuitrack', *map(str, stream_pair), '--out', str(out),
                 '--report', str(report)]) == 2
    assert 'Session_p2.txt:6: 25 joints need 200 values' in capsys.readouterr().err


def test_gaps_take_the_guess_or_are_interpolated_when_short():
    steps = 12
    joints = np.zeros((steps, 15, 3)) + np.arange(steps)[:, None, None]
    guessed = np.full_like(joints, np.nan)
    joints[3, 5] = np.nan
    guessed[3, 5] = 7.0                       # Nuitrack's own guess
    joints[6:8, 2] = np.nan                   # short gap: interpolated
    joints[2:11, 4] = np.nan                  # long gap: untracked
    tracked = np.ones(steps, dtype=bool)
    filled, states = infer_gaps(joints, guessed, tracked, max_gap=3)
    assert filled[3, 5, 0] == 7.0 and states[3, 5] == 1
    np.testing.assert_allclose(filled[6:8, 2, 0], [6, 7])
    assert states[6:8, 2].tolist() == [1, 1]
    assert (states[2:11, 4] == 0).all() and states[1, 4] == 2


def test_a_shoulder_that_moves_with_the_reach_does_not_turn_the_body_frame():
    # Real shoulders come forward as the arm reaches; the sequence may start mid-reach.
    # A left shoulder mirrored from the median right shoulder turned the frame.
    rng = np.random.default_rng(3)
    shoulder, elbow, wrist = arm_motion(60, [0], rng)
    forward = np.linspace(0.0, 0.06, 60)[:, None] * np.array([1.0, 0.0, 0.0])
    joints, _ = body_from_right_arm(shoulder + forward, elbow, wrist)
    frame = estimate_body_frame(joints)
    np.testing.assert_allclose(frame.rotation, np.eye(3), atol=1e-6)
