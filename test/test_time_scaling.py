import numpy as np
import pytest

from handshake_ros.control.reaching_controller import ControllerSettings, make_controller
from handshake_ros.control.time_scaling import (horizon_phases, least_segment_times,
                                                MAX_SPEEDUP, SEGMENTS, speedup)
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.core.promp import ProMP
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.share_files import default_model_dir, PROMP_FILE


def min_jerk_path(distance):
    """A one-joint minimum-jerk path of `distance` rad over phase."""
    return lambda phases: distance * min_jerk(np.asarray(phases))[:, None]


def test_a_robot_the_nominal_timing_never_limits_keeps_it_exactly():
    rate, period = 1 / 1.0, 1 / 30
    phases = horizon_phases(min_jerk_path(1.0), 0.2, rate, np.array([10.0]), period, 5)
    np.testing.assert_array_equal(phases, np.minimum(0.2 + rate * period * np.arange(1, 6), 1))
    assert horizon_phases(min_jerk_path(1.0), 1.0, rate, np.array([0.1]), period, 3).tolist() \
        == [1.0, 1.0, 1.0]


@pytest.mark.parametrize('limit', [1.5, 1.8])
def test_the_speedup_makes_the_limited_rest_take_the_nominal_time(limit):
    # A 1 rad minimum-jerk reach over 1 s peaks at 1.875 rad/s: limits below that bind
    # in the middle, and the rest must go faster elsewhere to end on time.
    rate, grid = 1.0, np.linspace(0.0, 1.0, SEGMENTS + 1)
    least = least_segment_times(min_jerk_path(1.0)(grid), np.array([limit]))
    factor = speedup(np.diff(grid), least, rate)
    assert factor > 1.0
    total = np.maximum(np.diff(grid) / (rate * factor), least).sum()
    assert total == pytest.approx(1.0 / rate)


def test_a_reach_too_far_for_the_limits_goes_as_fast_as_its_easiest_segment():
    rate, grid = 1.0, np.linspace(0.0, 1.0, SEGMENTS + 1)
    least = least_segment_times(min_jerk_path(2.0)(grid), np.array([1.0]))
    assert least.sum() >= 1.0 / rate   # 2 rad at 1 rad/s cannot be done in 1 s
    widths = np.diff(grid)
    free = least < widths / rate
    expected = min(np.max(widths[free] / rate / least[free]), MAX_SPEEDUP)
    assert 1.0 < speedup(widths, least, rate) == pytest.approx(expected)


def test_the_speedup_is_capped_even_where_the_arm_need_not_move():
    widths = np.full(4, 0.25)
    with np.errstate(all='raise'):
        # Segment 0 needs no motion, the others cannot be done in time.
        assert speedup(widths, np.array([0.0, 0.6, 0.6, 0.1]), 1.0) == MAX_SPEEDUP
        # Just enough time: the factor that makes it grows without bound, capped.
        assert speedup(widths, np.array([0.01, 0.49, 0.49, 0.01]), 1.0) == MAX_SPEEDUP
    phases = horizon_phases(min_jerk_path(3.0), 0.0, 1.0, np.array([1.0]), 1 / 30, 5)
    np.testing.assert_allclose(np.diff(phases), MAX_SPEEDUP / 30)


def test_a_slow_robot_moves_sooner_and_still_within_its_limits():
    profile = load_profile('elenoide')
    kinematics, promp = profile.kinematics(), ProMP.load(default_model_dir() / PROMP_FILE)
    goal = kinematics.forward(profile.to_robot(promp.marginal(1.0)[0]))
    start = goal + np.array([0.25, 0.1, -0.3])
    moved = {}
    for timing in (False, True):
        controller = make_controller('promp_lstm', profile, promp, kinematics,
                                     ControllerSettings(velocity_timing=timing))
        state = profile.rest.copy()
        for k in range(40):
            hand = start + min_jerk(k / 32) * (goal - start)
            command = controller.step(k / 30, goal, hand, state)
            step = np.abs(command.horizon - np.vstack([state, command.horizon[:-1]]))
            assert np.all(step <= profile.max_velocity / 30 + 1e-12)
            assert np.all(command.positions >= profile.lower)
            assert np.all(command.positions <= profile.upper)
            state = command.positions
            if k == 20:
                moved[timing] = np.linalg.norm(kinematics.forward(state) - kinematics.forward(
                    profile.rest))
    assert moved[True] > moved[False]
