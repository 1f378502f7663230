import json

import numpy as np
import pytest
from test_motion_onset import noisy_bodies, partner

from handshake_ros.benchmarks import onset_detection
from handshake_ros.benchmarks.onset_detection import (clairvoyant_frames, human_start_delays,
                                                      idle_stretches, main, MotionOnsetDetector,
                                                      nuitrack_stream, real_summary,
                                                      repetition_onsets, synthetic_reaches,
                                                      synthetic_rests, table)
from handshake_ros.core.kinect_joints import KINECT, UPPER, UPPER_BODY_INDICES
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.dataset.nuitrack_text import NUITRACK_JOINTS


def test_the_bound_falls_with_more_joints_and_never_above_the_detector():
    reaches = synthetic_reaches(6, seed=3)
    for track in reaches:
        hand = clairvoyant_frames(track)
        assert hand == clairvoyant_frames(track, [KINECT['HandRight']])
        assert clairvoyant_frames(track, UPPER_BODY_INDICES) <= hand
        assert clairvoyant_frames(track, range(25)) <= clairvoyant_frames(
            track, UPPER_BODY_INDICES)
        detector = MotionOnsetDetector()
        fired = next(k for k in range(len(track.noisy))
                     if detector.update(k / 30, track.noisy[k]) is not None)
        assert fired - track.onset >= hand - 2   # no detector beats the bound by much


def test_human_start_delays_are_the_responder_after_the_initiator():
    initiator, responder = human_start_delays(5, seed=1)
    assert initiator.shape == responder.shape == (5,)
    assert np.all(initiator > 0) and np.all(responder > initiator)


def test_the_table_has_one_row_per_setting():
    reaches = synthetic_reaches(3, seed=0)
    settings = (('default', MotionOnsetDetector),)
    rests = synthetic_rests(3, seed=0)
    lines = table(reaches, rests, rests, settings)
    assert len(lines) == 3 and lines[2].startswith('default')


def nuitrack_text(bodies, path, period_ms=33.3):
    """Write (T, 15, 3) robot-frame joints (a robot base frame at the camera) as a raw
    Nuitrack text stream: frame, ms, 25 joints of type, confidence, projection, x y z mm."""
    types = {'head': 'Head', 'neck': 'Neck', 'torso': 'SpineMid', 'waist': 'SpineBase',
             'left_collar': 'SpineShoulder', 'right_collar': 'SpineShoulder',
             'left_hip': 'HipLeft', 'right_hip': 'HipRight'}
    for side in ('left', 'right'):
        for part in ('shoulder', 'elbow', 'wrist', 'hand'):
            types[f'{side}_{part}'] = f'{part.title()}{side.title()}'
        types[f'{side}_fingertip'] = f'Hand{side.title()}'
        for part in ('knee', 'ankle', 'foot'):      # legs below the hips
            types[f'{side}_{part}'] = f'Hip{side.title()}'
    lines = []
    for k, joints in enumerate(bodies):
        values = [k, round(1.7e12 + k * period_ms), 25]
        for index, name in enumerate(NUITRACK_JOINTS):
            if name == 'none':
                values += [0] * 8
                continue
            x, y, z = joints[UPPER[types[name]]]
            drop = {'knee': 0.45, 'ankle': 0.85, 'foot': 0.9}.get(name.split('_')[-1], 0.0)
            camera = np.array([-y, z - drop, x]) * 1000.0      # Nuitrack: x right, y up
            values += [index, 0.75, 0.5, 0.5, camera[2], *camera]
        lines.append(','.join(str(v) for v in values))
    path.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    return path


def two_repetitions(seed=0):
    """Idle 2 s, a reach to the held-out posture and back, idle 2 s, again, idle 2 s."""
    rest, out = partner(distance=1.5), partner(hand_out=True, distance=1.5)
    there = min_jerk(np.linspace(0, 1, 30))
    profile = np.concatenate([np.zeros(60), there, np.ones(20), there[::-1],
                              np.zeros(60), there, np.ones(20), there[::-1], np.zeros(60)])
    bodies = rest[None] + profile[:, None, None] * (out - rest)[None]
    return bodies + noisy_bodies(np.zeros_like(rest), len(bodies), seed, sigma=0.002), \
        [60, 200]


