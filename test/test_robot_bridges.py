"""The bridges' safety: limits and velocity enforced again, stale commands held, nothing
sent before the first command, refused commands never executed."""
import numpy as np
import pytest

from handshake_ros.control.command_guard import CommandGuard
from handshake_ros.core.messages import ArmTrajectory, JointStates
from handshake_ros.nodes import topics
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.inprocess import InProcessGraph


def guard():
    return CommandGuard(('a', 'b'), [-1.0, -1.0], [1.0, 1.0], [1.0, 2.0], stale_after_s=0.2)


def test_guard_clamps_to_limits_and_velocity_and_holds_when_stale():
    g = guard()
    assert g.accept(ArmTrajectory(0.0, ('a', 'b'), np.array([0.1]), np.array([[5.0, -5.0]])),
                    0.0) is None
    first = g.setpoint(0.1, np.zeros(2), period=0.1)
    np.testing.assert_allclose(first, [0.1, -0.2])          # velocity from the current
    second = g.setpoint(0.2, np.zeros(2), period=0.1)
    np.testing.assert_allclose(second, [0.2, -0.4])
    late = g.setpoint(0.5, np.zeros(2), period=0.1)        # stale: hold the last setpoint
    np.testing.assert_allclose(late, second)


def test_guard_interpolates_the_trajectory_in_time():
    g = guard()
    g.accept(ArmTrajectory(1.0, ('a', 'b'), np.array([0.1, 0.2]),
                           np.array([[0.0, 0.0], [0.1, 0.2]])), 1.0)
    np.testing.assert_allclose(g.setpoint(1.15, np.zeros(2), period=1.0), [0.05, 0.1])


@pytest.mark.parametrize('trajectory, reason', [
    (ArmTrajectory(0.0, ('a', 'x'), np.array([0.1]), np.zeros((1, 2))), 'unknown joints'),
    (ArmTrajectory(0.0, ('a', 'b'), np.array([0.1]), np.array([[np.nan, 0.0]])),
     'non-finite'),
    (ArmTrajectory(0.0, ('a', 'b'), np.array([0.2, 0.1]), np.zeros((2, 2))), 'increasing'),
    (ArmTrajectory(0.0, ('a',), np.array([0.1]), np.zeros((1, 1))), 'every arm joint'),
])
def test_guard_refuses_bad_trajectories_whole(trajectory, reason):
    g = guard()
    assert reason in g.accept(trajectory, 0.0)
    assert g.stale(0.0)


def _bridge_graph(name, overrides):
    graph = InProcessGraph()
    bridge = graph.add_node(name, overrides)
    sent = []
    for topic in graph.topics.values():
        if topic.name not in (topics.ARM_COMMAND.name, topics.JOINT_STATES.name):
            graph.subscribe('probe', topic, sent.append)
    return graph, bridge, sent


def _state(graph, profile, positions):
    graph.publish(topics.JOINT_STATES, JointStates(graph.now, profile.joints,
                                                   np.asarray(positions, float),
                                                   np.zeros(0)), 'test')


@pytest.mark.parametrize('mode', ['joint_angles', 'joint_trajectory'])
def test_pepper_bridge_sends_only_safe_setpoints(mode):
    graph, bridge, sent = _bridge_graph('pepper_bridge', {'mode': mode})
    profile = load_profile('pepper')
    _state(graph, profile, profile.rest)
    graph.run_for(0.2)
    assert sent == []                        # no command yet: the robot is not moved
    far = profile.upper + 1.0                # beyond the limits, far beyond one step
    graph.publish(topics.ARM_COMMAND, ArmTrajectory(graph.now, profile.joints,
                                                    np.array([0.5]), far[None]), 'test')
    graph.run_for(0.1)
    # The joint state is 0.3 s old: the first step would start from a guess. Nothing.
    assert sent == [] and bridge.drops.counts['no_joint_state'] >= 1
    _state(graph, profile, profile.rest)
    graph.run_for(1.0)
    assert sent
    values = [np.asarray(s.angles if mode == 'joint_angles' else s.positions[0])
              for s in sent]
    previous = profile.rest
    for value in values:
        assert np.all(value <= profile.upper + 1e-9) and np.all(value >= profile.lower - 1e-9)
        assert np.all(np.abs(value - previous) <= profile.max_velocity / 30.0 + 1e-6)
        previous = value
    # The command went stale after 0.2 s: the last setpoints hold still.
    np.testing.assert_allclose(values[-1], values[-2])
    if mode == 'joint_angles':
        assert sent[0].speed == pytest.approx(0.3) and not sent[0].relative


