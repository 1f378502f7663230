import json

import numpy as np
import pytest

from handshake_ros.cli.main import main
from handshake_ros.core.promp import ProMP
from handshake_ros.dataset.build import build_dataset, skeleton_files
from handshake_ros.dataset.episode_store import load_episodes, save_episodes
from handshake_ros.dataset.extraction import ExtractionSettings
from handshake_ros.dataset.subject_split import split_by_performer
from handshake_ros.evaluation.closed_loop import (EpisodeGeometry, evaluate_method, ORACLE,
                                                  robot_placement, run_episode, run_metrics)
from handshake_ros.learning.hand_predictor import load_predictor
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE, PROMP_FILE
from handshake_ros.synth.corpus import SynthSettings, write_corpus


@pytest.fixture(scope='module')
def episodes(tmp_path_factory):
    folder = tmp_path_factory.mktemp('loop')
    write_corpus(folder, SynthSettings(count=10, seed=11, clean=True))
    found, _ = build_dataset(skeleton_files(folder), ExtractionSettings())
    return found


@pytest.fixture(scope='module')
def models():
    folder = default_model_dir()
    return ProMP.load(folder / PROMP_FILE), load_predictor(folder / PREDICTOR_FILE)


@pytest.mark.parametrize('robot', ['pepper', 'elenoide', 'romeo'])
def test_two_episodes_per_robot_meet_the_hand_within_limits(robot, episodes, models):
    promp, predictor = models
    profile = load_profile(robot)
    kinematics = profile.kinematics()
    placement = profile.placement
    runs = []
    for episode in episodes:
        run = run_episode(episode, 'promp_lstm', profile, kinematics, promp, predictor,
                          placement)
        if run.reachable:
            runs.append(run)
        if len(runs) == 2:
            break
    assert len(runs) == 2
    for run in runs:
        assert run.violations == 0
        assert np.all(run.commands >= profile.lower - 1e-9)
        assert np.all(run.commands <= profile.upper + 1e-9)
        # The hand is at the partner's when the partner's hand arrives, and stays there
        # during the hold. (5 cm: the calibrated synthetic people reach in 0.6-1.8 s,
        # the responder in as little as 0.45 s; Pepper's first two reachable partners
        # here end 3.8 and 3.1 cm away, its mean over 43 reachable held-out partners is
        # 1.7 cm: results/evaluation.json.)
        metrics = run_metrics(run, 1 / 30)
        assert metrics['final_error_m'] < 0.05
        assert np.linalg.norm(run.end_effector[-1] - run.partner_hand[-1]) < 0.05
        assert abs(metrics['arrival_delay_s']) < 0.5
    summary = evaluate_method(runs, 1 / 30)
    assert summary['episodes'] == 2 and summary['limit_violations'] == 0


def test_evaluate_command_writes_report_and_plots(tmp_path, episodes):
    data = tmp_path / 'e.npz'
    save_episodes(data, episodes, 30.0)
    out = tmp_path / 'eval'
    assert main(['evaluate', '--robot', 'pepper', '--data', str(data), '--out', str(out),
                 '--episodes', '2', '--quiet']) == 0
    report = json.loads((out / 'evaluation.json').read_text())
    pepper = report['robots']['pepper']
    # The interaction figure shows a typical reachable partner (the demo's rule: the
    # median by final error, the jerkiest left out), and the report names it.
    shown = pepper['shown_episode']
    assert shown['reachable'] and shown['method'] == 'promp_lstm'
    assert shown['source'] in {e.source for e in episodes}
    for method in ('promp_lstm', 'promp_tracked', 'straight_line'):
        block = pepper[method]['all_episodes']
        assert block['episodes'] == 2
        for key in ('final_error_m', 'arrival_delay_s', 'onset_delay_s', 'max_jerk'):
            assert set(block[key]) == {'mean', 'std', 'median', 'p95'}
        assert block['limit_violations'] == 0
    for name in ('interaction_pepper.png', 'spatial_pepper.png'):
        assert (out / name).stat().st_size > 0
    assert main(['evaluate', '--data', str(data), '--out', str(out), '--methods',
                 'teleport']) == 2


