import json
import os

import numpy as np
import pytest

from handshake_ros.cli.main import main
from handshake_ros.dataset.episode_store import load_episodes


def test_synth_then_dataset(tmp_path, capsys):
    data = tmp_path / 'd'
    assert main(['synth', '--out', str(data), '--count', '6', '--seed', '1',
                 '--defect-share', '0.5', '--quiet']) == 0
    assert 'wrote 6 recordings (3 with defects)' in capsys.readouterr().out
    manifest = json.loads((data / 'manifest.json').read_text())
    assert len(manifest['files']) == 6
    out, report_path = tmp_path / 'e.npz', tmp_path / 'r.json'
    assert main(['dataset', '--ntu-dir', str(data), '--out', str(out), '--report',
                 str(report_path), '--quiet']) == 0
    report = json.loads(report_path.read_text())
    for key in ('files_seen', 'episodes', 'rejected'):
        assert key in report
    expected = sum(1 for t in manifest['files'].values() if t['expected_rejection'])
    assert sum(report['rejected'].values()) == expected
    episodes = load_episodes(out)
    assert len(episodes.episodes) == report['episodes'] == 6 - expected
    assert all(np.isfinite(e.joints).all() for e in episodes.episodes)

    truth_args = ['dataset', '--ntu-dir', str(data), '--out', str(out), '--report',
                  str(report_path), '--quiet', '--truth', str(data / 'manifest.json')]
    assert main(truth_args) == 0
    truth = json.loads(report_path.read_text())['truth']
    assert truth['mismatches'] == [] and truth['onset_error_frames']['max_abs'] <= 6
    name = next(n for n, t in manifest['files'].items() if t['expected_rejection'] is None)
    manifest['files'][name]['expected_rejection'] = 'left_hand'
    (data / 'manifest.json').write_text(json.dumps(manifest))
    assert main(truth_args) == 1
    assert '1 decision mismatches' in capsys.readouterr().out


@pytest.mark.parametrize('argv, message', [
    (['synth', '--out', 'x', '--count', '0'], 'count must be at least 1'),
    (['dataset', '--ntu-dir', '/nonexistent', '--out', 'e.npz', '--report', 'r.json'],
     '/nonexistent'),
])
def test_errors_are_reported_not_raised(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f'handshake {argv[0]}: error:') and message in err


@pytest.mark.parametrize('command', ['synth', 'dataset'])
def test_help_explains(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, '--help'])
    assert info.value.code == 0
    assert 'NTU' in capsys.readouterr().out


@pytest.fixture()
def small_corpus(tmp_path):
    data = tmp_path / 'd'
    assert main(['synth', '--out', str(data), '--count', '2', '--seed', '3', '--quiet',
                 '--clean']) == 0
    return data


def run_dataset(tmp_path, data, *extra):
    return main(['dataset', '--ntu-dir', str(data), '--out', str(tmp_path / 'e.npz'),
                 '--report', str(tmp_path / 'r.json'), '--quiet', *extra])


@pytest.mark.parametrize('content, message', [
    ('{}', 'not a handshake_synth_manifest'),
    ('[1]', 'not a handshake_synth_manifest'),
    ('{"format": "handshake_synth_manifest", "version": 1, "files": {"a": {}}}',
     'must map names'),
    ('not json', 'Expecting value'),
])
def test_bad_manifest_is_refused_before_any_work(tmp_path, capsys, small_corpus, content,
                                                 message):
    bad = tmp_path / 'bad.json'
    bad.write_text(content)
    assert run_dataset(tmp_path, small_corpus, '--truth', str(bad)) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and message in err
    assert not (tmp_path / 'r.json').exists()


def test_skip_list_errors_name_file_and_line(tmp_path, capsys, small_corpus):
    skip = tmp_path / 'skip.txt'
    skip.write_text('# NTU samples\nS001C001P001R001A058\ngarbage\n')
    assert run_dataset(tmp_path, small_corpus, '--skip-list', str(skip)) == 2
    assert f'{skip}:3:' in capsys.readouterr().err


