import numpy as np
import pytest

from handshake_ros.control.motion_onset import KnownOnset
from handshake_ros.control.reachable_bounds import reachable_bounds
from handshake_ros.control.reaching_controller import ControllerSettings, make_controller
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.core.promp import ProMP
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.robots.task_space_ik import TaskSpaceIk
from handshake_ros.share_files import default_model_dir, PROMP_FILE

LOWER, UPPER = np.full(4, -1.0), np.full(4, 1.0)


@pytest.fixture(scope='module')
def elenoide():
    profile = load_profile('elenoide')
    return profile, profile.kinematics(), ProMP.load(default_model_dir() / PROMP_FILE)


def test_the_bounds_are_what_the_velocity_limits_allow_within_the_joint_limits():
    state, velocity = np.array([0.0, 0.9, -0.5, 0.2]), np.array([1.0, 1.0, 2.0, 0.5])
    lower, upper = reachable_bounds(state, velocity, 0.2, LOWER, UPPER)
    np.testing.assert_allclose(lower, [-0.2, 0.7, -0.9, 0.1])
    np.testing.assert_allclose(upper, [0.2, 1.0, -0.1, 0.3])
    # A fast arm, or much time left: the joint limits.
    np.testing.assert_array_equal(reachable_bounds(state, velocity * 100, 1.0, LOWER, UPPER)[0],
                                  LOWER)
    # An arm outside its limits (a measured state) gets a box inside them, never empty.
    lower, upper = reachable_bounds(np.array([1.5, -1.2, 0.0, 0.0]), velocity, 0.1, LOWER,
                                    UPPER)
    assert np.all(LOWER <= lower) and np.all(lower <= upper) and np.all(upper <= UPPER)


def test_the_ik_keeps_to_its_bounds_and_moves_a_warm_start_onto_them(elenoide):
    profile, kinematics, promp = elenoide
    ik = TaskSpaceIk(kinematics)
    mean = (profile.lower + profile.upper) / 2
    target = kinematics.forward(mean + 0.4)
    free = ik.solve(target, 1e-6, mean, np.eye(4))
    assert free.residual < 1e-3
    lower, upper = mean - 0.1, mean + 0.1
    bounded = ik.solve(target, 1e-6, mean, np.eye(4), bounds=(lower, upper))  # warm: free
    assert np.all(bounded.joints >= lower - 1e-12) and np.all(bounded.joints <= upper + 1e-12)
    assert bounded.residual > 0.01 and not bounded.reachable
    with pytest.raises(ValueError, match='IK bounds must be two finite'):
        ik.solve(target, 1e-6, mean, np.eye(4), bounds=(lower[:3], upper))
    with pytest.raises(ValueError, match='IK bounds must be two finite'):
        ik.solve(target, 1e-6, mean, np.eye(4), bounds=(lower, upper + np.nan))
    # Bounds past the joint limits are cut to them (lists as well as arrays): the solve
    # within the limits alone; an inverted box is the point at its lower side.
    wide = ik.solve(target, 1e-6, mean, np.eye(4), start=mean,
                    bounds=((profile.lower - 1).tolist(), (profile.upper + 1).tolist()))
    alone = TaskSpaceIk(kinematics).solve(target, 1e-6, mean, np.eye(4), start=mean)
    assert np.array_equal(wide.joints, alone.joints)
    point = ik.solve(target, 1e-6, mean, np.eye(4), bounds=(upper + 9.0, lower))
    assert np.array_equal(point.joints, profile.upper)


def test_a_late_arm_aims_closer_than_clamping_its_way_to_the_final_posture(elenoide):
    # With 0.2 s left, heading for the final posture at the velocity limits leaves the
    # hand farther from the target than the closest posture it can get to.
    profile, kinematics, promp = elenoide
    mean = (profile.lower + profile.upper) / 2
    target = kinematics.forward(profile.rest + np.array([-0.5, 0.1, -0.6, 1.0]))
    state = profile.rest
    final = TaskSpaceIk(kinematics).solve(target, 1e-6, mean, np.eye(4), start=state).joints
    lower, upper = reachable_bounds(state, profile.max_velocity, 0.2, profile.lower,
                                    profile.upper)
    clamped = np.clip(final, lower, upper)
    aimed = TaskSpaceIk(kinematics).solve(target, 1e-6, mean, np.eye(4), start=state,
                                          bounds=(lower, upper)).joints
    # (0.296 against 0.351 m here)
    assert np.linalg.norm(kinematics.forward(aimed) - target) < np.linalg.norm(
        kinematics.forward(clamped) - target) - 0.03


def _arrival_error(profile, kinematics, promp, settings, reach_frames):
    """A perfect slow arm against a partner whose hand arrives after `reach_frames`:
    the distance from its hand to the partner's when the partner's arrives."""
    controller = make_controller('promp_lstm', profile, promp, kinematics, settings,
                                 KnownOnset(0.0))
    goal = kinematics.forward(profile.to_robot(promp.marginal(1.0)[0]))
    start = goal + np.array([0.35, 0.05, -0.3])
    state = profile.rest.copy()
    for k in range(reach_frames + 1):
        hand = start + min_jerk(k / reach_frames) * (goal - start)
        state = controller.step(k / 30, goal, hand, state).positions
    return float(np.linalg.norm(kinematics.forward(state) - goal))


def test_a_slow_arm_against_a_quick_partner_is_closer_when_the_partner_arrives(elenoide):
    profile, kinematics, promp = elenoide
    bounded = _arrival_error(profile, kinematics, promp, ControllerSettings(), 18)
    unbounded = _arrival_error(profile, kinematics, promp,
                               ControllerSettings(reachable_bounds=False), 18)
    assert bounded < 0.8 * unbounded, (bounded, unbounded)
