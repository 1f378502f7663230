"""Task-space conditioning of the paper (Eq. inv_kin, after Gomez-Gonzalez et al. 2020):

    y* = argmax_y  N(f(y) | x*, Sigma_x) * N(y | mu_y, Sigma_y)   within joint bounds,

f the forward kinematics of the robot's URDF. Solved by projected Levenberg-Marquardt
on the analytic Jacobian (Pinocchio), warm-started from the last solution, with the
Laplace covariance (Sigma_y^-1 + J^T Sigma_x^-1 J)^-1 at the optimum. The earlier
public code used L-BFGS with finite differences, a few ms per call, and returned a
wrong covariance; `reference_solve` keeps that approach for the benchmark.

The solver runs once per control frame on 4x4 systems, where every numpy call costs
about a microsecond, so it is written to make few of them: both Gaussian terms are
whitened (W^T W = Sigma^-1, recomputed only when a covariance's values change) and
stacked into one residual r = [Wx (f(y) - x*); Wy (y - mu)] with Jacobian
S = [Wx J; Wy], and a single product [S | r]^T [S | r] gives the Gauss-Newton matrix,
the gradient and twice the cost at once. The Gauss-Newton matrix is always positive
definite (the prior), so damping starts at zero and only grows after a step that fails
to lower the cost. Steps are Newton's where that is safe (see `TaskSpaceIk.solve`):
with the prior keeping a residual open that Sigma_x weights heavily, Gauss-Newton alone
converges linearly, slowly near a stretched arm. Iterations stop once the next step
would be shorter than the tolerance, extrapolated from the last two. The bound logic
(an exact box-constrained step, in plain floats) runs only when a step leaves the box.
"""
from dataclasses import dataclass
import functools
import math

import numpy as np
from scipy.linalg import lapack

from handshake_ros.robots.arm_kinematics import CROSS_TENSOR


@dataclass(frozen=True)
class IkSolution:
    joints: np.ndarray      # (n,) y*
    precision: np.ndarray   # (n, n) Sigma_y^-1 + J^T Sigma_x^-1 J at y* (Gauss-Newton)
    position: np.ndarray    # (3,) f(y*)
    residual: float         # |f(y*) - x*| in metres
    reachable: bool         # residual within the solver's reach tolerance
    iterations: int         # steps computed (one shorter than the tolerance is not taken)

    @functools.cached_property
    def covariance(self):
        """(n, n) Laplace covariance at y*, the precision's inverse: computed when first
        asked, as the controller follows the posterior mean and does not ask."""
        covariance = _solve_pd(self.precision, np.eye(len(self.joints)))
        return 0.5 * (covariance + covariance.T)


#: The longest Gauss-Newton step (rad) whose predicted residual weights the curvature
#: term; beyond it the Gauss-Newton step is taken (far from the optimum that prediction,
#: and so the Newton model, misleads).
TRUST_STEP = 0.1
#: Squared contraction of two undamped steps, |d_k|^2 / |d_k-1|^2, above which the
#: curvature term is recomputed (a stale term contracts slowly: 0.04 is c = 1/5).
SLOW_CONTRACTION = 0.04
#: Distance (rad) to a bound within which a joint still counts as on it (a clipped step
#: leaves it an ulp or so away).
FACE_TOLERANCE = 1e-12


def _finite(vector):
    return all(map(math.isfinite, vector.tolist()))


def _key(cov):
    """What identifies a covariance's values (a float, or an array's shape and bytes)."""
    if type(cov) is float:
        return cov
    cov = np.asarray(cov, dtype=float)
    return cov.shape, cov.tobytes()


