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


def gauss_newton_covariance(kin, joints, target_cov, prior_cov):
    _, jacobian = kin.position_and_jacobian(joints)
    return np.linalg.inv(jacobian.T @ np.linalg.inv(target_cov) @ jacobian
                         + np.linalg.inv(prior_cov))


def test_warm_started_stream_reaches_the_optimum_of_every_frame(romeo):
    """A smoothly moving target with noise, warm-started: every frame's joints within the
    step tolerance of a tight solve of that frame, exact outputs at those joints."""
    rng = np.random.default_rng(4)
    mean, cov = (romeo.lower + romeo.upper) / 2, np.eye(romeo.dof) * 0.15
    target_cov = np.eye(3) * 1e-4
    ik, tight = TaskSpaceIk(romeo), TaskSpaceIk(romeo, step_tolerance=1e-12, max_iterations=200)
    start, goal = mean.copy(), np.clip(mean + rng.uniform(-0.6, 0.6, 4), romeo.lower, romeo.upper)
    exacts = []
    for s in np.linspace(0.0, 1.0, 60):
        target = romeo.forward(start + s * (goal - start)) + rng.normal(0.0, 0.003, 3)
        solution = ik.solve(target, target_cov, mean, cov)
        exact = tight.solve(target, target_cov, mean, cov, start=solution.joints)
        assert np.abs(solution.joints - exact.joints).max() < 3e-5
        assert solution.iterations <= 6
        assert solution.position == pytest.approx(romeo.forward(solution.joints), abs=1e-12)
        assert solution.residual == pytest.approx(np.linalg.norm(solution.position - target))
        assert solution.covariance == pytest.approx(
            gauss_newton_covariance(romeo, solution.joints, target_cov, cov), rel=1e-9)
        assert np.array_equal(solution.covariance, solution.covariance.T)
        exacts.append(exact)
    # The covariance is computed when first asked, from the solve's own precision (not a
    # buffer the solves after it reuse).
    first = exacts[0]
    assert 'covariance' not in vars(first)
    assert first.covariance == pytest.approx(
        gauss_newton_covariance(romeo, first.joints, target_cov, cov), rel=1e-9)
    assert first.covariance is first.covariance


def test_newton_steps_reach_the_gauss_newton_optimum_in_fewer_iterations(romeo):
    mean, cov = prior(romeo)
    px, py = 1e6, np.linalg.inv(cov)

    def objective(y):
        e, o = romeo.forward(y) - target, y - mean
        return 0.5 * (px * e @ e + o @ py @ o)

    rng = np.random.default_rng(5)
    newton_iterations = gauss_iterations = 0
    for _ in range(20):
        target = romeo.forward(np.clip(mean + rng.normal(0, 0.4, 4), romeo.lower, romeo.upper))
        target = target + rng.normal(0.0, 0.02, 3)     # a residual the prior keeps open
        newton = TaskSpaceIk(romeo, step_tolerance=1e-10).solve(target, 1 / px, mean, cov)
        gauss = TaskSpaceIk(romeo, step_tolerance=1e-10, max_iterations=500,
                            second_order=False).solve(target, 1 / px, mean, cov)
        # Gauss-Newton may stall a hair short where it crawls (a near-straight elbow).
        assert objective(newton.joints) <= objective(gauss.joints) * (1 + 1e-12)
        assert newton.joints == pytest.approx(gauss.joints, abs=1e-3)
        newton_iterations += newton.iterations
        gauss_iterations += gauss.iterations
    assert newton_iterations < gauss_iterations / 2


def test_position_hessian_matches_finite_differences_in_any_joint_order(romeo):
    urdf = example_robot_urdf('romeo_description/urdf/romeo_small.urdf')
    shuffled = ArmKinematics(urdf, ROMEO_ARM[::-1][1:] + ROMEO_ARM[-1:], 'body', 'r_gripper')
    rng = np.random.default_rng(6)
    for kin in (romeo, shuffled):
        assert kin.revolute
        for _ in range(5):
            q, weight = rng.uniform(kin.lower, kin.upper), rng.normal(size=3)
            hessian = kin.weighted_position_hessian(kin.root_position_and_jacobian(q)[1], weight)
            eps = 1e-6
            numeric = np.column_stack([
                (kin.root_position_and_jacobian(q + eps * e)[1][:3]
                 - kin.root_position_and_jacobian(q - eps * e)[1][:3]).T @ weight / (2 * eps)
                for e in np.eye(kin.dof)])
            assert np.abs(hessian - numeric).max() < 1e-7
            assert np.array_equal(hessian, hessian.T)