def test_folders_without_usable_files_are_errors(tmp_path, capsys, small_corpus):
    empty = tmp_path / 'empty'
    empty.mkdir()
    assert run_dataset(tmp_path, empty) == 2
    assert 'no .skeleton files' in capsys.readouterr().err
    assert run_dataset(tmp_path, small_corpus, '--action', '57') == 2
    assert 'A057' in capsys.readouterr().err


def test_unreadable_file_is_rejected_not_fatal(tmp_path, small_corpus):
    (small_corpus / 'S001C001P001R001A058.skeleton').symlink_to(tmp_path / 'gone')
    (small_corpus / 'S001C001P002R001A058.skeleton').mkdir()
    assert run_dataset(tmp_path, small_corpus) == 0
    report = json.loads((tmp_path / 'r.json').read_text())
    assert report['rejected'] == {'unreadable_file': 1} and report['episodes'] == 2


def test_train_on_a_tiny_corpus_writes_models_report_and_plots(tmp_path, capsys,
                                                               tiny_episodes):
    episodes = tiny_episodes
    out = tmp_path / 'models'
    assert main(['train', '--data', str(episodes), '--out', str(out), '--epochs', '2',
                 '--quiet']) == 0
    report = json.loads((out / 'training_report.json').read_text())
    for section in (report['predictor']['test_error_m'], report['baselines']['last_observed'],
                    report['baselines']['constant_velocity']):
        assert set(section) == {'25', '50', '75', '100'}
        assert all(np.isfinite(v) and v >= 0 for v in section.values())
    assert report['predictor']['epochs'] == 2 and report['predictor']['train_seconds'] > 0
    assert report['promp']['demos'] == report['data']['episodes']
    assert 'expected_length_frames' in report['baseline_settings']
    assert set(report['data']['validation_performers']).isdisjoint(
        report['data']['train_performers'] + report['data']['test_performers'])
    assert set(report['promp']['reconstruction_rmse_rad']) == {
        'shoulder_pitch', 'shoulder_roll', 'elbow_yaw', 'elbow_roll'}
    assert set(report['data']['train_performers']).isdisjoint(report['data']['test_performers'])
    for name in ('hand_predictor.npz', 'hand_predictor.json', 'reach_promp.npz', 'loss.png',
                 'promp.png'):
        assert (out / name).stat().st_size > 0
    assert 'hand predictor: 2 epochs' in capsys.readouterr().out
    assert report['predictor']['architecture']['motion_frames'] == 4
    # --split-seed: another training seed on the same test performers.
    again = tmp_path / 'again'
    assert main(['train', '--data', str(episodes), '--out', str(again), '--epochs', '1',
                 '--quiet', '--seed', '7', '--split-seed', '0', '--motion-frames', '2']) == 0
    other = json.loads((again / 'training_report.json').read_text())
    assert other['data']['split_seed'] == 0 and report['data']['split_seed'] == 0
    assert other['data']['test_performers'] == report['data']['test_performers']
    assert other['predictor']['settings']['seed'] == 7
    assert other['predictor']['architecture']['motion_frames'] == 2


def test_bench_writes_its_numbers(tmp_path, capsys):
    out = tmp_path / 'bench.json'
    assert main(['bench', '--frames', '300', '--json', str(out)]) == 0
    result = json.loads(out.read_text())
    for stage in ('lstm_step_numpy', 'lstm_step_torch', 'lstm_rerun_history_torch',
                  'fit_200x4', 'condition', 'mean_trajectory_100'):
        numbers = result['stages'][stage]
        assert 0 < numbers['p50_us'] <= numbers['p99_us']
    assert result['speedup_lstm_step_vs_rerun_p50'] > 0
    for stage in ('graph_skeleton_ingest', 'graph_skeleton_ingest_no_cdr'):
        assert result['stages'][stage]['p50_us'] > 0
    goals = {row['goal']: row for row in result['goals']}
    assert {row['met'] for row in goals.values()} <= {True, False}
    assert any('skeleton_ingest' in goal for goal in goals)
    printed = capsys.readouterr().out
    assert 'lstm_step_numpy' in printed and 'goals:' in printed


