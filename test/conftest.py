"""Fixtures several test modules share."""
import pytest

from handshake_ros.cli.main import main
from handshake_ros.dataset.build import skeleton_files
from handshake_ros.synth.corpus import SynthSettings, write_corpus


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    """One clean synthetic handshake (.skeleton), made afresh for each module that asks."""
    folder = tmp_path_factory.mktemp('recording')
    write_corpus(folder, SynthSettings(count=2, seed=5, clean=True))
    return skeleton_files(folder)[0]


@pytest.fixture
def tiny_episodes(tmp_path):
    """An episode file of 10 clean synthetic recordings, made with `handshake synth` and
    `handshake dataset` (its report beside it, r.json)."""
    data = tmp_path / 'd'
    assert main(['synth', '--out', str(data), '--count', '10', '--seed', '4', '--clean',
                 '--quiet']) == 0
    episodes = tmp_path / 'e.npz'
    assert main(['dataset', '--ntu-dir', str(data), '--out', str(episodes), '--report',
                 str(tmp_path / 'r.json'), '--quiet']) == 0
    return episodes