def test_the_real_part_finds_idle_stretches_and_repetitions_of_a_stream(tmp_path):
    bodies, onsets = two_repetitions()
    stream = nuitrack_stream(nuitrack_text(bodies, tmp_path / 'p1.txt'))
    assert np.allclose(stream.joints, bodies, atol=1e-6)    # the axes go back right
    stretches = idle_stretches(stream, 30.0, 0.5)
    assert len(stretches) == 3 and stretches[0][0] <= 5 and stretches[-1][1] >= len(bodies) - 5
    found = repetition_onsets(stream, 30.0, stretches)
    assert sorted(found) == [0, 1]
    assert all(abs(found[i] - onset) <= 3 for i, onset in enumerate(onsets))
    real = real_summary([stream], 0.5)
    assert real['repetitions'] == 2 and real['fired'] == 2 and real['missed'] == 0
    assert real['false_starts'] == 0 and real['idle_s'] > 4.0
    assert 0 <= real['delay_frames']['max'] <= 12


def test_a_hand_held_up_still_is_no_idle_stretch(tmp_path):
    bodies = np.repeat(partner(hand_out=True, distance=1.5)[None], 120, axis=0)
    stream = nuitrack_stream(nuitrack_text(bodies, tmp_path / 'up.txt'))
    assert idle_stretches(stream, 30.0, 0.5) == []


def test_main_writes_synthetic_and_real_side_by_side(tmp_path, capsys):
    bodies, _ = two_repetitions(seed=1)
    stream = nuitrack_text(bodies, tmp_path / 'p.txt')
    out = tmp_path / 'onset.json'
    main(['--reaches', '3', '--rests', '4', '--robustness', '2', '--nuitrack', str(stream),
          '--json', str(out)])
    report = json.loads(out.read_text())
    for key in ('reaches', 'source', 'bound_frames', 'start_rule_m', 'human_start_s'):
        assert key in report       # what handshake_ros/evaluation/results_section.py reads
    synthetic, real = report['detector']['synthetic'], report['detector']['real']
    assert synthetic['reaches'] == 3 and synthetic['idle_s'] == pytest.approx(12.0)
    assert real['fired'] == real['repetitions'] == 2
    assert 'real (Nuitrack)' in capsys.readouterr().out


def test_main_skips_the_real_part_without_streams(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(onset_detection, 'DEV_NUITRACK', tmp_path / 'absent')
    out = tmp_path / 'onset.json'
    main(['--reaches', '2', '--rests', '2', '--robustness', '2', '--json', str(out)])
    real = json.loads(out.read_text())['detector']['real']
    assert 'absent' in real['skipped'] and '--nuitrack' in real['skipped']
    assert 'real: skipped' in capsys.readouterr().out


def test_main_names_a_bad_stream(tmp_path, capsys):
    bad = tmp_path / 'bad.txt'
    bad.write_text('0,1700000000000,0\n1,1700000000033,7,1,2\n', encoding='utf-8')
    with pytest.raises(SystemExit):
        main(['--reaches', '2', '--rests', '2', '--robustness', '2', '--nuitrack', str(bad)])
    assert f'{bad}:2' in capsys.readouterr().err


def test_the_results_section_shows_the_detector_synthetic_and_real(tmp_path):
    from handshake_ros.evaluation.results_section import _onset
    bodies, _ = two_repetitions(seed=2)
    stream = nuitrack_text(bodies, tmp_path / 'p.txt')
    main(['--reaches', '3', '--rests', '4', '--robustness', '2', '--nuitrack', str(stream),
          '--json', str(tmp_path / 'onset_benchmark.json')])
    report = json.loads((tmp_path / 'onset_benchmark.json').read_text())
    text = ' '.join(_onset(tmp_path)[0])
    real = report['detector']['real']
    assert 'of 3 fired' in text and 'min of synthetic idle' in text
    assert 'on 2 repetitions of real people' in text
    assert f'{real["delay_s"]["median"]:.3f} s), 2 of 2 fired' in text
    report['detector']['real'] = {'skipped': 'no streams here'}
    (tmp_path / 'onset_benchmark.json').write_text(json.dumps(report))
    assert 'not measured here (no streams here)' in ' '.join(_onset(tmp_path)[0])