def test_train_and_bench_refuse_bad_input(tmp_path, capsys, small_corpus):
    broken = tmp_path / 'broken.npz'
    broken.write_bytes(b'PK\x03\x04 truncated')
    assert main(['train', '--data', str(broken), '--out', str(tmp_path / 'm')]) == 2
    assert 'broken.npz' in capsys.readouterr().err
    two = tmp_path / 'two.npz'
    assert run_dataset(tmp_path, small_corpus) == 0
    (tmp_path / 'e.npz').rename(two)
    assert main(['train', '--data', str(two), '--out', str(tmp_path / 'm')]) == 2
    assert 'at least 3' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(['train', '--data', str(two), '--out', str(tmp_path / 'm'), '--basis', 'k99'])
    assert main(['bench', '--models', str(tmp_path), '--frames', '100']) == 2
    assert 'hand_predictor.npz' in capsys.readouterr().err


def test_dataset_without_a_usable_episode_fails_and_writes_no_episode_file(tmp_path, capsys,
                                                                           small_corpus):
    assert run_dataset(tmp_path, small_corpus, '--min-frames', '100000') == 2
    err = capsys.readouterr().err
    assert err.startswith('handshake dataset: error: no usable episode') and 'too_short' in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / 'e.npz').exists()
    report = json.loads((tmp_path / 'r.json').read_text())
    assert report['episodes'] == 0 and report['rejected'] == {'too_short': 2}


def test_dataset_checks_its_output_folders_before_writing(tmp_path, capsys, small_corpus):
    missing = tmp_path / 'no' / 'r.json'
    assert main(['dataset', '--ntu-dir', str(small_corpus), '--out', str(tmp_path / 'e.npz'),
                 '--report', str(missing), '--quiet']) == 2
    assert f'folder {missing.parent} does not exist' in capsys.readouterr().err
    assert not (tmp_path / 'e.npz').exists()
    assert main(['dataset', '--ntu-dir', str(small_corpus), '--out', str(tmp_path / 'e.npz'),
                 '--report', str(tmp_path / 'e.npz'), '--quiet']) == 2
    assert 'the same file twice' in capsys.readouterr().err


def test_dataset_names_the_folders_it_could_not_read(tmp_path, capsys, monkeypatch,
                                                     small_corpus):
    locked = small_corpus / 'locked'
    locked.mkdir()
    scandir = os.scandir

    def refusing(path='.'):
        if not isinstance(path, int) and os.fspath(path) == str(locked):
            raise PermissionError(13, 'Permission denied', os.fspath(path))
        return scandir(path)
    monkeypatch.setattr(os, 'scandir', refusing)
    assert run_dataset(tmp_path, small_corpus) == 0
    assert f'warning: cannot read {locked} (Permission denied)' in capsys.readouterr().err
    report = json.loads((tmp_path / 'r.json').read_text())
    assert report['unreadable_folders'] == [{'folder': str(locked),
                                             'error': 'Permission denied'}]
    assert report['episodes'] == 2


def test_train_refuses_to_replace_model_files_without_overwrite(tmp_path, capsys):
    out = tmp_path / 'models'
    out.mkdir()
    (out / 'reach_promp.npz').write_bytes(b'the earlier ProMP')
    data = tmp_path / 'missing.npz'  # never read: DIR is checked first
    assert main(['train', '--data', str(data), '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert f'{out} already holds reach_promp.npz; give --overwrite' in err
    assert (out / 'reach_promp.npz').read_bytes() == b'the earlier ProMP'
    assert main(['train', '--data', str(data), '--out', str(out / 'reach_promp.npz')]) == 2
    assert 'is a file, not a folder' in capsys.readouterr().err
