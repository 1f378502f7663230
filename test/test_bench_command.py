"""`handshake bench`: it runs on few frames and writes the JSON it documents. No timing is
asserted: the numbers depend on the machine."""
import json
import math

import numpy as np
import pytest
import torch

from handshake_ros.benchmarks.pipeline import frame_stream, percentiles, single_threaded
from handshake_ros.cli.bench_command import training_time
from handshake_ros.cli.main import main
from handshake_ros.dataset.build import build_dataset, skeleton_files
from handshake_ros.dataset.episode_store import save_episodes
from handshake_ros.dataset.extraction import ExtractionSettings
from handshake_ros.synth.corpus import SynthSettings, write_corpus

STAGE_NAMES = ('lstm_step', 'blending', 'ik', 'conditioning', 'other', 'total_reaching',
               'onset_frame', 'graph_step', 'graph_skeleton_ingest', 'graph_hand_predictor',
               'graph_promp_conditioner', 'reference_lstm_step', 'reference_ik',
               'reference_conditioning', 'lstm_step_numpy', 'fit_200x4',
               'ik_reference_lbfgsb_pepper', 'condition_shipped_promp')


def _is_percentiles(numbers):
    return (isinstance(numbers, dict) and {'p50_us', 'p99_us'} <= set(numbers)
            and all(isinstance(numbers[k], float) and math.isfinite(numbers[k])
                    for k in ('p50_us', 'p99_us'))
            and 0 <= numbers['p50_us'] <= numbers['p99_us'])


@pytest.fixture(scope='module')
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp('bench') / 'bench.json'
    assert main(['bench', '--frames', '100', '--replay-frames', '40', '--json', str(out)]) == 0
    return json.loads(out.read_text())


def test_bench_json_has_the_documented_schema(bench):
    assert bench['stages'] and all(_is_percentiles(v) for v in bench['stages'].values())
    assert set(STAGE_NAMES) <= set(bench['stages'])
    for key in ('total', 'reference_total'):
        assert _is_percentiles(bench[key])
    assert bench['total']['frames'] == 100
    assert bench['total_source'].startswith('bare controller')
    assert isinstance(bench['speedup_p50'], float) and bench['speedup_p50'] > 0
    grouped = [name for names in bench['stage_groups'].values() for name in names]
    assert sorted(grouped) == sorted(bench['stages'])
    assert bench['stages_not_run'] == []
    assert _is_percentiles(bench['reference']['total_ours_same_frames'])
    assert bench['training'] is None
    probe = bench['machine']['speed_probe_us']
    assert set(probe) == {'before', 'after'} and all(v > 0 for v in probe.values())


def test_bench_sees_every_frame_and_both_approaches_agree(bench):
    graph, memory = bench['graph'], bench['memory']
    assert graph['camera_frames'] == graph['skeletons'] == graph['commands']
    assert graph['timed_frames'] == 100 and graph['dropped'] == {}
    assert memory['frames'] == memory['skeletons'] == memory['commands'] == 40
    assert memory['dropped'] == {} and memory['traced']
    assert memory['rss_peak_after_mb'] >= memory['rss_peak_before_mb'] > 0
    assert memory['traced_peak_mb'] > 0
    # The reference is the same pipeline with the LSTM re-run and L-BFGS-B swapped in:
    # the same frames give nearly the same commands (ours stops the IK after
    # ControllerSettings.ik_iterations per frame, so an out-of-reach target converges
    # over a few frames instead of one: a transient difference of some 0.08 rad).
    assert bench['reference']['frames'] == 100
    assert bench['reference']['max_command_difference_rad'] < 0.1
    assert 0 < bench['input']['reaching_share'] < 1
    assert bench['input']['interactions'] >= 1
    # One onset frame per reach begun in the timed frames.
    assert 1 <= bench['stages']['onset_frame']['frames'] <= bench['input']['interactions']


def test_bench_refuses_bad_options(tmp_path, capsys):
    assert main(['bench', '--frames', '50']) == 2
    assert '--frames' in capsys.readouterr().err
    assert main(['bench', '--training-data', str(tmp_path / 'e.npz')]) == 2
    assert '--training' in capsys.readouterr().err
    assert main(['bench', '--replay-frames', '5']) == 2
    assert main(['bench', '--models', str(tmp_path)]) == 2
    assert 'hand_predictor.npz' in capsys.readouterr().err


def test_frame_stream_restarts_interactions_with_rising_stamps():
    episodes = [(np.arange(3) / 30.0 + 5.0, np.zeros((3, 15, 3))),
                (np.arange(2) / 30.0, np.ones((2, 15, 3)))]
    stream = frame_stream(episodes, 8)
    assert [new for new, _, _ in stream] == [True, False, False, True, False,
                                             True, False, False]
    stamps = [stamp for _, stamp, _ in stream]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    assert stream[3][2][0, 0] == 1.0


def test_percentiles_and_single_threaded_restore():
    assert percentiles([1000.0, 3000.0]) == {'p50_us': 2.0, 'p99_us': 2.98, 'frames': 2}
    assert percentiles([])['p50_us'] is None
    before = torch.get_num_threads()
    with single_threaded() as limited:
        assert torch.get_num_threads() == 1 and limited >= 0
    assert torch.get_num_threads() == before


def test_training_time_runs_handshake_train(tmp_path):
    write_corpus(tmp_path / 'synth', SynthSettings(count=9, seed=3, clean=True))
    settings = ExtractionSettings()
    episodes, _ = build_dataset(skeleton_files(tmp_path / 'synth'), settings)
    data = tmp_path / 'episodes.npz'
    save_episodes(data, episodes, settings.fps, settings.as_dict())
    result = training_time(data, epochs=2)
    assert result['corpus'] == str(data) and result['episodes'] == len(episodes)
    assert result['epochs'] == 2 and result['promp_demos'] > 0
    assert result['train_command_seconds'] >= result['predictor_train_seconds'] >= 0
