"""Outputs appear whole or not at all, and earlier ones survive a run that fails."""
from pathlib import Path
import subprocess
import sys

import pytest

from handshake_ros.cli import train_command
from handshake_ros.cli.main import main
from handshake_ros.core.atomic_files import is_temporary, staged_files
from handshake_ros.core.promp import ProMP
from handshake_ros.dataset import episode_store
from handshake_ros.dataset.build import find_skeleton_files
from handshake_ros.dataset.episode_store import load_episodes
from handshake_ros.learning import training_plots
from handshake_ros.learning.hand_predictor import load_predictor
from handshake_ros.synth.corpus import SynthSettings, write_corpus


@pytest.fixture(scope='module')
def episodes(tmp_path_factory):
    """A corpus small enough to train on in seconds, and its episode file."""
    folder = tmp_path_factory.mktemp('atomic')
    write_corpus(folder / 'corpus', SynthSettings(count=10, seed=4, clean=True))
    path = folder / 'episodes.npz'
    assert main(['dataset', '--ntu-dir', str(folder / 'corpus'), '--out', str(path),
                 '--report', str(folder / 'report.json'), '--quiet']) == 0
    return path


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def test_dataset_failing_while_writing_keeps_the_earlier_outputs(tmp_path, monkeypatch,
                                                                 episodes):
    corpus = episodes.parent / 'corpus'
    out, report = tmp_path / 'e.npz', tmp_path / 'r.json'
    out.write_bytes(b'earlier episodes')
    report.write_text('earlier report')

    def half_written(path, *args, **kwargs):
        Path(path).write_bytes(b'PK\x03\x04 half')
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(episode_store, 'save_episodes', half_written)   # dataset's writer
    args = ['dataset', '--ntu-dir', str(corpus), '--out', str(out), '--report', str(report),
            '--quiet']
    assert main(args) == 2
    assert _snapshot(tmp_path) == {'e.npz': b'earlier episodes', 'r.json': b'earlier report'}
    monkeypatch.undo()
    assert main(args) == 0
    assert len(load_episodes(out).episodes) == 10
    assert sorted(p.name for p in tmp_path.iterdir()) == ['e.npz', 'r.json']


def test_train_overwrite_replaces_files_only_once_training_has_finished(tmp_path, monkeypatch,
                                                                        episodes):
    out = tmp_path / 'models'
    out.mkdir()
    for name in train_command.OUTPUT_FILES:
        (out / name).write_bytes(b'earlier ' + name.encode())
    (out / 'MODEL_CARD.md').write_text('not a training output')
    before = _snapshot(out)
    args = ['train', '--data', str(episodes), '--out', str(out), '--epochs', '1', '--quiet',
            '--overwrite']

    def failing_plot(*args, **kwargs):
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(training_plots, 'plot_promp', failing_plot)   # train's last plot
    assert main(args) == 2
    assert _snapshot(out) == before
    monkeypatch.undo()
    assert main(args) == 0
    after = _snapshot(out)
    assert sorted(after) == sorted(before)
    assert after['MODEL_CARD.md'] == before['MODEL_CARD.md']
    assert all(after[name] != before[name] for name in train_command.OUTPUT_FILES)
    load_predictor(out / 'hand_predictor.npz')
    ProMP.load(out / 'reach_promp.npz')


def test_a_scan_skips_what_a_running_or_killed_job_is_writing(tmp_path):
    write_corpus(tmp_path / 'corpus', SynthSettings(count=2, seed=1, clean=True))
    write_corpus(tmp_path / 'other', SynthSettings(count=3, seed=2, clean=True))
    (tmp_path / 'other').rename(tmp_path / '.corpus.tmp-4242-0123abcd')
    files, unreadable = find_skeleton_files(tmp_path)
    assert {p.parent.name for p in files} == {'corpus'} and len(files) == 2
    assert unreadable == []
    assert is_temporary('.corpus.old-1-89abcdef') and not is_temporary('corpus.tmp')


def test_staging_tidies_after_dead_runs_only(tmp_path):
    gone = subprocess.run([sys.executable, '-c', 'import os; print(os.getpid())'],
                          capture_output=True, text=True, check=True)
    dead = tmp_path / f'.staged.tmp-{int(gone.stdout)}-0123abcd'
    alive = tmp_path / '.staged.tmp-1-0123abcd'  # pid 1 is always running
    for folder in (dead, alive):
        folder.mkdir()
        (folder / 'x.npz').write_text('left behind')
    with staged_files(tmp_path / 'x.npz') as (path,):
        path.write_text('new')
    assert (tmp_path / 'x.npz').read_text() == 'new'
    assert not dead.exists() and alive.exists()