def _whitening(cov, size, what):
    """(W, trace): W lower triangular with W^T W = Sigma^-1 (W = L^-1 for the Cholesky
    factor Sigma = L L^T) and trace(Sigma), for Sigma given as a variance, (size,)
    variances or a (size, size) matrix (its symmetric part)."""
    cov = np.asarray(cov, dtype=float)
    if cov.ndim < 2:
        variances = cov.tolist()
        variances = [variances] * size if cov.ndim == 0 else variances
        if len(variances) != size or not all(map(math.isfinite, variances)):
            raise ValueError(f'{what} must be a finite variance, ({size},) or ({size}, '
                             f'{size}), got shape {cov.shape}')
        if min(variances) <= 0.0:
            raise ValueError(f'{what} is not positive definite')
        return np.diag([1.0 / math.sqrt(v) for v in variances]), math.fsum(variances)
    if cov.shape != (size, size):
        raise ValueError(f'{what} must be a finite variance, ({size},) or ({size}, {size}), '
                         f'got shape {cov.shape}')
    cov = 0.5 * (cov + cov.T)
    factor, info = lapack.dpotrf(cov, lower=1)
    if info == 0:
        inverse, info = lapack.dtrtri(factor, lower=1)
    trace = float(cov.trace())
    # NaN or inf off the diagonal make the factorisation fail (a NaN pivot), on it the
    # trace infinite (or the factorisation fail): the full check only then, for the message.
    if info != 0 or not math.isfinite(trace):
        if not np.isfinite(cov).all():
            raise ValueError(f'{what} must be a finite variance, ({size},) or ({size}, '
                             f'{size}), got non-finite values')
        if info != 0:
            raise ValueError(f'{what} is not positive definite')
    return inverse, trace


def _precision(cov, size, what):
    whitening = _whitening(cov, size, what)[0]
    return whitening.T @ whitening


def _solve_pd(system, rhs):
    """Cholesky solve without numpy's per-call checks (4x4 systems on a per-frame path)."""
    _, solution, info = lapack.dposv(system, rhs)
    if info != 0:
        raise np.linalg.LinAlgError('IK normal equations are not positive definite')
    return solution


def _leaves(values, bounds):
    """Whether any of the floats `values` is outside its (low, high) in `bounds`."""
    for value, (low, high) in zip(values, bounds):
        if not low <= value <= high:
            return True
    return False


def _clamped_sum(values, steps, bounds):
    """values + steps, each clamped to its (low, high) in `bounds`, as floats (as
    min(max(v, low), high), without two builtin calls a joint)."""
    clamped = []
    for value, step, (low, high) in zip(values, steps, bounds):
        value += step
        if low > value:
            value = low
        if high < value:
            value = high
        clamped.append(value)
    return clamped


def _small_solve(matrix, rhs):
    """x with matrix @ x = rhs for a small positive definite matrix, lists of floats
    (Gaussian elimination: no numpy calls for a 1x1 or 2x2 system)."""
    size = len(rhs)
    rows = [list(row) + [value] for row, value in zip(matrix, rhs)]
    for k in range(size):
        pivot = rows[k][k]
        for i in range(k + 1, size):
            factor = rows[i][k] / pivot
            for j in range(k, size + 1):
                rows[i][j] -= factor * rows[k][j]
    solution = [0.0] * size
    for k in range(size - 1, -1, -1):
        solution[k] = (rows[k][size] - sum(rows[k][j] * solution[j]
                                           for j in range(k + 1, size))) / rows[k][k]
    return solution


def _held_face(face, y, bounds):
    """(joints, steps to their bound, sides) of the joints of `face` that y is on
    (within FACE_TOLERANCE of a bound; side 1 the lower one, -1 the upper)."""
    held, fixed, sides = [], [], []
    for j in face:
        low, high = bounds[j]
        if y[j] - low <= FACE_TOLERANCE:
            held.append(j), fixed.append(low - y[j]), sides.append(1.0)
        elif high - y[j] <= FACE_TOLERANCE:
            held.append(j), fixed.append(high - y[j]), sides.append(-1.0)
    return held, fixed, sides