def test_a_rotated_base_frame_gives_the_same_joints(romeo):
    """Targets and covariances in a tilted base frame (the neck, turned and pitched) are
    the same problem as in the body frame."""
    urdf = example_robot_urdf('romeo_description/urdf/romeo_small.urdf')
    neck = ArmKinematics(urdf, ROMEO_ARM, 'NeckPitchLink', 'r_gripper',
                         locked={'NeckYaw': 0.6, 'NeckPitch': 0.3})
    rotation, translation = neck.base_rotation, neck.base_translation
    assert not np.allclose(rotation, np.eye(3))
    mean, cov = prior(romeo)
    target_cov = np.diag([1e-4, 4e-4, 2e-4])
    body_ik, neck_ik = TaskSpaceIk(romeo), TaskSpaceIk(neck)
    rng = np.random.default_rng(7)
    for _ in range(10):
        target = romeo.forward(np.clip(mean + rng.normal(0, 0.3, 4), romeo.lower, romeo.upper))
        in_body = body_ik.solve(target, target_cov, mean, cov)
        in_neck = neck_ik.solve(rotation.T @ (target - translation),
                                rotation.T @ target_cov @ rotation, mean, cov)
        assert in_neck.joints == pytest.approx(in_body.joints, abs=1e-9)
        assert in_neck.position == pytest.approx(rotation.T @ (in_body.position - translation))
        assert in_neck.residual == pytest.approx(in_body.residual)
        assert in_neck.covariance == pytest.approx(in_body.covariance, rel=1e-6)


def test_joint_limits_hold_and_match_the_bounded_reference(romeo):
    """Targets beyond a joint limit: the joints stop on it, at the bounded optimum."""
    mean, cov = prior(romeo)
    rng = np.random.default_rng(8)
    held = 0
    for _ in range(20):
        q = np.clip(mean + rng.normal(0, 1.2, 4), romeo.lower, romeo.upper)  # often on one
        target = romeo.forward(q) + rng.normal(0, 0.05, 3)
        ik = TaskSpaceIk(romeo, step_tolerance=1e-9)
        solution = ik.solve(target, 1e-3, mean, cov)
        assert np.all(solution.joints >= romeo.lower) and np.all(solution.joints <= romeo.upper)
        reference = reference_solve(romeo, target, 1e-3, mean, cov, start=solution.joints)
        px, py = np.eye(3) * 1e3, np.linalg.inv(cov)

        def objective(y):
            e, o = romeo.forward(y) - target, y - mean
            return 0.5 * (e @ px @ e + o @ py @ o)

        assert objective(solution.joints) <= objective(reference) + 1e-9
        held += np.any((solution.joints == romeo.lower) | (solution.joints == romeo.upper))
    assert held >= 3


def test_covariances_are_reread_when_their_values_change(romeo):
    mean, cov = prior(romeo)
    target = romeo.forward(mean + np.array([0.2, -0.1, 0.3, 0.2])) + 0.01
    target_cov, prior_cov = np.eye(3) * 1e-4, cov.copy()
    ik = TaskSpaceIk(romeo)
    ik.solve(target, target_cov, mean, prior_cov)
    target_cov *= 100.0                         # the same arrays, new values
    prior_cov[0, 0] = 0.01
    changed = ik.solve(target, target_cov, mean, prior_cov, start=mean)
    fresh = TaskSpaceIk(romeo).solve(target, target_cov.copy(), mean, prior_cov.copy())
    assert changed.joints == pytest.approx(fresh.joints, abs=1e-6)
    assert changed.covariance == pytest.approx(fresh.covariance, rel=1e-6)
    # A variance given as a float, (3,) variances or a matrix: the same problem.
    for form in (1e-2, np.full(3, 1e-2), np.eye(3) * 1e-2):
        assert ik.solve(target, form, mean, prior_cov, start=mean).joints == pytest.approx(
            fresh.joints, abs=1e-6)


def test_asymmetric_covariances_count_by_their_symmetric_part(romeo):
    mean, cov = prior(romeo)
    target = romeo.forward(mean + np.array([0.2, -0.1, 0.3, 0.2]))
    skew = np.zeros((4, 4))
    skew[0, 1], skew[1, 0] = 0.05, -0.05
    solved = TaskSpaceIk(romeo).solve(target, 1e-3, mean, cov + skew)
    symmetric = TaskSpaceIk(romeo).solve(target, 1e-3, mean, cov)
    assert solved.joints == pytest.approx(symmetric.joints, abs=1e-9)


