import json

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
