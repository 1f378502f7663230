import numpy as np
import pytest

from handshake_ros.robots.arm_kinematics import ArmKinematics
from handshake_ros.robots.example_robot_data import example_robot_urdf
from handshake_ros.robots.task_space_ik import reference_solve, TaskSpaceIk

ROMEO_ARM = ('RShoulderPitch', 'RShoulderYaw', 'RElbowRoll', 'RElbowYaw')


@pytest.fixture(scope='module')
def romeo():
    return ArmKinematics(example_robot_urdf('romeo_description/urdf/romeo_small.urdf'),
                         ROMEO_ARM, 'body', 'r_gripper')


def test_jacobian_matches_finite_differences(romeo):
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(romeo.lower, romeo.upper)
        position, jacobian = romeo.position_and_jacobian(q)
        assert position == pytest.approx(romeo.forward(q))
        eps = 1e-6
        numeric = np.column_stack([
            (romeo.forward(q + eps * e) - romeo.forward(q - eps * e)) / (2 * eps)
            for e in np.eye(romeo.dof)])
        assert np.abs(jacobian - numeric).max() < 1e-7
    assert romeo.dof == 4 and np.all(romeo.lower < romeo.upper)
    assert np.all(romeo.max_velocity > 0)


def test_bad_descriptions_are_rejected(tmp_path, romeo):
    urdf = example_robot_urdf('romeo_description/urdf/romeo_small.urdf')
    with pytest.raises(ValueError, match='no joint .RShoulderTwist'):
        ArmKinematics(urdf, ('RShoulderTwist',), 'body', 'r_gripper')
    with pytest.raises(ValueError, match='no link or frame'):
        ArmKinematics(urdf, ROMEO_ARM, 'body', 'r_palm_missing')
    with pytest.raises(ValueError, match='moves with the arm'):
        ArmKinematics(urdf, ROMEO_ARM, 'RElbowYawLink', 'r_gripper')
    with pytest.raises(FileNotFoundError):
        ArmKinematics(tmp_path / 'none.urdf', ROMEO_ARM, 'body', 'r_gripper')


def prior(kin):
    return (kin.lower + kin.upper) / 2, np.eye(kin.dof) * 0.3


def test_reachable_targets_are_hit_to_a_millimetre(romeo):
    rng = np.random.default_rng(1)
    mean, cov = prior(romeo)
    ik = TaskSpaceIk(romeo)
    for _ in range(100):
        q = np.clip(mean + rng.normal(0, 0.3, 4), romeo.lower, romeo.upper)
        ik.reset()
        solution = ik.solve(romeo.forward(q), 1e-8, mean, cov)
        assert solution.residual < 1e-3 and solution.reachable
        assert np.all(solution.joints >= romeo.lower) and np.all(solution.joints <= romeo.upper)
        assert solution.position == pytest.approx(romeo.forward(solution.joints))


def test_unreachable_target_gives_closest_posture_and_a_flag(romeo):
    mean, cov = prior(romeo)
    solution = TaskSpaceIk(romeo).solve(np.array([3.0, -0.5, 0.2]), 1e-4, mean, cov)
    assert not solution.reachable and np.isfinite(solution.joints).all()
    assert np.isfinite(solution.covariance).all()
    # It stretches towards the target: closer than the prior mean's hand.
    target = np.array([3.0, -0.5, 0.2])
    assert solution.residual < np.linalg.norm(romeo.forward(mean) - target)


def test_laplace_covariance_is_the_inverse_hessian_of_the_objective(romeo):
    mean, cov = prior(romeo)
    target_cov = np.diag([1e-3, 2e-3, 1.5e-3])
    target = romeo.forward(mean + np.array([0.2, -0.1, 0.3, 0.2]))
    solution = TaskSpaceIk(romeo).solve(target, target_cov, mean, cov)
    px, py = np.linalg.inv(target_cov), np.linalg.inv(cov)

    def objective(q):
        error, offset = romeo.forward(q) - target, q - mean
        return 0.5 * (error @ px @ error + offset @ py @ offset)

    y, h = solution.joints, 1e-4
    eye = np.eye(romeo.dof) * h
    hessian = np.array([[(objective(y + a + b) - objective(y + a - b) - objective(y - a + b)
                          + objective(y - a - b)) / (4 * h * h) for b in eye] for a in eye])
    # Gauss-Newton drops the second-derivative term of f, small at a near-zero residual.
    assert np.linalg.inv(solution.covariance) == pytest.approx(hessian, rel=0.05, abs=1.0)
    assert np.allclose(solution.covariance, solution.covariance.T)
    assert np.all(np.linalg.eigvalsh(solution.covariance) > 0)


def test_prior_pulls_towards_its_mean_and_matches_the_reference_optimum(romeo):
    mean, cov = prior(romeo)
    target = romeo.forward(mean + np.array([0.3, -0.2, 0.4, 0.1]))
    loose = TaskSpaceIk(romeo).solve(target, 1.0, mean, cov)
    tight = TaskSpaceIk(romeo).solve(target, 1e-8, mean, cov)
    assert np.linalg.norm(loose.joints - mean) < np.linalg.norm(tight.joints - mean)
    reference = reference_solve(romeo, target, 1e-2, mean, cov)
    ours = TaskSpaceIk(romeo).solve(target, 1e-2, mean, cov)
    assert ours.joints == pytest.approx(reference, abs=2e-3)


def test_bad_inputs_are_clear_errors(romeo):
    mean, cov = prior(romeo)
    ik = TaskSpaceIk(romeo)
    with pytest.raises(ValueError, match='target'):
        ik.solve(np.array([np.nan, 0, 0]), 1e-4, mean, cov)
    with pytest.raises(ValueError, match='positive definite'):
        ik.solve(np.zeros(3), np.diag([1e-4, -1.0, 1e-4]), mean, cov)
    with pytest.raises(ValueError, match='prior mean'):
        ik.solve(np.zeros(3), 1e-4, mean[:2], cov)