def test_the_returned_joints_are_the_callers(romeo):
    mean, cov = prior(romeo)
    target = romeo.forward(mean + np.array([0.2, -0.1, 0.3, 0.2]))
    ik = TaskSpaceIk(romeo)
    first = ik.solve(target, 1e-4, mean, cov)
    kept = first.joints.copy()
    first.joints[:] = 0.0                       # must not move the warm start
    again = ik.solve(target, 1e-4, mean, cov)
    assert again.joints == pytest.approx(kept, abs=1e-9)


def test_bad_covariances_and_starts_are_clear_errors(romeo):
    mean, cov = prior(romeo)
    ik = TaskSpaceIk(romeo)
    target = romeo.forward(mean)
    with pytest.raises(ValueError, match='target covariance must be a finite'):
        ik.solve(target, np.full((3, 3), np.nan), mean, cov)
    with pytest.raises(ValueError, match='target covariance must be a finite'):
        ik.solve(target, np.diag([1e-4, np.inf, 1e-4]), mean, cov)
    with pytest.raises(ValueError, match='prior covariance must be a finite'):
        ik.solve(target, 1e-4, mean, np.eye(3))
    with pytest.raises(ValueError, match='prior covariance is not positive definite'):
        ik.solve(target, 1e-4, mean, -1.0)
    with pytest.raises(ValueError, match='prior covariance must be a finite'):
        ik.solve(target, 1e-4, mean, [0.1, np.nan, 0.1, 0.1])
    with pytest.raises(ValueError, match='start'):
        ik.solve(target, 1e-4, mean, cov, start=np.zeros(3))
    with pytest.raises(ValueError, match='arm joint positions'):
        romeo.forward(np.zeros(3))
    # An error leaves the solver usable.
    assert ik.solve(target, 1e-4, mean, cov).residual < 1e-2


def test_the_bounded_step_is_the_box_constrained_minimiser(romeo):
    """The step that leaves the joint box minimises its quadratic model within the box
    (checked against L-BFGS-B on random models, joints on and off the bounds)."""
    from scipy.optimize import minimize

    from handshake_ros.robots.task_space_ik import _bounded_step
    from scipy.linalg import lapack
    solver = TaskSpaceIk(romeo)
    rng = np.random.default_rng(9)
    for _ in range(100):
        a = rng.normal(size=(4, 4))
        matrix, gradient = a @ a.T + 0.3 * np.eye(4), rng.normal(size=4)
        lower, upper = -rng.uniform(0.05, 1.0, 4), rng.uniform(0.05, 1.0, 4)
        y = rng.uniform(lower, upper)
        on = rng.random(4) < 0.3
        y[on] = np.where(rng.random(on.sum()) < 0.5, lower[on], upper[on])
        step, held = _bounded_step(np.linalg.inv(matrix).tolist(),
                                   (-np.linalg.solve(matrix, gradient)).tolist(), y.tolist(),
                                   list(zip(lower, upper)))
        step = np.array(step)

        def model(d):
            return gradient @ d + 0.5 * d @ matrix @ d

        best = minimize(model, np.zeros(4), jac=lambda d: gradient + matrix @ d,
                        bounds=list(zip(lower - y, upper - y)), method='L-BFGS-B',
                        options={'ftol': 1e-15, 'gtol': 1e-12})
        assert np.all(y + step >= lower - 1e-12) and np.all(y + step <= upper + 1e-12)
        assert model(step) <= best.fun + 1e-9
        assert all(np.isclose(y[j] + step[j], lower[j]) or np.isclose(y[j] + step[j], upper[j])
                   for j in held)
        # Started on a face (any joints, those off their bounds ignored), the same minimiser.
        face = [j for j in range(4) if rng.random() < 0.5]
        started, _ = _bounded_step(np.linalg.inv(matrix).tolist(),
                                   (-np.linalg.solve(matrix, gradient)).tolist(), y.tolist(),
                                   list(zip(lower, upper)), face)
        assert np.allclose(started, step, atol=1e-9)
        # The solver's own entry, one column of A^-1 from the factor of its free step's
        # solve where one joint stays held: the same minimiser.
        factor, free, _ = lapack.dposv(matrix, gradient)
        solver_step, _ = solver._box_step(factor, matrix, (-free).tolist(), y.tolist(),
                                          list(zip(lower, upper)), face)
        assert np.allclose(solver_step, step, atol=1e-9)


class PreviousIk(TaskSpaceIk):
    """The solver before out-of-reach targets changed its long steps: the same code with
    the last target always taken as reached (`_open` is the only state that change added)."""

    @property
    def _open(self):
        return False

    @_open.setter
    def _open(self, value):
        pass


