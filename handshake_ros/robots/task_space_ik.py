"""Task-space conditioning of the paper (Eq. inv_kin, after Gomez-Gonzalez et al. 2020):

    y* = argmax_y  N(f(y) | x*, Sigma_x) * N(y | mu_y, Sigma_y)   within joint bounds,

f the forward kinematics of the robot's URDF. Solved by projected Levenberg-Marquardt
on the analytic Jacobian (Pinocchio), warm-started from the last solution, with the
Laplace covariance (Sigma_y^-1 + J^T Sigma_x^-1 J)^-1 at the optimum. The earlier
public code used L-BFGS with finite differences, a few ms per call, and returned a
wrong covariance; `reference_solve` keeps that approach for the benchmark.

The solver runs once per control frame on 4x4 systems, where every numpy call costs
about a microsecond, so it is written to make few of them: both Gaussian terms are
whitened once per call (W^T W = Sigma^-1, cached while the covariance values repeat)
and stacked into one residual r = [Wx (f(y) - x*); Wy (y - mu)] with Jacobian
S = [Wx J; Wy], and a single product [S | r]^T [S | r] gives the Gauss-Newton matrix,
the gradient and twice the cost at once. A step of the Gauss-Newton matrix is always
defined (the prior makes it positive definite), so damping starts at zero and only
grows after a step that fails to lower the cost; the bound logic runs only when a
step leaves the joint box.
"""
from dataclasses import dataclass
import math

import numpy as np
from scipy.linalg import lapack
from scipy.optimize import minimize


@dataclass(frozen=True)
class IkSolution:
    joints: np.ndarray      # (n,) y*
    covariance: np.ndarray  # (n, n) Laplace covariance at y*
    position: np.ndarray    # (3,) f(y*)
    residual: float         # |f(y*) - x*| in metres
    reachable: bool         # residual within the solver's reach tolerance
    iterations: int         # Levenberg-Marquardt steps computed


def _finite(vector):
    return all(map(math.isfinite, vector.tolist()))


def _whitening(cov, size, what):
    """(W, trace): W lower triangular with W^T W = Sigma^-1 (W = L^-1 for the Cholesky
    factor Sigma = L L^T) and trace(Sigma), for Sigma given as a variance, (size,)
    variances or a (size, size) matrix (its symmetric part)."""
    cov = np.asarray(cov, dtype=float)
    if cov.ndim < 2:
        variances = np.broadcast_to(cov, (size,)) if cov.ndim == 0 else cov
        if variances.shape != (size,) or not _finite(variances):
            raise ValueError(f'{what} must be a finite variance, ({size},) or ({size}, '
                             f'{size}), got shape {cov.shape}')
        if not (variances > 0).all():
            raise ValueError(f'{what} is not positive definite')
        return np.diag(1.0 / np.sqrt(variances)), float(variances.sum())
    if cov.shape != (size, size) or not np.isfinite(cov).all():
        raise ValueError(f'{what} must be a finite variance, ({size},) or ({size}, {size}), '
                         f'got shape {cov.shape}')
    cov = 0.5 * (cov + cov.T)
    factor, info = lapack.dpotrf(cov, lower=1)
    if info == 0:
        inverse, info = lapack.dtrtri(factor, lower=1)
    if info != 0:
        raise ValueError(f'{what} is not positive definite')
    return inverse, float(np.trace(cov))


def _precision(cov, size, what):
    whitening = _whitening(cov, size, what)[0]
    return whitening.T @ whitening


class _WhiteningCache:
    """The last covariance's whitening, recomputed only when its shape or values change
    (a byte comparison, a fraction of a microsecond for a 4x4 matrix)."""

    def __init__(self, size, what, transform=None):
        self.size, self.what, self.transform = size, what, transform
        self.key = self.value = None

    def get(self, cov):
        """(W, trace(Sigma), changed)."""
        array = np.asarray(cov, dtype=float)
        key = (array.shape, array.tobytes())
        if key == self.key:
            return self.value + (False,)
        whitening, trace = _whitening(array, self.size, self.what)
        if self.transform is not None:
            whitening = whitening @ self.transform
        self.key, self.value = key, (whitening, trace)
        return whitening, trace, True


