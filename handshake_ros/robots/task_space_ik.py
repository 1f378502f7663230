"""Task-space conditioning of the paper (Eq. inv_kin, after Gomez-Gonzalez et al. 2020):

    y* = argmax_y  N(f(y) | x*, Sigma_x) * N(y | mu_y, Sigma_y)   within joint bounds,

f the forward kinematics of the robot's URDF. Solved by projected Levenberg-Marquardt
on the analytic Jacobian (Pinocchio), warm-started from the last solution, with the
Laplace covariance (Sigma_y^-1 + J^T Sigma_x^-1 J)^-1 at the optimum. The earlier
public code used L-BFGS with finite differences, a few ms per call, and returned a
wrong covariance; `reference_solve` keeps that approach for the benchmark.
"""
from dataclasses import dataclass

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
    iterations: int


def _precision(cov, size, what):
    cov = np.asarray(cov, dtype=float)
    if cov.ndim == 0:
        cov = np.eye(size) * cov
    elif cov.ndim == 1:
        cov = np.diag(cov)
    if cov.shape != (size, size) or not np.isfinite(cov).all():
        raise ValueError(f'{what} must be a finite variance, ({size},) or ({size}, {size}), '
                         f'got shape {cov.shape}')
    cov = 0.5 * (cov + cov.T)
    try:
        np.linalg.cholesky(cov)
    except np.linalg.LinAlgError as error:
        raise ValueError(f'{what} is not positive definite') from error
    return np.linalg.inv(cov)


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
    """Prior-weighted inverse kinematics of one arm (see the module docstring)."""

    def __init__(self, kinematics, max_iterations=30, step_tolerance=1e-5,
                 reach_tolerance=0.01):
        self.kinematics = kinematics
        self.max_iterations = int(max_iterations)
        self.step_tolerance = float(step_tolerance)
        self.reach_tolerance = float(reach_tolerance)
        self._last = None

    def reset(self):
        """Forget the warm start (a new interaction)."""
        self._last = None

    def solve(self, target, target_cov, prior_mean, prior_cov, start=None):
        kin = self.kinematics
        target = np.asarray(target, dtype=float)
        mean = np.asarray(prior_mean, dtype=float)
        if target.shape != (3,) or not np.isfinite(target).all():
            raise ValueError(f'IK target must be a finite (3,) position, got {target!r}')
        if mean.shape != (kin.dof,) or not np.isfinite(mean).all():
            raise ValueError(f'IK prior mean must be a finite ({kin.dof},) vector')
        px = _precision(target_cov, 3, 'IK target covariance')
        py = _precision(prior_cov, kin.dof, 'IK prior covariance')
        if start is None:
            start = self._last if self._last is not None else mean
        y = np.clip(np.asarray(start, dtype=float), kin.lower, kin.upper)

        def cost_terms(q):
            position, jacobian = kin.position_and_jacobian(q)
            error, offset = position - target, q - mean
            cost = 0.5 * (error @ px @ error + offset @ py @ offset)
            return cost, position, jacobian, error, offset

        cost, position, jacobian, error, offset = cost_terms(y)
        damping, iterations = 1e-4 * np.trace(jacobian.T @ px @ jacobian + py) / kin.dof, 0
        for iterations in range(1, self.max_iterations + 1):
            hessian = jacobian.T @ px @ jacobian + py
            gradient = jacobian.T @ px @ error + py @ offset
            step = _bounded_step(hessian + damping * np.eye(kin.dof), gradient, y, kin)
            candidate = np.clip(y + step, kin.lower, kin.upper)
            terms = cost_terms(candidate)
            taken = candidate - y
            # Model decrease of the damped step: -g.d - d.H.d / 2 = (lambda |d|^2 - g.d) / 2.
            predicted = 0.5 * (damping * (taken @ taken) - gradient @ taken)
            actual = cost - terms[0]
            if actual > 0:
                moved = np.abs(candidate - y).max()
                y, (cost, position, jacobian, error, offset) = candidate, terms
                ratio = actual / predicted if predicted > 0 else 1.0
                damping *= max(1 / 3, 1 - (2 * ratio - 1) ** 3)
                if moved < self.step_tolerance or actual < 1e-12 * max(cost, 1e-300):
                    break
            else:
                damping *= 4.0
                if damping > 1e12:
                    break
        hessian = jacobian.T @ px @ jacobian + py
        covariance = np.linalg.inv(hessian)
        self._last = y.copy()
        residual = float(np.linalg.norm(error))
        return IkSolution(joints=y, covariance=0.5 * (covariance + covariance.T),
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
