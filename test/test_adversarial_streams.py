"""The property run's short form: hostile skeleton streams give nothing unsafe.

The long form (2 000 streams per robot) is `python -m
handshake_ros.evaluation.adversarial_streams`."""
import numpy as np
import pytest

from handshake_ros.benchmarks.pipeline import skeleton_episodes, synthetic_recordings
from handshake_ros.control.command_guard import CommandGuard
from handshake_ros.control.reaching_controller import ReachingController
from handshake_ros.core.promp import ProMP
from handshake_ros.evaluation.adversarial_streams import (abuse, failures, KINDS, property_run,
                                                          run_stream)
from handshake_ros.learning.hand_predictor import load_predictor
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE, PROMP_FILE


@pytest.fixture(scope='module')
def results():
    return property_run(['pepper', 'elenoide'], streams=2 * len(KINDS), frames=80, seed=3)


def test_hostile_streams_give_no_exception_no_nan_and_no_limit_violation(results):
    assert set(results) == {'pepper', 'elenoide'}
    for kinds in results.values():
        assert set(kinds) == set(KINDS)
        for counts in kinds.values():
            assert counts['commands'] == 2 * 80 and counts['setpoints'] > 0
    assert failures(results) == 0, results


def test_every_kind_of_abuse_changes_the_stream():
    rng = np.random.default_rng(0)
    stamps = np.arange(30) / 30.0
    joints = np.random.default_rng(1).normal(0.0, 0.3, (30, 15, 3))
    for kind in KINDS:
        new_stamps, new_joints = abuse(kind, stamps, joints, rng)
        assert new_joints.shape == joints.shape and new_stamps.shape == stamps.shape
        assert not (np.array_equal(new_stamps, stamps) and
                    np.array_equal(new_joints, joints, equal_nan=True)), kind
    with pytest.raises(ValueError, match='unknown stream kind'):
        abuse('nice', stamps, joints, rng)


@pytest.fixture(scope='module')
def pepper_stream(tmp_path_factory):
    """One plausible stream for Pepper (stamps, joints), the models and the profile."""
    profile = load_profile('pepper')
    paths = synthetic_recordings(tmp_path_factory.mktemp('adversarial'), count=1, seed=4)
    model = load_predictor(default_model_dir() / PREDICTOR_FILE)
    promp = ProMP.load(default_model_dir() / PROMP_FILE)
    return skeleton_episodes(paths, profile)[0], profile, model, promp


def test_a_controller_that_jumps_is_caught_and_the_guard_still_holds_the_limits(
        monkeypatch, pepper_stream):
    (stamps, joints), profile, model, promp = pepper_stream
    original = ReachingController.step

    def jumpy(self, *args, **kwargs):
        command = original(self, *args, **kwargs)
        command.horizon[:] += 0.5
        return command
    monkeypatch.setattr(ReachingController, 'step', jumpy)
    counts = run_stream(stamps, joints, profile, model, promp)
    assert counts['command_too_fast'] + counts['command_outside'] >= counts['commands'] > 0
    assert counts['setpoint_too_fast'] == counts['setpoint_outside'] == 0, counts
    # Without the guard's clamps the setpoints would be unsafe too.
    monkeypatch.setattr(CommandGuard, 'setpoint', lambda self, now, current, period:
                        self._wanted(now, np.asarray(current, dtype=float)))
    unguarded = run_stream(stamps, joints, profile, model, promp)
    assert unguarded['setpoint_too_fast'] + unguarded['setpoint_outside'] > 0, unguarded


def test_the_run_catches_a_controller_that_lets_nan_out(monkeypatch, pepper_stream):
    (stamps, joints), profile, model, promp = pepper_stream
    original = ReachingController.step

    def leaky(self, *args, **kwargs):
        command = original(self, *args, **kwargs)
        command.horizon[-1, 0] = np.nan
        return command
    monkeypatch.setattr(ReachingController, 'step', leaky)
    counts = run_stream(stamps, joints, profile, model, promp)
    assert counts['non_finite'] == counts['commands'] > 0, counts