@pytest.mark.parametrize('name, overrides', [('pepper_bridge', {'mode': 'joint_trajectory'}),
                                             ('elenoide_bridge', {})])
def test_a_bridge_can_name_the_held_joints_for_a_controller_that_owns_them(name, overrides):
    robot = name.split('_')[0]
    profile = load_profile(robot)
    for send_held in (False, True):
        graph, _, sent = _bridge_graph(name, {**overrides, 'send_held_joints': send_held})
        _state(graph, profile, profile.rest)
        graph.publish(topics.ARM_COMMAND, ArmTrajectory(graph.now, profile.joints,
                                                        np.array([0.5]),
                                                        profile.rest[None] + 0.05), 'test')
        graph.run_for(0.1)
        _state(graph, profile, profile.rest)
        graph.run_for(0.2)
        assert sent
        expected = (*profile.joints, *profile.held) if send_held else profile.joints
        for trajectory in sent:
            assert tuple(trajectory.names) == expected
            np.testing.assert_array_equal(trajectory.positions[0][len(profile.joints):],
                                          list(profile.held.values()) if send_held else [])


def test_pepper_bridge_refuses_a_command_for_unknown_joints():
    graph, bridge, sent = _bridge_graph('pepper_bridge', {})
    profile = load_profile('pepper')
    _state(graph, profile, profile.rest)
    graph.publish(topics.ARM_COMMAND, ArmTrajectory(0.0, ('LShoulderPitch',), np.array([0.1]),
                                                    np.zeros((1, 1))), 'test')
    graph.run_for(0.5)
    assert sent == [] and bridge.drops.counts['refused'] == 1


def test_elenoide_bridge_quantises_within_velocity_and_deadband():
    graph, bridge, sent = _bridge_graph('elenoide_bridge', {})
    profile = load_profile('elenoide')
    _state(graph, profile, profile.rest)
    goal = np.clip(profile.rest + 0.5, profile.lower, profile.upper)
    for _ in range(40):
        graph.publish(topics.ARM_COMMAND, ArmTrajectory(graph.now, profile.joints,
                                                        np.array([1 / 30]), goal[None]),
                      'test')
        graph.run_for(1 / 30)
    positions = np.array([s.positions[0] for s in sent])
    times = np.array([s.stamp for s in sent])
    assert len(positions) > 3
    grid = positions / bridge.resolution
    np.testing.assert_allclose(grid, np.round(grid), atol=1e-6)
    steps = np.abs(np.diff(positions, axis=0))
    assert np.all(steps <= profile.max_velocity * np.diff(times)[:, None] + 1e-9)
    assert np.all(steps.max(axis=1) >= bridge.deadband - 1e-9)
    # Each move is given the time it needs: the driver never has to go faster.
    durations = np.array([s.times[0] for s in sent[1:]])
    assert np.all(steps <= profile.max_velocity * durations[:, None] + 1e-9)
    assert np.all(durations >= 1 / 30 - 1e-9)     # (nanoseconds on the wire)


def test_guard_never_leaves_the_limits_even_from_a_posture_outside_them():
    g = guard()
    g.accept(ArmTrajectory(0.0, ('a', 'b'), np.array([0.1]), np.array([[1.5, 0.0]])), 0.0)
    # 0.05 outside, within one step (0.1): the first setpoint is on the limit.
    value = g.setpoint(0.1, np.array([1.05, 0.0]), period=0.1)
    np.testing.assert_allclose(value, [1.0, 0.0])
    for k in range(2, 20):
        value = g.setpoint(0.1 * k, np.array([1.5, 0.0]), period=0.1)
        assert np.all(value <= 1.0) and np.all(value >= -1.0)


def test_guard_gives_no_first_setpoint_from_a_posture_it_cannot_safely_leave():
    # Farther outside the limits than one step (a jump to the limit would break the
    # velocity limit), or not finite: no setpoint at all, and the reason in words.
    for posture, reason in (([1.5, 0.0], 'outside the joint limits'),
                            ([np.nan, 0.0], 'not finite')):
        g = guard()
        g.accept(ArmTrajectory(0.0, ('a', 'b'), np.array([0.1]), np.array([[0.5, 0.0]])), 0.0)
        assert g.setpoint(0.1, np.array(posture), period=0.1) is None
        assert reason in g.why_no_setpoint(posture)
    # Once the arm is measured inside, the guard starts from it.
    np.testing.assert_allclose(g.setpoint(0.2, np.zeros(2), period=0.1), [0.1, 0.0])