def _solve_pd(system, rhs):
    """Cholesky solve without numpy's per-call checks (4x4 systems on a per-frame path)."""
    _, solution, info = lapack.dposv(system, rhs)
    if info != 0:
        raise np.linalg.LinAlgError('IK normal equations are not positive definite')
    return solution


def _bounded_step(system, gradient, y, kin):
    """Newton step with the joints held that sit on a bound and would be pushed past it
    (a projected step alone stalls there)."""
    step = _solve_pd(system, -gradient)
    blocked = ((y <= kin.lower) & (step < 0)) | ((y >= kin.upper) & (step > 0))
    if blocked.any():
        free = ~blocked
        step = np.zeros_like(step)
        if free.any():
            step[free] = _solve_pd(system[np.ix_(free, free)], -gradient[free])
    return step


class TaskSpaceIk:
    """Prior-weighted inverse kinematics of one arm (see the module docstring).

    One instance keeps the warm start and work buffers: use one per thread."""

    def __init__(self, kinematics, max_iterations=30, step_tolerance=1e-5,
                 reach_tolerance=0.01):
        self.kinematics = kinematics
        self.max_iterations = int(max_iterations)
        self.step_tolerance = float(step_tolerance)
        self.reach_tolerance = float(reach_tolerance)
        self._last = None
        n = kinematics.dof
        rotation = kinematics.base_rotation
        self._rotation = None if np.array_equal(rotation, np.eye(3)) else rotation
        self._translation = kinematics.base_translation
        # The task-space error is taken in the model's root frame, e = p - (t + R x*), so
        # the base rotation goes into the target whitening: Wx R^T.
        self._target_whitening = _WhiteningCache(3, 'IK target covariance', rotation.T)
        self._prior_whitening = _WhiteningCache(n, 'IK prior covariance')
        self._lower, self._upper = kinematics.lower.copy(), kinematics.upper.copy()
        self._bounds = tuple(zip(self._lower.tolist(), self._upper.tolist()))
        self._eye = np.eye(n)
        # [J | e] in the root frame, the whitened stack [S | r] and two Gram matrices
        # [S | r]^T [S | r] (the current point's and a candidate's).
        self._chain = np.zeros((3, n + 1))
        self._stack = np.zeros((3 + n, n + 1))
        self._offset = np.zeros(n)
        self._grams = (np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1)))

    def reset(self):
        """Forget the warm start (a new interaction)."""
        self._last = None

    def _start(self, start, mean):
        if start is None:
            if self._last is not None:
                return self._last
            start = mean
        else:
            start = np.asarray(start, dtype=float)
            if start.shape != mean.shape or not _finite(start):
                raise ValueError(f'IK start must be a finite ({mean.shape[0]},) vector')
        return np.minimum(np.maximum(start, self._lower), self._upper)

    def _inside(self, q):
        for value, (low, high) in zip(q.tolist(), self._bounds):
            if not low <= value <= high:
                return False
        return True

    def solve(self, target, target_cov, prior_mean, prior_cov, start=None):
        kin, n = self.kinematics, self.kinematics.dof
        target = np.asarray(target, dtype=float)
        mean = np.asarray(prior_mean, dtype=float)
        if target.shape != (3,) or not _finite(target):
            raise ValueError(f'IK target must be a finite (3,) position, got {target!r}')
        if mean.shape != (n,) or not _finite(mean):
            raise ValueError(f'IK prior mean must be a finite ({n},) vector')
        target_white = self._target_whitening.get(target_cov)[0]
        prior_white, prior_trace, changed = self._prior_whitening.get(prior_cov)
        stack, chain, offset = self._stack, self._chain, self._offset
        if changed:
            stack[3:, :n] = prior_white
        goal = target + self._translation if self._rotation is None \
            else self._rotation @ target + self._translation
        y = self._start(start, mean)
        linearize_at = kin.root_position_and_jacobian
        chain_jacobian, chain_error = chain[:, :n], chain[:, n]
        stack_task, stack_prior = stack[:3], stack[3:, n]

        def linearize(q, gram):
            """Root-frame hand position at q; fills gram = [S | r]^T [S | r] at q."""
            position, jacobian = linearize_at(q)
            chain_jacobian[...] = jacobian
            np.subtract(position, goal, out=chain_error)
            np.matmul(target_white, chain, out=stack_task)
            np.subtract(q, mean, out=offset)
            np.matmul(prior_white, offset, out=stack_prior)
            np.matmul(stack.T, stack, out=gram)
            return position

        gram, spare = self._grams
        position = linearize(y, gram)
        cost = gram[n, n]                       # twice the objective
        tolerance = self.step_tolerance ** 2
        # A step is Gauss-Newton's to within 10 % while the damping stays below a tenth of
        # the prior precision's smallest eigenvalue (>= 1 / trace Sigma_y): only then
        # does a short step mean convergence rather than heavy damping.
        undamped = 0.1 / prior_trace
        damping, iterations = 0.0, 0
        while iterations < self.max_iterations:
            iterations += 1
            hessian, gradient = gram[:n, :n], gram[:n, n]
            system = hessian if damping == 0.0 else hessian + damping * self._eye
            _, solution, info = lapack.dposv(system, gradient)
            if info != 0:
                raise np.linalg.LinAlgError('IK normal equations are not positive definite')
            candidate = y - solution
            if self._inside(candidate):
                moved = solution.dot(solution)
                predicted = damping * moved + gradient.dot(solution)
            else:
                candidate = np.minimum(np.maximum(
                    y + _bounded_step(system, gradient, y, kin), self._lower), self._upper)
                taken = candidate - y
                moved = taken.dot(taken)
                predicted = -2.0 * gradient.dot(taken) - taken @ hessian @ taken
            if moved < tolerance and damping <= undamped:
                break
            candidate_position = linearize(candidate, spare)
            decrease = cost - spare[n, n]
            if decrease > 0:
                y, position, cost = candidate, candidate_position, spare[n, n]
                gram, spare = spare, gram
                ratio = decrease / predicted if predicted > 0 else 1.0
                damping *= max(1 / 3, 1 - (2 * ratio - 1) ** 3)
                if damping < 1e-3 * undamped:
                    damping = 0.0
                if decrease <= 1e-12 * cost:
                    break
            else:
                scale = hessian.trace() / n
                damping = 4.0 * damping if damping > 0.0 else 1e-4 * scale
                if damping > 1e12 * scale:
                    break
        self._grams = (gram, spare)
        self._last = y
        covariance = _solve_pd(gram[:n, :n], self._eye)
        error = position - goal
        residual = math.sqrt(error.dot(error))
        position = position - self._translation if self._rotation is None \
            else self._rotation.T @ (position - self._translation)
        return IkSolution(joints=y.copy(), covariance=0.5 * (covariance + covariance.T),
                          position=position, residual=residual,
                          reachable=residual <= self.reach_tolerance, iterations=iterations)


def reference_solve(kinematics, target, target_cov, prior_mean, prior_cov, start=None):
    """The earlier public approach: scipy L-BFGS-B with finite-difference gradients on the
    same objective (for the benchmark only)."""
    px = _precision(target_cov, 3, 'IK target covariance')
    py = _precision(prior_cov, kinematics.dof, 'IK prior covariance')
    mean = np.asarray(prior_mean, dtype=float)

    def cost(q):
        error, offset = kinematics.forward(q) - target, q - mean
        return 0.5 * (error @ px @ error + offset @ py @ offset)

    x0 = mean if start is None else np.asarray(start, dtype=float)
    result = minimize(cost, np.clip(x0, kinematics.lower, kinematics.upper), method='L-BFGS-B',
                      bounds=list(zip(kinematics.lower, kinematics.upper)))
    return result.x