def out_of_reach_stream(kinematics, frames=200, seed=9):
    """A reaching controller's usual case on Pepper: a partner's hand 4-12 cm beyond the
    hand of a posture (mostly out of reach), moving smoothly, Sigma_x of 1 mm, a prior that
    drifts every frame (its mean and covariance, as the reachable prior's do)."""
    rng = np.random.default_rng(seed)
    low, high = kinematics.lower, kinematics.upper
    middle, half = (low + high) / 2, (high - low) / 2
    shoulder = kinematics.forward(middle)
    spread = rng.normal(0.0, 0.05, (kinematics.dof, kinematics.dof))
    correlation = spread @ spread.T / 10
    stream = []
    for k in range(frames):
        posture = middle + 0.5 * half * np.sin(0.02 * k + np.arange(kinematics.dof))
        hand = kinematics.forward(posture)
        beyond = 0.04 + 0.08 * (0.5 + 0.5 * np.sin(0.03 * k))
        away = (hand - shoulder) / np.linalg.norm(hand - shoulder)
        target = hand + beyond * away + rng.normal(0.0, 0.001, 3)
        mean = np.clip(posture + 0.1 * np.sin(0.02 * k + 2 * np.arange(kinematics.dof)),
                       low, high)
        cov = (0.03 + 0.02 * np.sin(0.02 * k)) * np.eye(kinematics.dof) + correlation
        stream.append((target, 1e-6, mean, cov))
    return stream


def objective(kinematics, target, target_variance, mean, cov, joints):
    error, offset = kinematics.forward(joints) - target, joints - mean
    return 0.5 * (error @ error / target_variance + offset @ np.linalg.solve(cov, offset))


def test_capped_solves_reach_the_optimum_of_targets_out_of_reach():
    """At the controller's 8 iterations, a warm-started stream of out-of-reach targets
    ends at each frame's optimum far more often than with the previous solver, which took
    long steps as Gauss-Newton's and overshot; the objective is lower on most frames and
    above the previous one's only on a few, by a hair."""
    from handshake_ros.robots.robot_profile import load_profile

    kinematics = load_profile('pepper').kinematics()
    stream = out_of_reach_stream(kinematics)
    ik = TaskSpaceIk(kinematics, max_iterations=8)
    previous = PreviousIk(kinematics, max_iterations=8)
    tight = TaskSpaceIk(kinematics, step_tolerance=1e-12, max_iterations=300)
    errors, previous_errors, iterations, previous_iterations, excess, reached = \
        [], [], [], [], [], []
    for frame in stream:
        solution, old = ik.solve(*frame), previous.solve(*frame)
        reached.append(solution.reachable)
        exact = tight.solve(*frame, start=solution.joints)
        errors.append(np.abs(solution.joints - exact.joints).max())
        previous_errors.append(np.abs(old.joints - exact.joints).max())
        iterations.append(solution.iterations)
        previous_iterations.append(old.iterations)
        new_cost, old_cost = (objective(kinematics, *frame, y)
                              for y in (solution.joints, old.joints))
        excess.append((new_cost - old_cost) / old_cost)
    errors, previous_errors, excess = map(np.array, (errors, previous_errors, excess))
    assert np.mean(reached) < 0.5    # most of them out of reach
    assert np.mean(errors < 1e-4) > 0.9 and np.mean(previous_errors < 1e-4) < 0.7
    assert np.mean(iterations) < 0.7 * np.mean(previous_iterations)
    assert np.mean(excess < -1e-9) > 0.3 and np.mean(excess > 1e-9) < 0.03
    assert excess.max() < 0.01


def test_reachable_streams_give_the_previous_solvers_joints_exactly():
    """Targets the arm reaches (the IK benchmark's streams) never take the new path."""
    from handshake_ros.benchmarks.ik import reaching_stream
    from handshake_ros.robots.robot_profile import load_profile

    profile = load_profile('pepper')
    kinematics = profile.kinematics()
    for prior_kind in ('fixed', 'frame'):
        stream = reaching_stream(kinematics, profile.rest, 400, seed=0, prior=prior_kind)
        ik, previous = TaskSpaceIk(kinematics), PreviousIk(kinematics)
        for frame in stream:
            solution, old = ik.solve(*frame), previous.solve(*frame)
            assert old.reachable
            assert np.array_equal(solution.joints, old.joints)
            assert np.array_equal(solution.covariance, old.covariance)
            assert solution.iterations == old.iterations
