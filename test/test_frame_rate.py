import json

import numpy as np
import pytest

from handshake_ros.cli.main import main
from handshake_ros.dataset.episode_store import load_episodes, save_episodes
from handshake_ros.dataset.extraction import Episode
from handshake_ros.dataset.frame_rate import at_model_rate, resample_episode


def episode_at(fps, seconds=1.0, onset=12):
    """Both people's joints following x = t^2 / 2 (t in s), tracked, at `fps`."""
    count = int(round(seconds * fps)) + 1
    t = np.arange(count) / fps
    joints = np.zeros((count, 2, 15, 3))
    joints[..., 0] = 0.5 * t[:, None, None] ** 2
    joints[..., 2] = 0.3
    return Episode(source=f'made_{fps:g}', performer=1, setup=1, camera=1, replication=1,
                   joints=joints, tracking=np.full((count, 2, 15), 2, np.int8),
                   body_ids=(1, 2), onset_frame=onset, contact_frame=onset + count - 1,
                   person_onset_frames=(onset, onset + 6))


@pytest.mark.parametrize('fps', [60.0, 15.0, 100.0])
def test_an_episode_comes_to_30_fps_with_its_ends_and_frame_indices(fps):
    source = episode_at(fps)
    episode = resample_episode(source, fps)
    assert len(episode.joints) == 31
    t = np.arange(31) / 30.0
    # Linear interpolation of a parabola sampled at `fps`: within (dt^2 / 8).
    assert np.abs(episode.joints[:, 0, 0, 0] - 0.5 * t ** 2).max() <= 0.5 / fps ** 2 / 4 + 1e-12
    np.testing.assert_array_equal(episode.joints[0], source.joints[0])
    np.testing.assert_array_equal(episode.joints[-1], source.joints[-1])   # the contact
    ratio = 30.0 / fps
    assert episode.onset_frame == round(12 * ratio)
    assert episode.contact_frame == episode.onset_frame + 30
    assert episode.person_onset_frames == (round(12 * ratio), round(18 * ratio))
    assert episode.tracking.shape == (31, 2, 15) and episode.tracking.dtype == np.int8


def test_a_missing_joint_between_the_new_frames_does_not_spread():
    source = episode_at(60.0)
    source.joints[7, 0, 3] = np.nan      # an odd frame: no 30 fps frame falls on it
    episode = resample_episode(source, 60.0)
    assert np.isfinite(episode.joints).all()
    source.joints[8, 0, 3] = np.nan      # an even one: that frame keeps it missing
    assert np.isnan(resample_episode(source, 60.0).joints[4, 0, 3]).all()


def test_a_rate_within_one_percent_is_left_as_it_is():
    source = episode_at(29.97)
    episodes, fps = at_model_rate([source], 29.97)
    assert fps == 29.97 and episodes[0] is source


def test_dataset_files_at_another_rate_train_at_30_fps(tmp_path, capsys, tiny_episodes):
    loaded = load_episodes(tiny_episodes)
    fast = tmp_path / 'fast.npz'       # as a 60 Hz system would have recorded them
    save_episodes(fast, [resample_episode(e, 30.0, to_fps=60.0) for e in loaded.episodes],
                  60.0, loaded.settings)
    out = tmp_path / 'models'
    capsys.readouterr()
    assert main(['train', '--data', str(fast), '--out', str(out), '--epochs', '1',
                 '--quiet']) == 0
    assert "episodes at 60 fps, resampled to the models' 30 fps" in capsys.readouterr().out
    report = json.loads((out / 'training_report.json').read_text())
    assert report['data']['fps'] == 30.0
    lengths = [len(e.joints) for e in loaded.episodes]
    assert report['predictor']['sequences']['train'] + report['predictor']['sequences'][
        'validation'] + report['predictor']['sequences']['test'] == 2 * len(lengths)