def _far(g, stamp, now, times=(0.1,), point=(0.9, 0.9)):
    return g.accept(ArmTrajectory(stamp, ('a', 'b'), np.array(times),
                                  np.array([point] * len(times))), now)


@pytest.mark.parametrize('stamp, now, reason', [
    (8.0, 10.0, 'stale'),             # 2 s old (stale_after_s 0.2)
    (5.0, 10.0, 'stale'),
    (15.0, 10.0, 'future'),           # a clock 5 s ahead
    (float('nan'), 10.0, 'non-finite'),
])
def test_guard_refuses_commands_by_their_own_stamps(stamp, now, reason):
    g = guard()
    assert reason in _far(g, stamp, now, times=(0.1, 3.0))
    assert g.stale(now)
    # Nothing is carried out: the arm stays where it was measured.
    for k in range(1, 40):
        np.testing.assert_allclose(g.setpoint(now + 0.1 * k, np.zeros(2), period=0.1), 0.0)


def test_guard_holds_once_the_command_in_force_is_older_than_stale_after_s():
    # A long trajectory delivered on time still stops when no newer command follows:
    # its stamp, not its length, decides how long it may run.
    g = guard()
    assert g.accept(ArmTrajectory(10.0, ('a', 'b'), np.array([1.0, 2.0]),
                                  np.array([[1.0, 1.0], [1.0, 1.0]])), 10.05) is None
    values = [g.setpoint(10.0 + 0.05 * k, np.zeros(2), period=0.05) for k in range(1, 30)]
    moving = values[2] - values[1]
    assert np.all(moving > 0)
    held = values[4]                                   # t = 10.25 > 10.0 + 0.2
    for value in values[4:]:
        np.testing.assert_allclose(value, held)
    assert g.stale(10.25)


def test_guard_waits_for_a_command_stamped_slightly_ahead_and_refuses_older_ones():
    g = guard()
    assert _far(g, 10.1, 10.0, times=(0.1,)) is None        # 0.1 s ahead: allowed
    np.testing.assert_allclose(g.setpoint(10.05, np.zeros(2), period=0.05), 0.0)
    later = g.setpoint(10.15, np.zeros(2), period=0.05)
    assert np.all(later > 0)                                 # runs from its stamp
    assert 'out of order' in _far(g, 10.05, 10.16)
    assert _far(g, 10.12, 10.16) is None


def test_guard_accepts_commands_again_after_the_clock_went_back():
    g = guard()
    assert _far(g, 100.0, 100.0) is None
    assert _far(g, 1.0, 1.0) is None            # a simulation restarted at t = 1 s


def test_a_zero_stamp_trajectory_starts_when_it_arrives():
    g = guard()
    g.accept(ArmTrajectory(0.0, ('a', 'b'), np.array([0.1, 0.2]),
                           np.array([[0.1, 0.0], [0.3, 0.0]])), 5.0)
    np.testing.assert_allclose(g.setpoint(5.1, np.zeros(2), period=0.1), [0.1, 0.0])


def _ramp_lag(phase, with_start, period=1 / 30, speed=0.5):
    """How far (s) the guard's setpoint ends behind a ramp that a stream of horizon
    commands plans, one command per period, the guard ticking `phase` periods after
    each command arrives."""
    g = guard()
    plan = (lambda t: -0.9 + speed * t)
    first = 0 if with_start else 1
    lags = []
    for k in range(90):
        stamp = k * period
        times = np.arange(first, 5) * period
        assert g.accept(ArmTrajectory(stamp, ('a', 'b'), times,
                                      np.array([[plan(stamp + t), 0.0] for t in times])),
                        stamp) is None
        now = stamp + phase * period
        setpoint = g.setpoint(now, np.array([plan(0.0), 0.0]), period)
        lags.append((plan(now) - setpoint[0]) / speed)
    return max(lags[30:])


@pytest.mark.parametrize('phase', [0.01, 0.3, 0.99])
def test_a_stream_starting_each_command_at_its_own_posture_is_followed_at_any_phase(phase):
    # promp_conditioner's commands: the posture planned for the stamp at 0, then the
    # horizon. The guard follows the plan itself, wherever its tick falls in the frame.
    assert _ramp_lag(phase, with_start=True) < 1e-9
    # Without the point at 0 each command starts from the posture the guard held, and a
    # tick just after each command moved only that share of a frame's way every frame:
    # the arm fell many frames behind (the cause of a flaky process test, 2.5 cm late).
    if phase < 0.05:
        assert _ramp_lag(phase, with_start=False) > 10 / 30