def test_fit_placement_prints_the_fitted_base_position(tmp_path, episodes, models, capsys):
    data = tmp_path / 'e.npz'
    save_episodes(data, episodes, 30.0)
    assert main(['evaluate', '--robot', 'pepper', '--data', str(data), '--fit-placement',
                 '--test-fraction', '0.3']) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith('pepper: placement base_xyz [')
    printed = np.array(json.loads(line.split('base_xyz ')[1].split(' (')[0]))
    promp, _ = models
    profile = load_profile('pepper')
    loaded = load_episodes(data)
    train, _ = split_by_performer(loaded.performers, 0.3, 0)
    fitted = robot_placement(profile, profile.kinematics(), promp,
                             [loaded.episodes[i] for i in train])
    np.testing.assert_allclose(printed, np.round(fitted, 2))


def test_evaluate_settings_for_ablations_are_parsed_by_type_and_checked():
    from handshake_ros.cli.evaluate_command import controller_settings
    settings = controller_settings(['velocity_timing=false', 'horizon=3',
                                    'expected_duration=1.2', 'reachable_bounds=True'])
    assert settings.velocity_timing is False and settings.reachable_bounds is True
    assert settings.horizon == 3 and settings.expected_duration == 1.2
    for bad, message in (('speed=2', 'NAME one of'), ('horizon=1.5', 'must be an integer'),
                         ('velocity_timing=0', 'true or false'), ('horizon', 'NAME=VALUE'),
                         ('horizon=0', 'horizon must be >= 1')):
        with pytest.raises(ValueError, match=message):
            controller_settings([bad])


def test_a_known_onset_starts_the_robot_sooner_than_the_detector(episodes, models):
    promp, predictor = models
    profile = load_profile('pepper')
    kinematics = profile.kinematics()
    delays = {}
    for known in (False, True):
        run = run_episode(episodes[0], 'promp_lstm', profile, kinematics, promp, predictor,
                          profile.placement, known_onset=known)
        delays[known] = run_metrics(run, 1 / 30)['onset_delay_s']
    # The detector needs several frames of motion; told the onset, the robot starts
    # within the frames its hand takes to move START_RADIUS.
    assert delays[True] < delays[False] - 0.1


def test_known_onset_reports_the_onset_from_its_time_on():
    from handshake_ros.control.motion_onset import KnownOnset
    onset = KnownOnset(0.5)
    assert onset.update(0.4, np.zeros(3)) is None and not onset.started
    assert onset.update(0.5, np.zeros(3)) == 0.5 and onset.started
    assert onset.update(0.9, np.ones(3)) == 0.5
    onset.reset()
    assert not onset.started and onset.update(0.6, np.zeros(3)) == 0.5


def test_the_oracle_method_is_told_the_true_final_hand_at_every_frame(
        episodes, models, capsys):
    promp, predictor = models
    profile = load_profile('pepper')
    placement = profile.placement
    episode = episodes[0]
    oracle = run_episode(episode, ORACLE, profile, profile.kinematics(), promp, predictor,
                         placement)
    lstm = run_episode(episode, 'promp_lstm', profile, profile.kinematics(), promp,
                       predictor, placement)
    final = EpisodeGeometry(episode).partner_final_hand() - placement
    np.testing.assert_allclose(oracle.predicted, np.tile(final, (len(oracle.predicted), 1)),
                               atol=1e-9)
    assert not np.allclose(lstm.predicted, oracle.predicted, atol=1e-3)
    assert oracle.violations == 0
    assert main(['evaluate', '--data', 'x.npz', '--out', 'y', '--methods', 'telepathy']) == 2
    assert 'promp_oracle' in capsys.readouterr().err
