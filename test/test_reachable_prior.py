import numpy as np

from handshake_ros.control.reachable_prior import reachable_prior
from handshake_ros.control.reaching_controller import robot_prior
from handshake_ros.core.promp import ProMP
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.robots.task_space_ik import TaskSpaceIk
from handshake_ros.share_files import default_model_dir, PROMP_FILE

RNG = np.random.default_rng(7)
A = RNG.normal(size=(4, 4))
COV = A @ A.T + 0.1 * np.eye(4)
MEAN, STATE = RNG.normal(size=4), RNG.normal(size=4)


def test_it_is_the_product_of_the_two_gaussians():
    velocity, left = np.array([1.0, 2.0, 0.5, 1.5]), 0.4
    mean, cov = reachable_prior(MEAN, np.linalg.inv(COV), STATE, velocity, left)
    reach = np.diag((velocity * left) ** 2)
    # Product of N(MEAN, COV) and N(STATE, reach): precision-weighted means.
    expected_cov = np.linalg.inv(np.linalg.inv(COV) + np.linalg.inv(reach))
    np.testing.assert_allclose(cov, expected_cov, rtol=1e-10)
    np.testing.assert_allclose(
        mean, expected_cov @ (np.linalg.solve(COV, MEAN) + np.linalg.solve(reach, STATE)),
        rtol=1e-9)
    np.testing.assert_array_equal(cov, cov.T)


def test_a_fast_arm_keeps_the_prior_and_no_time_left_keeps_the_arm():
    precision = np.linalg.inv(COV)
    mean, cov = reachable_prior(MEAN, precision, STATE, np.full(4, 1e4), 1.0)
    np.testing.assert_allclose(mean, MEAN, atol=1e-6)
    np.testing.assert_allclose(cov, COV, atol=1e-6)
    mean, _ = reachable_prior(MEAN, precision, STATE, np.full(4, 1.0), 1e-5)
    np.testing.assert_allclose(mean, STATE, atol=1e-6)


def test_a_slow_arm_keeps_its_spare_freedom_near_where_it_is_and_still_meets_the_target():
    profile = load_profile('elenoide')
    kinematics = profile.kinematics()
    goal_mean, goal_cov = robot_prior(ProMP.load(default_model_dir() / PROMP_FILE),
                                      profile).marginal(1.0)
    state = profile.rest + np.array([-0.2, 0.05, -0.3, 0.3])
    target = kinematics.forward(goal_mean + np.array([0.05, 0.05, 0.2, -0.1]))
    plain = TaskSpaceIk(kinematics).solve(target, 1e-6, goal_mean, goal_cov)
    mean, cov = reachable_prior(goal_mean, np.linalg.inv(goal_cov), state,
                                profile.max_velocity, 1 / 30)
    near = TaskSpaceIk(kinematics).solve(target, 1e-6, mean, cov)
    assert plain.reachable and near.reachable
    assert np.linalg.norm(kinematics.forward(near.joints) - target) < 1e-3
    assert np.linalg.norm(near.joints - state) < np.linalg.norm(plain.joints - state)
