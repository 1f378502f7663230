import numpy as np
import pytest

from handshake_ros.control.motion_onset import KnownOnset, MotionOnsetDetector
from handshake_ros.control.reaching_controller import (ControllerSettings, make_controller,
                                                       METHODS)
from handshake_ros.control.target_blending import blend_target, tracked_weight
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.core.promp import ProMP
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.share_files import default_model_dir, PROMP_FILE


@pytest.fixture(scope='module')
def pepper():
    profile = load_profile('pepper')
    return profile, profile.kinematics(), ProMP.load(default_model_dir() / PROMP_FILE)


def test_blending_weights():
    assert tracked_weight(0.0) < 1e-6
    assert tracked_weight(0.67) == pytest.approx(0.5)
    assert tracked_weight(2 * 0.67) > 1 - 1e-6
    assert tracked_weight(-1e6) == 0.0 and tracked_weight(1e6) == 1.0
    predicted, tracked = np.zeros(3), np.ones(3)
    assert blend_target(predicted, tracked, 0.67) == pytest.approx(np.full(3, 0.5))
    assert blend_target(None, tracked, 0.0) == pytest.approx(tracked)


def test_onset_is_found_soon_after_the_hand_starts_moving():
    rng = np.random.default_rng(0)
    detector = MotionOnsetDetector()
    start, goal, onset_frame = np.zeros(3), np.array([0.4, 0.1, 0.3]), 15
    found = None
    for k in range(60):
        s = min_jerk((k - onset_frame) / 33)
        found = detector.update(k / 30, start + s * (goal - start) + rng.normal(0, 0.01, 3))
        if k < onset_frame:
            assert found is None   # noise alone never starts the reach
    assert found is not None and 0 <= found - onset_frame / 30 <= 0.3


def run_reach(method, profile, kinematics, promp, frames=50, seed=0, noise=0.005):
    rng = np.random.default_rng(seed)
    controller = make_controller(method, profile, promp, kinematics)
    goal = kinematics.forward(profile.to_robot(promp.marginal(1.0)[0])) + [0.02, 0.0, 0.03]
    start = goal + np.array([0.3, 0.1, -0.25])
    state, commands = profile.rest.copy(), []
    for k in range(frames):
        hand = start + min_jerk((k - 5) / 32) * (goal - start) + rng.normal(0, noise, 3)
        command = controller.step(k / 30, goal, hand, state)
        commands.append(command)
        state = command.positions   # a perfect robot
    return goal, commands, controller


@pytest.mark.parametrize('overshoot', [0.0, 0.02])
def test_the_phase_is_done_when_the_hand_arrives_though_the_prediction_overshoots(
        pepper, overshoot):
    # Progress is measured towards the target (the prediction blended into the tracked
    # hand): a prediction 2 cm beyond where the hand stops must not hold the reach back
    # (against the raw prediction the phase ended at 0.91 here).
    profile, kinematics, promp = pepper
    controller = make_controller('promp_lstm', profile, promp, kinematics)
    goal = kinematics.forward(profile.to_robot(promp.marginal(1.0)[0]))
    start = goal + np.array([0.3, 0.1, -0.25])
    predicted = goal + overshoot * (goal - start) / np.linalg.norm(goal - start)
    state = profile.rest.copy()
    onset, arrival = 5, 5 + 30
    for k in range(arrival + 1):
        hand = start + min_jerk((k - onset) / 30) * (goal - start)
        command = controller.step(k / 30, predicted, hand, state)
        state = command.positions
    assert command.phase > 0.99, command.phase


@pytest.mark.parametrize('method', METHODS)
def test_reaches_the_hand_within_limits(pepper, method):
    profile, kinematics, promp = pepper
    goal, commands, _ = run_reach(method, profile, kinematics, promp)
    final = kinematics.forward(commands[-1].positions)
    assert np.linalg.norm(final - goal) < 0.03
    previous = profile.rest
    for command in commands:
        assert np.all(command.positions >= profile.lower - 1e-12)
        assert np.all(command.positions <= profile.upper + 1e-12)
        speed = np.abs(command.positions - previous) * 30
        assert np.all(speed <= profile.max_velocity + 1e-9)
        previous = command.positions
    assert not commands[0].reaching and commands[-1].reaching