def _one_face_step(column, free_step, y, bounds, j, t, side):
    """The box minimiser with joint j alone held, at step t on its bound (`side` as in
    _held_face), given `column`, the j-th column of A^-1: the first pass of
    _bounded_step's walk, written out for most bounded steps of a solve. None unless no
    free joint leaves the box and the model pushes joint j outwards (the walk decides
    then)."""
    weight = (t - free_step[j]) / column[j]
    if not side * weight >= 0.0:
        return None
    target = [x + c * weight for x, c in zip(free_step, column)]
    target[j] = t
    for i, start, change, (low, high) in zip(range(len(target)), y, target, bounds):
        if i != j and not low <= start + change <= high:
            return None
    return target


def _bounded_step(inverse, free_step, y, bounds, face=()):
    """(step, held) as lists: the minimiser d of the quadratic model q(d) = g.d + d.A.d / 2
    over the joint box, lower <= y + d <= upper, given its unconstrained minimiser
    `free_step` x = -A^-1 g and `inverse` A^-1 (a nested list); `held` lists the joints
    on a bound. (A projected step alone would distort the free joints, and stall on a
    bound.) Primal active set: from d = 0 (y is inside), move towards the minimiser with
    the held joints fixed, x + A^-1 E_H w with w = (A^-1)_HH^-1 (t_H - x_H), up to the
    first bound in the way (then hold that joint there), and release the held joint that
    the model pulls back inside the most (its slope w_j of the wrong sign) until none.

    `face`: joints to start held, those of the last step's face that y is still on (within
    FACE_TOLERANCE of a bound): successive steps of a solve mostly stay on one face, and
    starting there saves walking to it again. The minimiser is the same (the model is
    strictly convex); only the path to it is shorter."""
    joints = range(len(free_step))
    step, weights = [0.0] * len(free_step), []
    held, fixed, sides = _held_face(face, y, bounds)
    if len(held) == 1:
        target = _one_face_step([row[held[0]] for row in inverse], free_step, y, bounds,
                                held[0], fixed[0], sides[0])
        if target is not None:
            return target, held
    for j, t in zip(held, fixed):
        step[j] = t
    for _ in range(4 * len(free_step)):
        if not held:
            target = free_step
        elif len(held) == 1:
            j = held[0]
            weights = [(fixed[0] - free_step[j]) / inverse[j][j]]
            target = [x + row[j] * weights[0] for x, row in zip(free_step, inverse)]
        else:
            weights = _small_solve([[inverse[a][b] for b in held] for a in held],
                                   [t - free_step[j] for t, j in zip(fixed, held)])
            target = [x + sum(row[j] * w for j, w in zip(held, weights))
                      for x, row in zip(free_step, inverse)]
        for j, t in zip(held, fixed):
            target[j] = t
        # The first free joint to reach a bound on the way from step to target.
        fraction, blocking = 1.0, None
        for j in joints:
            if j in held:
                continue
            low, high = bounds[j]
            end = y[j] + target[j]
            if end > high or end < low:
                limit, side = (high, -1.0) if end > high else (low, 1.0)
                part = (limit - y[j] - step[j]) / (target[j] - step[j])
                if part < fraction:
                    fraction, blocking = part, (j, limit - y[j], side)
        if blocking is not None:
            step = [a + fraction * (b - a) for a, b in zip(step, target)]
            j, t, side = blocking
            held.append(j), fixed.append(t), sides.append(side)
            step[j] = t
            continue
        step = target
        if not held:
            break
        # The model's slope on a held joint is w_j: one on its lower bound (side 1) must
        # have w_j >= 0 (pushing down), on its upper bound (side -1) w_j <= 0; release the
        # worst.
        worst, k = min((side * w, k) for k, (side, w) in enumerate(zip(sides, weights)))
        if worst >= 0.0:
            break
        del held[k], fixed[k], sides[k]
    return step, held