def test_each_frame_starts_from_the_learnt_prior(pepper):
    profile, kinematics, promp = pepper
    _, _, controller = run_reach('promp_lstm', profile, kinematics, promp, frames=20)
    prior_mean, prior_cov = controller.prior.mean_w.copy(), controller.prior.cov_w.copy()
    state = profile.rest + 0.05
    for _ in range(10):
        # (the warm-started IK may take a few frames to converge on a new target)
        controller.step(1.0, np.array([0.2, -0.2, 0.0]), np.array([0.2, -0.2, 0.0]), state)
    first = controller.step(1.0, np.array([0.2, -0.2, 0.0]), np.array([0.2, -0.2, 0.0]), state)
    for _ in range(5):
        again = controller.step(1.0, np.array([0.2, -0.2, 0.0]), np.array([0.2, -0.2, 0.0]),
                                state)
    assert np.array_equal(controller.prior.mean_w, prior_mean)
    assert np.array_equal(controller.prior.cov_w, prior_cov)
    # The same inputs give the same command: nothing accumulates across frames.
    assert again.positions == pytest.approx(first.positions, abs=1e-6)


@pytest.mark.parametrize('robot', ['pepper', 'elenoide'])   # fast and slow joints
def test_random_and_bad_inputs_never_produce_unsafe_commands(pepper, robot):
    profile = load_profile(robot)
    kinematics, promp = profile.kinematics(), pepper[2]
    rng = np.random.default_rng(1)
    reached = 0
    for method in METHODS:
        controller = make_controller(method, profile, promp, kinematics)
        state = profile.rest.copy()
        hand = rng.normal(0, 0.3, 3)
        for k in range(240):
            # A wandering hand (it starts reaches), jumps, bad frames, wild predictions.
            hand = hand + rng.normal(0, 0.015, 3)
            if rng.random() < 0.03:
                hand = rng.normal(0, 0.5, 3)
            tracked = hand if rng.random() > 0.1 else np.array([np.nan, 0.0, np.inf])
            predicted = rng.normal(0, 0.5, 3) if rng.random() < 0.8 else None
            if rng.random() < 0.02:
                controller.reset()
            command = controller.step(k / 30, predicted, tracked, state)
            reached += command.reaching
            assert np.isfinite(command.horizon).all()
            assert np.all(command.horizon >= profile.lower - 1e-12)
            assert np.all(command.horizon <= profile.upper + 1e-12)
            steps = np.diff(np.vstack([state, command.horizon]), axis=0)
            assert np.all(np.abs(steps) <= profile.max_velocity / 30 + 1e-9)
            state = command.positions
    assert reached > 100   # most frames are reaching ones, not only the rest
    with pytest.raises(ValueError, match='joint state'):
        controller.step(0.0, None, np.zeros(3), np.full(4, np.nan))


def test_bad_settings_and_methods():
    with pytest.raises(ValueError, match='expected_duration'):
        ControllerSettings(expected_duration=0)
    with pytest.raises(ValueError, match='unknown method'):
        make_controller('teleport', None, None, None)


def test_before_an_onset_the_arm_returns_slowly_to_rest(pepper):
    profile, kinematics, promp = pepper
    controller = make_controller('promp_lstm', profile, promp, kinematics)
    state = np.clip(profile.rest + np.array([-0.6, -0.3, -0.5, 0.6]), profile.lower,
                    profile.upper)
    hand = np.array([0.6, 0.0, -0.2])
    speed = ControllerSettings().rest_return_speed * profile.max_velocity / 30
    for k in range(400):                       # a partner standing still
        command = controller.step(k / 30, hand, hand, state)
        assert not command.reaching
        assert np.all(np.abs(command.positions - state) <= speed + 1e-12)
        state = command.positions
    np.testing.assert_allclose(state, profile.rest, atol=1e-9)
    hold = make_controller('promp_lstm', profile, promp, kinematics,
                           ControllerSettings(rest_return_speed=0.0))
    away = profile.rest + np.array([0.1, -0.05, 0.1, 0.1])   # within the limits
    np.testing.assert_allclose(hold.step(0.0, hand, hand, away).positions, away)


def _lagging_reach(profile, kinematics, promp, settings, hold_after=None, frames=60):
    """A reach on an arm that follows its commands with a first-order lag (0.15 s);
    `hold_after` frames in, something holds the arm still."""
    controller = make_controller('promp_lstm', profile, promp, kinematics, settings)
    goal = kinematics.forward(profile.to_robot(promp.marginal(1.0)[0])) + [0.02, 0.0, 0.03]
    start = goal + np.array([0.3, 0.1, -0.25])
    state, commands, states = profile.rest.copy(), [], []
    blend = 1.0 - np.exp(-(1 / 30) / 0.15)
    for k in range(frames):
        hand = start + min_jerk((k - 5) / 32) * (goal - start)
        command = controller.step(k / 30, goal, hand, state)
        commands.append(command.positions)
        if hold_after is None or k < hold_after:
            state = state + blend * (command.positions - state)
        states.append(state.copy())
    return np.array(commands), np.array(states)


def test_a_lagging_arm_is_planned_from_its_commands_and_a_held_one_from_where_it_is():
    profile = load_profile('elenoide')
    kinematics = profile.kinematics()
    promp = ProMP.load(default_model_dir() / PROMP_FILE)
    step = profile.max_velocity / 30 + 1e-9
    stream, stream_states = _lagging_reach(profile, kinematics, promp, ControllerSettings())
    measured, measured_states = _lagging_reach(
        profile, kinematics, promp, ControllerSettings(command_tracking_tolerance=0.0))
    # Planned from the measured arm, each command is one step from where the arm lags
    # behind: the arm creeps. Planned from the command stream, it gets much farther in
    # the same time.
    travel = np.abs(stream_states[40] - profile.rest).sum()
    assert travel > 1.5 * np.abs(measured_states[40] - profile.rest).sum()
    # From the stream the commands keep to the velocity limits command to command; from
    # the measured arm only step by step from where the arm was (and may jump between
    # commands).
    assert np.all(np.abs(np.diff(stream, axis=0)) <= step)
    assert np.all(np.abs(measured[1:] - measured_states[:-1]) <= step)
    # An arm held still falls behind beyond the tolerance: the commands come back to it
    # (within the velocity limits) instead of running away from it.
    held, held_states = _lagging_reach(profile, kinematics, promp, ControllerSettings(),
                                       hold_after=15, frames=90)
    assert np.all(np.abs(np.diff(held, axis=0)) <= step)
    gap = np.abs(held - held_states).max(axis=1)
    assert gap[-1] < ControllerSettings().command_tracking_tolerance + 0.05


def test_the_commanded_posture_now_is_np_interp_of_the_last_command_on_every_joint():
    """The vectorised interpolation gives np.interp's numbers exactly (knots included)."""
    from types import SimpleNamespace

    from handshake_ros.control.reaching_controller import _ControllerBase
    rng = np.random.default_rng(0)
    period = 1 / 30
    for _ in range(300):
        times = rng.uniform(0, 10) + period * np.arange(1, 6)
        last = SimpleNamespace(times=times, start=rng.normal(size=4),
                               horizon=rng.normal(size=(5, 4)))
        controller = SimpleNamespace(_last_command=last, settings=SimpleNamespace(
            command_tracking_tolerance=0.35, frame_period=period))
        knots = np.concatenate([[times[0] - period], times])
        points = np.vstack([last.start[None], last.horizon])
        for time in [*knots, *rng.uniform(knots[0], knots[-1], 5)]:
            expected = [np.interp(time, knots, points[:, j]) for j in range(4)]
            assert np.array_equal(_ControllerBase._commanded_now(controller, time), expected)
        assert _ControllerBase._commanded_now(controller, knots[-1] + 1e-9) is None
        assert _ControllerBase._commanded_now(controller, knots[0] - 1e-9) is None


def _hold_on(profile, kinematics, promp, goal, settings, frames=60):
    """A perfect arm reaching for a hand that is already still at `goal`; the hand's
    final distance from it."""
    controller = make_controller('promp_lstm', profile, promp, kinematics, settings,
                                 KnownOnset(0.0))
    state = profile.rest.copy()
    for k in range(frames):
        state = controller.step(k / 30, goal, goal, state).positions
    return float(np.linalg.norm(kinematics.forward(state) - goal))


def test_the_arm_ends_on_a_still_hand_near_a_joint_limit(pepper):
    # Pepper's hand in front of its midline needs the shoulder roll at its limit: with
    # the IK solution observed under its Laplace covariance (the ProMP's prior counted
    # twice) the final posture stayed between the solution and the prior's mean, 13 mm
    # off (a synthetic partner of the closed-loop evaluation).
    profile, kinematics, promp = pepper
    goal = np.array([0.1383, -0.0034, -0.0187])
    assert _hold_on(profile, kinematics, promp, goal, ControllerSettings()) < 0.002
    assert _hold_on(profile, kinematics, promp, goal,
                    ControllerSettings(laplace_goal=True)) > 0.008


def test_an_early_prediction_moves_the_arm_as_much_as_it_deserves(pepper):
    # When a reach starts the predicted final hand is off by about prediction_sd: a
    # prediction 18 cm from the usual meeting point must change the first commands less
    # than it would if the target were known to 1 mm.
    profile, kinematics, promp = pepper
    usual = kinematics.forward(profile.to_robot(promp.marginal(1.0)[0]))
    hand = usual + np.array([0.3, 0.1, -0.25])

    def planned(prediction, sd):
        controller = make_controller('promp_lstm', profile, promp, kinematics,
                                     ControllerSettings(prediction_sd=sd), KnownOnset(0.0))
        return controller.step(0.0, prediction, hand, profile.rest.copy()).horizon[-1]

    far = usual + np.array([0.0, -0.15, 0.1])
    change = {sd: np.abs(planned(far, sd) - planned(usual, sd)).max() for sd in (0.0, 0.15)}
    assert change[0.15] < 0.5 * change[0.0], change