class TaskSpaceIk:
    """Prior-weighted inverse kinematics of one arm (see the module docstring).

    An instance keeps the warm start, caches and work buffers: use one per thread."""

    def __init__(self, kinematics, max_iterations=30, step_tolerance=1e-5,
                 reach_tolerance=0.01, second_order=True):
        """`step_tolerance` (rad): stop once the next step would be shorter.
        `second_order`: Newton steps, adding to Gauss-Newton the curvature of f weighted by
        the residual (exact from the Jacobian of a revolute arm); see `solve`. The
        covariance is the Laplace (Gauss-Newton) one either way."""
        self.kinematics = kinematics
        self.max_iterations = int(max_iterations)
        self.step_tolerance = float(step_tolerance)
        self.reach_tolerance = float(reach_tolerance)
        self.second_order = bool(second_order) and kinematics.revolute
        self._linearize = kinematics.root_linearizer()
        # The last solution (y, y as a list, root-frame hand position, Jacobian), whether
        # that Jacobian is still in the stack and whether its target was out of reach.
        self._last, self._stacked, self._open, self._face = None, False, False, ()
        n = self._n = kinematics.dof
        rotation = kinematics.base_rotation
        self._rotation = None if np.array_equal(rotation, np.eye(3)) else rotation
        self._rotation_t = rotation.T.copy()
        self._unit_cross_map = CROSS_TENSOR @ rotation
        self._translation = kinematics.base_translation
        # The task-space error is taken in the model's root frame, e = p - (t + R x*), so
        # the base rotation goes into the target whitening: Wx R^T. Block diagonal
        # (Wx R^T, 0, Wy): the zero block skips the Jacobian's angular rows.
        self._whitening = np.zeros((3 + n, 6 + n))
        self._target_key = self._prior_key = self._cross_map = self._prior_trace = None
        self._bounds = tuple(zip(kinematics.lower.tolist(), kinematics.upper.tolist()))
        self._eye = np.eye(n)
        # The unwhitened stack [[J, e], [J_angular, 0], [I, y - mu]] (J, e in the root frame),
        # the whitened one [S | r] and two Gram matrices [S | r]^T [S | r] with views of
        # their Gauss-Newton matrix and gradient (the current point's and a candidate's).
        raw = self._raw = np.zeros((6 + n, n + 1))
        raw[6:, :n] = self._eye
        stack = self._stack = np.zeros((3 + n, n + 1))
        self._stack_t = stack.T
        grams = (np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1)))
        self._grams = tuple((gram, gram[:n, :n], gram[:n, n]) for gram in grams)
        self._cost_index = (n + 1) * (n + 1) - 1
        predictor = np.ones(n + 1)              # [d; 1]: r + S d = [S | r] [d; 1]
        self._views = (raw[:6, :n], raw[:3, n], raw[6:, n], raw[:3, :n], raw[3:6, :n],
                       stack[:3], predictor, predictor[:n])

    def reset(self):
        """Forget the warm start (a new interaction)."""
        self._last, self._stacked, self._open, self._face = None, False, False, ()

    def _box_step(self, factor, system, free_step, y, bounds, face):
        """_bounded_step on the model `system`, whose Cholesky factor `factor` (from the
        solve of its free step) gives the one column of A^-1 a step with one joint held
        needs: the whole inverse only for the walk."""
        held, fixed, sides = _held_face(face, y, bounds)
        if len(held) == 1:
            j = held[0]
            column = lapack.dpotrs(factor, self._eye[j])[0].tolist()
            step = _one_face_step(column, free_step, y, bounds, j, fixed[0], sides[0])
            if step is not None:
                return step, held
        return _bounded_step(_solve_pd(system, self._eye).tolist(), free_step, y, bounds, face)

    def _start(self, start, mean, bounds):
        if start is not None:
            start = np.asarray(start, dtype=float)
            if start.shape != mean.shape or not _finite(start):
                raise ValueError(f'IK start must be a finite ({mean.shape[0]},) vector')
        values = (mean if start is None else start).tolist()
        return np.array([min(max(value, low), high)
                         for value, (low, high) in zip(values, bounds)])

    def _box(self, bounds):
        """The (low, high) float pairs of a solve: the joint limits, or `bounds` (lower,
        upper) within them (in floats: two vectors of a few joints)."""
        if bounds is None:
            return self._bounds
        lower, upper = (np.asarray(b, dtype=float) for b in bounds)
        if lower.shape != (self._n,) or upper.shape != (self._n,) or not (
                _finite(lower) and _finite(upper)):
            raise ValueError(f'IK bounds must be two finite ({self._n},) vectors')
        lower, upper = lower.tolist(), upper.tolist()
        box = []
        for low, high, (limit_low, limit_high) in zip(lower, upper, self._bounds):
            low = min(max(low, limit_low), limit_high)
            box.append((low, max(min(high, limit_high), low)))
        return tuple(box)

    def solve(self, target, target_cov, prior_mean, prior_cov, start=None, bounds=None):
        """The MAP joints for hand target x* (3,) with covariance Sigma_x (a variance, (3,)
        variances or (3, 3), in the base frame) and the prior N(mu, Sigma_y) (Sigma_y
        likewise), from `start`, else the last solution, else mu; within the joint
        limits, or within `bounds` (lower, upper) inside them (a warm start outside
        them is moved onto them).

        Damped (Levenberg-Marquardt) steps on the joint box: a step that would leave it is
        the exact minimiser of the step's quadratic model within the box. With
        `second_order`, the model's matrix adds to Gauss-Newton's the curvature of f
        weighted by Px times the residual that the (bounded) Gauss-Newton step predicts,
        near the optimum's residual (the current one would also count the part the step
        removes). It is computed at the first step shorter than TRUST_STEP (longer ones
        are taken as Gauss-Newton's) and kept, a quasi-Newton model, unless the steps
        contract slowly; where it is not positive definite the step is Gauss-Newton's.
        After a target out of reach (the residual stays open at the optimum), a longer
        step weights the curvature by the current residual instead: Gauss-Newton alone
        overshoots there, and the controller's capped solves ended far from the optimum."""
        n = self._n
        target = np.asarray(target, dtype=float)
        mean = np.asarray(prior_mean, dtype=float)
        if target.shape != (3,) or not _finite(target):
            raise ValueError(f'IK target must be a finite (3,) position, got {target!r}')
        if mean.shape != (n,) or not _finite(mean):
            raise ValueError(f'IK prior mean must be a finite ({n},) vector')
        whitening, raw, stack, stack_t = self._whitening, self._raw, self._stack, self._stack_t
        # The whitenings, recomputed only when a covariance's shape or values change (a
        # byte comparison, a fraction of a microsecond).
        key = _key(target_cov)
        if key != self._target_key:
            if type(key) is float and math.isfinite(key) and key > 0.0:
                # A variance that changes every frame (the controller's target is as
                # uncertain as its prediction): the unit whitening scaled, no factoring.
                scale = 1.0 / math.sqrt(key)
                np.multiply(self._rotation_t, scale, out=whitening[:3, :3])
                self._cross_map = self._unit_cross_map * scale
            else:
                target_white = _whitening(target_cov, 3, 'IK target covariance')[0] \
                    @ self._rotation_t
                whitening[:3, :3] = target_white
                self._cross_map = CROSS_TENSOR @ target_white.T
            self._target_key = key
        key = _key(prior_cov)
        if key != self._prior_key:
            prior_white, self._prior_trace = _whitening(prior_cov, n, 'IK prior covariance')
            whitening[3:, 6:] = prior_white
            self._prior_key = key
        (raw_jacobian, raw_error, raw_offset, raw_linear, raw_angular, stack_task, predictor,
         predictor_step) = self._views
        goal = target + self._translation if self._rotation is None \
            else self._rotation @ target + self._translation
        (gram, hessian, gradient), spare = self._grams
        stacked, self._stacked = self._stacked, False   # (until this call returns)
        bounds = self._box(bounds)
        if start is None and self._last is not None and not _leaves(self._last[1], bounds):
            # The warm start's linearization is still valid; its Jacobian may still be in
            # the stack.
            y, y_list, position, jacobian = self._last
            if not stacked:
                raw_jacobian[...] = jacobian
        else:
            y = self._start(self._last[0] if start is None and self._last is not None
                            else start, mean, bounds)
            y_list = y.tolist()
            position, jacobian = self._linearize(y)
            raw_jacobian[...] = jacobian
        np.subtract(position, goal, out=raw_error)
        np.subtract(y, mean, out=raw_offset)
        np.matmul(whitening, raw, out=stack)
        np.matmul(stack_t, stack, out=gram)
        cost = gram.item(self._cost_index)           # twice the objective
        # Out of reach: the last target and this start's residual (see the docstring).
        beyond = self._open and math.hypot(*raw_error.tolist()) > self.reach_tolerance
        kin, eye, cost_index = self.kinematics, self._eye, self._cost_index
        linearize = self._linearize
        cross_map, tolerance = self._cross_map, self.step_tolerance ** 2
        # A step is within 10 % of the undamped one while the damping stays below a tenth
        # of the prior precision's smallest eigenvalue (>= 1 / trace Sigma_y): only then
        # does a short step mean convergence rather than heavy damping.
        undamped = 0.1 / self._prior_trace
        second_order = self.second_order
        curvature, refresh, stacked = None, second_order, True
        damping, iterations, previous, face, previous_face = 0.0, 0, None, None, None
        # The joints held by the last bounded step, this solve's or the last one's: where
        # the next bounded step starts (see _bounded_step).
        hint = self._face
        while iterations < self.max_iterations:
            iterations += 1
            model = hessian
            system = hessian if damping == 0.0 else hessian + damping * eye
            if refresh and stacked:
                # The stack holds the current point. The residual the Gauss-Newton step
                # d (held on the bounds it would cross) predicts is trusted for a short
                # step only, else that step is taken.
                factor, solution, info = lapack.dposv(system, gradient)
                if info == 0:
                    np.negative(solution, out=predictor_step)
                    step_list = predictor_step.tolist()
                    if _leaves([a + b for a, b in zip(y_list, step_list)], bounds):
                        step_list, hint = self._box_step(factor, system, step_list, y_list,
                                                         bounds, hint)
                        predictor_step[...] = step_list
                    if math.hypot(*step_list) < TRUST_STEP:
                        # The weight Px e' = Wx^T (r + S d) for that residual e', as its
                        # cross matrix: one product with CROSS_TENSOR Wx^T.
                        curvature = kin.crossed_position_hessian(
                            raw_linear, raw_angular, cross_map @ (stack_task @ predictor))
                        refresh = False
                    elif beyond:
                        # The last target was out of reach, so the residual stays open
                        # at the optimum and the Gauss-Newton step, blind to the
                        # curvature, overshoots: the curvature weighted by the current
                        # residual instead.
                        curvature = kin.crossed_position_hessian(
                            raw_linear, raw_angular, cross_map @ stack_task[:, n])
                    else:
                        curvature = None
            if curvature is not None:
                model = hessian + curvature
                system = model if damping == 0.0 else model + damping * eye
                factor, solution, info = lapack.dposv(system, gradient)
            elif not (refresh and stacked):
                factor, solution, info = lapack.dposv(system, gradient)
            if info != 0 and curvature is not None:
                model = hessian                     # not convex here: Gauss-Newton
                system = model if damping == 0.0 else model + damping * eye
                factor, solution, info = lapack.dposv(system, gradient)
            if info != 0:
                raise np.linalg.LinAlgError('IK normal equations are not positive definite')
            candidate = y - solution
            candidate_list = candidate.tolist()
            if _leaves(candidate_list, bounds):
                step, held = self._box_step(factor, system, [-x for x in solution.tolist()],
                                            y_list, bounds, hint)
                hint = held
                candidate_list = _clamped_sum(y_list, step, bounds)
                candidate, face = np.array(candidate_list), tuple(sorted(held))
            else:
                face = None
            moved = math.dist(candidate_list, y_list) ** 2
            if moved < tolerance and damping <= undamped:
                break
            candidate_position, candidate_jacobian = linearize(candidate)
            raw_jacobian[...] = candidate_jacobian
            np.subtract(candidate_position, goal, out=raw_error)
            np.subtract(candidate, mean, out=raw_offset)
            np.matmul(whitening, raw, out=stack)
            candidate_gram = spare[0]
            np.matmul(stack_t, stack, out=candidate_gram)
            candidate_cost = candidate_gram.item(cost_index)
            decrease = cost - candidate_cost
            if decrease > 0.0:
                free = damping <= undamped
                if damping > 0.0:
                    # Gain ratio: the decrease over the model's, -g.d - d.H.d / 2 for the
                    # step d taken and H the model's matrix (both times two).
                    taken = candidate - y
                    predicted = float(-2.0 * gradient.dot(taken) - taken @ model @ taken)
                    ratio = decrease / predicted if predicted > 0.0 else 1.0
                    damping *= max(1 / 3, 1 - (2 * ratio - 1) ** 3)
                    if damping < 1e-3 * undamped:
                        damping = 0.0
                y, y_list, cost, stacked = candidate, candidate_list, candidate_cost, True
                position, jacobian = candidate_position, candidate_jacobian
                (gram, hessian, gradient), spare = spare, (gram, hessian, gradient)
                if decrease <= 1e-12 * cost:
                    break
                if free and previous is not None and face == previous_face:
                    # Two undamped steps in a row (on the same face of the joint box)
                    # contracting by c = |d_k| / |d_k-1| < 1/2: the next one, about c |d_k|
                    # (less under quadratic convergence), would be below the tolerance,
                    # so y is already that close to the optimum.
                    if moved < 0.25 * previous and moved * moved < tolerance * previous:
                        break
                    # Contracting slowly: a stale (or no) curvature term.
                    refresh = refresh or (second_order and moved > SLOW_CONTRACTION * previous)
                previous, previous_face = (moved if free else None), face
            else:
                previous, stacked = None, False
                scale = float(hessian.trace()) / n
                damping = 4.0 * damping if damping > 0.0 else 1e-4 * scale
                if damping > 1e12 * scale:
                    break
        self._grams = ((gram, hessian, gradient), spare)
        self._face = tuple(hint)
        self._last, self._stacked = (y, y_list, position, jacobian), stacked
        # |f(y) - x*|: the root-frame error, still in the stack if y was linearized last.
        residual = math.hypot(*(raw_error if stacked else position - goal).tolist())
        self._open = residual > self.reach_tolerance
        position = position - self._translation if self._rotation is None \
            else self._rotation.T @ (position - self._translation)
        return IkSolution(joints=y.copy(), precision=hessian.copy(),
                          position=position, residual=residual,
                          reachable=residual <= self.reach_tolerance, iterations=iterations)


def reference_solve(kinematics, target, target_cov, prior_mean, prior_cov, start=None,
                    bounds=None):
    """The earlier public approach: scipy L-BFGS-B with finite-difference gradients on the
    same objective (for the benchmark only; scipy.optimize costs a node 0.3 s to import),
    within the joint limits or `bounds` (lower, upper) inside them."""
    from scipy.optimize import minimize
    px = _precision(target_cov, 3, 'IK target covariance')
    py = _precision(prior_cov, kinematics.dof, 'IK prior covariance')
    mean = np.asarray(prior_mean, dtype=float)

    def cost(q):
        error, offset = kinematics.forward(q) - target, q - mean
        return 0.5 * (error @ px @ error + offset @ py @ offset)

    lower, upper = kinematics.lower, kinematics.upper
    if bounds is not None:
        lower = np.clip(bounds[0], kinematics.lower, kinematics.upper)
        upper = np.clip(bounds[1], lower, kinematics.upper)
    x0 = mean if start is None else np.asarray(start, dtype=float)
    result = minimize(cost, np.clip(x0, lower, upper), method='L-BFGS-B',
                      bounds=list(zip(lower, upper)))
    return result.x
