"""Probabilistic Movement Primitives (paper Sec. II-B and III-C, DESIGN.md section 7).

A trajectory y(z) in R^D at phase z in [0, 1] is modelled as

    y(z) = Phi(z) w + offset + eps,   Phi(z) = kron(I_D, phi(z)^T),
    w ~ N(mean_w, cov_w),             eps ~ N(0, noise),

with the weights laid out DoF-major, w = [w_dof0 (K values), w_dof1 (K values), ...]. With
that layout Phi(z) w is just ``mean_w.reshape(D, K) @ phi(z)``, so no Kronecker matrix is
ever built on a hot path.

A ProMP is immutable: its arrays are read-only and every operation (conditioning, affine
maps) returns a new ProMP. The earlier public code updated its parameters in place, so
conditioning accumulated across control frames and froze the arm on stale goals.
"""
from dataclasses import dataclass, replace
import functools
import math
import operator
import zipfile

import numpy as np
from scipy.linalg import blas, cho_factor, cho_solve, lapack

from handshake_ros.core.rbf_basis import positive_number, RbfBasis, read_only

FILE_FORMAT = 'handshake_promp'
FILE_VERSION = 1

#: Added to every observation covariance in `ProMP.condition` (rad^2, i.e. ~3e-5 rad std):
#: even a positive definite but numerically negligible R must not make the innovation
#: covariance singular or push the posterior variance below round-off.
OBSERVATION_FLOOR = 1e-9

# Absolute term of the trace-relative regulariser, so that an all-zero covariance (one demo,
# or an affine map onto a constant) still becomes positive definite.
_TINY = 1e-12
# Relative jitter for affine maps that collapse directions (scale without full row rank).
_AFFINE_JITTER = 1e-10
_FIT_METHODS = ('ridge', 'jerk')


def _steps(steps):
    try:
        steps = operator.index(steps)
    except TypeError:
        raise ValueError(f'steps must be an integer, got {steps!r}') from None
    if steps < 2:
        raise ValueError(f'steps must be >= 2, got {steps}')
    return steps


def _regularised(cov, amount):
    """cov + amount * (mean variance + tiny) * I: scale-aware, and PD even for cov = 0."""
    dim = cov.shape[0]
    return cov + amount * (np.trace(cov) / dim + _TINY) * np.eye(dim)


def _all_finite(vector):
    """A short 1-D array holds no NaN or inf; for a few values plain Python beats numpy's
    isfinite-and-reduce (two calls of ~1 us each)."""
    return all(map(math.isfinite, vector.tolist()))


def _triangles(dof):
    """Getters of the strictly lower and the mirrored upper entries of a flat (D, D)."""
    pairs = [(row * dof + col, col * dof + row) for row in range(dof) for col in range(row)]
    return operator.itemgetter(*(a for a, _ in pairs)), operator.itemgetter(*(b for _, b in pairs))


_TRIANGLES = {}


def _asymmetry(values, dof):
    """max |A - A^T| of a finite (D, D) matrix given as its D^2 values (a list). For a 4 x 4
    C-level maps over item getters cost a fifth of numpy's abs(A - A.T).max()."""
    if dof < 3:
        return abs(values[1] - values[2]) if dof == 2 else 0.0
    getters = _TRIANGLES.get(dof)
    if getters is None:
        getters = _TRIANGLES[dof] = _triangles(dof)
    lower, upper = getters
    differences = list(map(operator.sub, lower(values), upper(values)))
    return max(max(differences), -min(differences))


@functools.lru_cache(maxsize=16)
def _noise_diagonal(dof, variance):
    """The flat (D, D) diagonal of variance + OBSERVATION_FLOOR, read-only: what one variance
    adds to S row by row. Cached: a controller observes its state with one variance."""
    return read_only(np.eye(dof).reshape(-1) * (variance + OBSERVATION_FLOOR))


def _is_pd(matrix):
    """Cholesky test via raw LAPACK (~0.4 us for 4 x 4; np.linalg.cholesky takes ~3 us)."""
    return lapack.dpotrf(matrix)[1] == 0


class PosteriorMean:
    """y(phase)'s mean for weights `mean_w`: what `ProMP.conditioned_mean` returns, and
    what `ProMP.mean` evaluates."""

    def __init__(self, basis, mean_w, offset):
        self._basis, self._offset = basis, offset
        self._weights = mean_w.reshape(len(offset), basis.count).T

    def __call__(self, phase):
        mean = self._basis(phase) @ self._weights + self._offset
        return mean[0] if np.ndim(phase) == 0 else mean


#: Weight of the jerk penalty: on noisy synthetic reaches (0.03 rad) the error against the
#: true curve was lowest near 1e-7 for every basis size; 1e-6 already oversmooths.
DEFAULT_JERK = 1e-7


@functools.lru_cache(maxsize=64)
def _grid_basis(basis, steps):
    """Read-only (steps, K) basis on linspace(0, 1, steps); cached, it is on every hot path."""
    return read_only(basis(np.linspace(0.0, 1.0, _steps(steps))))


@functools.lru_cache(maxsize=32)
def _projection(basis, steps, method, ridge, jerk):
    """(grid basis, A^-1 Phi^T (K, steps)) from one Cholesky factorisation of A.

    Every demo and DoF then costs one product with this cached matrix, all in a single
    matmul. Solving the M*D right-hand sides with cho_solve each time is equivalent, but its
    triangular solves are multi-threaded in OpenBLAS and stalled at ~15 ms (instead of
    ~50 us) whenever another process kept the cores busy; the matmul does not.
    """
    phi = _grid_basis(basis, steps)
    gram = phi.T @ phi + ridge * np.eye(basis.count)
    if method == 'jerk':
        gamma = basis.third_derivative(np.linspace(0.0, 1.0, steps))
        gram += jerk * (gamma.T @ gamma)
    try:
        factor = cho_factor(gram)
    except np.linalg.LinAlgError:
        raise ValueError(f'normal equations of {basis} on {steps} steps are singular; '
                         'increase ridge or steps') from None
    return phi, read_only(cho_solve(factor, phi.T))


def _stack_demos(demos):
    """Validated demos concatenated into one (sum T, D) array, with their lengths."""
    arrays = []
    for index, demo in enumerate(demos):
        try:
            array = np.asarray(demo, dtype=float)
        except (TypeError, ValueError) as error:
            raise ValueError(f'demo {index}: not a numeric array ({error})') from None
        if array.ndim != 2:
            raise ValueError(f'demo {index}: expected a (frames, dofs) array, '
                             f'got shape {array.shape}')
        if array.shape[0] < 2:
            raise ValueError(f'demo {index}: needs >= 2 frames, got {array.shape[0]}')
        if array.shape[1] < 1:
            raise ValueError(f'demo {index}: has no dofs')
        if arrays and array.shape[1] != arrays[0].shape[1]:
            raise ValueError(f'demo {index}: has {array.shape[1]} dofs, '
                             f'demo 0 has {arrays[0].shape[1]}')
        arrays.append(array)
    if not arrays:
        raise ValueError('no demos')
    flat = np.concatenate(arrays)
    if not np.isfinite(flat).all():
        bad = next(i for i, array in enumerate(arrays) if not np.isfinite(array).all())
        raise ValueError(f'demo {bad}: contains NaN or inf')
    return flat, np.array([array.shape[0] for array in arrays])


def _resample_stack(flat, lengths, steps):
    """(D, M, steps): every demo linearly interpolated onto one phase grid, in one gather.

    DoF-major so that the per-(demo, step) fractions broadcast along long inner loops; with
    the DoF last the arithmetic ran four elements at a time and cost 20 times more.
    """
    scale = (lengths - 1) / (steps - 1)
    position = np.arange(steps) * scale[:, None]
    left = np.minimum(position.astype(np.intp), (lengths - 2)[:, None])
    fraction = position - left
    left += (np.cumsum(lengths) - lengths)[:, None]
    by_dof = np.ascontiguousarray(flat.T)
    return (np.take(by_dof, left, axis=1) * (1.0 - fraction)
            + np.take(by_dof, left + 1, axis=1) * fraction)


def resample(demo, steps):
    """(T, D) -> (steps, D): linear interpolation from phases linspace(0, 1, T) to the grid."""
    flat, lengths = _stack_demos([demo])
    return np.ascontiguousarray(_resample_stack(flat, lengths, _steps(steps))[:, 0].T)


def fit_weights(demos, basis, steps=100, method='ridge', ridge=1e-10, jerk=DEFAULT_JERK):
    """Least-squares weights of every demo: (weights (M, D*K), residuals (M, steps, D)).

    method 'ridge' solves (Phi^T Phi + ridge I) w = Phi^T y (paper Sec. III-C, ridge=1e-10);
    'jerk' adds jerk * Gamma^T Gamma, Gamma the third phase derivative of the basis on the
    grid, which damps wiggles fitted to noise. Residuals are on the resampled grid.
    """
    if not isinstance(basis, RbfBasis):
        raise ValueError(f'basis must be an RbfBasis (see basis_from_name), got {basis!r}')
    if method not in _FIT_METHODS:
        raise ValueError(f'unknown fit method {method!r}; known: {", ".join(_FIT_METHODS)}')
    steps = _steps(steps)
    ridge = positive_number(ridge, 'ridge', allow_zero=True)
    jerk = positive_number(jerk, 'jerk', allow_zero=True) if method == 'jerk' else 0.0
    flat, lengths = _stack_demos(demos)
    grid = _resample_stack(flat, lengths, steps)
    phi, projection = _projection(basis, steps, method, ridge, jerk)
    dof, demo_count, _ = grid.shape
    solution = (grid.reshape(dof * demo_count, steps) @ projection.T).reshape(
        dof, demo_count, basis.count)
    residuals = (grid - solution @ phi.T).transpose(1, 2, 0)
    return solution.transpose(1, 0, 2).reshape(demo_count, dof * basis.count), residuals


def reconstruction_rmse(demos, basis, steps=100, method='ridge', ridge=1e-10, jerk=DEFAULT_JERK):
    """(D,) rmse over all demos and grid steps of each demo against its own fit.

    A module function rather than a ProMP method: a ProMP does not keep the fit settings
    (steps, method, regularisation) that define "its own fit".
    """
    _, residuals = fit_weights(demos, basis, steps, method, ridge, jerk)
    return np.sqrt(np.mean(residuals ** 2, axis=(0, 1)))


def _default_names(dof):
    return tuple(f'dof{i}' for i in range(dof))


def _observation_cov(cov, dof, label):
    """Validated observation covariance: a float or (D,) variances, or a (D, D) matrix.

    Diagonal covariances stay vectors so the update adds them to a diagonal. Rejects anything
    not finite, symmetric and positive definite: a zero variance claims an exact observation,
    which would make the update singular.
    """
    if isinstance(cov, (int, float)):
        if not (cov > 0.0 and math.isfinite(cov)):
            raise ValueError(f'{label}: variance must be finite and > 0, got {cov}')
        return float(cov)
    cov = np.asarray(cov, dtype=float)
    if cov.ndim == 0:
        return _observation_cov(float(cov), dof, label)
    if cov.ndim == 1:
        if cov.shape != (dof,):
            raise ValueError(f'{label}: variance shape {cov.shape} is not () or ({dof},)')
        variances = cov.tolist()
        if not (all(map(math.isfinite, variances)) and min(variances) > 0.0):
            raise ValueError(f'{label}: variances must be finite and > 0, got {cov}')
        return cov
    if cov.shape != (dof, dof):
        raise ValueError(f'{label}: covariance shape {cov.shape} is not ({dof}, {dof})')
    values = cov.ravel().tolist()
    if not (all(map(math.isfinite, values))
            and _asymmetry(values, dof) <= 1e-9 * max(max(values), -min(values))):
        raise ValueError(f'{label}: covariance is not finite and symmetric')
    if not _is_pd(cov):
        raise ValueError(f'{label}: covariance is not positive definite')
    return cov


@dataclass(frozen=True, eq=False)
class ProMP:
    """A ProMP over D named DoFs; see the module docstring for the model.

    Construction copies the arrays, makes them read-only and checks shapes, finiteness,
    symmetry and positive definiteness, so every ProMP is valid. Equality is identity: array
    fields have no single truth value.
    """

    basis: RbfBasis
    mean_w: np.ndarray
    cov_w: np.ndarray
    noise: np.ndarray
    offset: np.ndarray
    dof_names: tuple

    def __post_init__(self):
        if not isinstance(self.basis, RbfBasis):
            raise ValueError(f'basis must be an RbfBasis, got {type(self.basis).__name__}')
        offset = self._checked('offset', self.offset, None)
        if offset.ndim != 1 or offset.shape[0] < 1:
            raise ValueError(f'offset must have shape (D,) with D >= 1, got {offset.shape}')
        dof = offset.shape[0]
        dim = dof * self.basis.count
        self._checked('mean_w', self.mean_w, (dim,))
        self._checked('cov_w', self.cov_w, (dim, dim), square=True)
        self._checked('noise', self.noise, (dof, dof), square=True)
        names = tuple(self.dof_names)
        if len(names) != dof or not all(isinstance(n, str) for n in names):
            raise ValueError(f'dof_names must be {dof} strings, got {names!r}')
        if len(set(names)) != dof:
            raise ValueError(f'dof_names must be unique, got {names!r}')
        object.__setattr__(self, 'dof_names', names)

    def _checked(self, name, value, shape, square=False):
        try:
            array = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f'{name} is not a numeric array') from None
        if shape is not None and array.shape != shape:
            raise ValueError(f'{name} must have shape {shape}, got {array.shape}')
        if not np.isfinite(array).all():
            raise ValueError(f'{name} contains NaN or inf')
        if square:
            if np.abs(array - array.T).max() > 1e-9 * np.abs(array).max():
                raise ValueError(f'{name} is not symmetric')
            array = 0.5 * (array + array.T)
            if not _is_pd(array):
                raise ValueError(f'{name} is not positive definite')
        object.__setattr__(self, name, read_only(array))
        return array

    @property
    def dof(self):
        return self.offset.shape[0]

    @classmethod
    def fit(cls, demos, basis, dof_names=None, steps=100, method='ridge', ridge=1e-10,
            jerk=DEFAULT_JERK, shrinkage=1e-6, min_noise=1e-8):
        """Learn a ProMP from demos (list of (T, D) arrays); see `fit_weights` for the fit.

        cov_w is the sample covariance of the weights shrunk towards a multiple of I,
        cov += shrinkage * (trace(cov) / dim + 1e-12) * I, so it is never singular (a single
        demo gives a near-zero but positive definite cov_w). noise is the diagonal of the mean
        squared grid residual per DoF, floored at min_noise; being a plain mean, it is biased
        low by about K / steps. offset is zero: the weights carry the level of the data.
        """
        shrinkage = positive_number(shrinkage, 'shrinkage')
        min_noise = positive_number(min_noise, 'min_noise')
        weights, residuals = fit_weights(demos, basis, steps, method, ridge, jerk)
        dof = residuals.shape[2]
        if weights.shape[0] > 1:
            cov = np.atleast_2d(np.cov(weights, rowvar=False))
        else:
            cov = np.zeros((weights.shape[1], weights.shape[1]))
        noise = np.maximum(np.mean(residuals ** 2, axis=(0, 1)), min_noise)
        return cls(basis=basis, mean_w=weights.mean(axis=0), cov_w=_regularised(cov, shrinkage),
                   noise=np.diag(noise), offset=np.zeros(dof),
                   dof_names=_default_names(dof) if dof_names is None else dof_names)

    def marginal(self, phase, include_noise=False):
        """Mean and covariance of y(phase): (D,), (D, D) for a scalar; (N, D), (N, D, D)."""
        phi = self.basis(phase)
        dof, count = self.dof, self.basis.count
        mean = phi @ self.mean_w.reshape(dof, count).T + self.offset
        half = (self.cov_w.reshape(dof * count * dof, count) @ phi.T).reshape(
            dof, count, dof, -1)
        cov = np.einsum('nk,dken->nde', phi, half)
        if include_noise:
            cov = cov + self.noise
        if np.ndim(phase) == 0:
            return mean[0], cov[0]
        return mean, cov

    def mean(self, phase):
        """Mean of y(phase) alone, (D,) or (N, D): the cheap part of `marginal`."""
        return PosteriorMean(self.basis, self.mean_w, self.offset)(phase)

    def mean_trajectory(self, steps=100):
        """(steps, D) mean on linspace(0, 1, steps)."""
        phi = _grid_basis(self.basis, steps)
        return phi @ self.mean_w.reshape(self.dof, self.basis.count).T + self.offset

    def sample(self, rng, count, steps=100):
        """(count, steps, D) trajectories with weights from N(mean_w, cov_w), no noise.

        rng is a numpy Generator (or a seed for np.random.default_rng).
        """
        rng = np.random.default_rng(rng)
        phi = _grid_basis(self.basis, steps)
        dof, basis_count = self.dof, self.basis.count
        draws = rng.standard_normal((operator.index(count), dof * basis_count))
        weights = self.mean_w + draws @ np.linalg.cholesky(self.cov_w).T
        return (weights.reshape(-1, dof, basis_count) @ phi.T).transpose(0, 2, 1) + self.offset

    def condition(self, phase, value, cov):
        """Posterior ProMP given one observation y(phase) = value with covariance cov.

        cov is a scalar variance, (D,) variances or a (D, D) matrix; it must be positive
        definite (zero variance is rejected: an exact observation makes the update
        singular), and OBSERVATION_FLOOR * I is added to it. phase is clipped to [0, 1].
        """
        phase = float(phase)
        if not math.isfinite(phase):
            raise ValueError(f'phase must be finite, got {phase}')
        dof = self.offset.shape[0]
        value = np.asarray(value, dtype=float)
        if value.shape != (dof,) or not _all_finite(value):
            raise ValueError(f'value must be a finite ({dof},) array, got {value!r}')
        noise = _observation_cov(cov, dof, 'observation')
        # _innovation for one observation, inlined: this is the per-frame path.
        phi = self.basis._row(min(max(phase, 0.0), 1.0))
        count = self.basis.count
        dim = dof * count
        products = np.dot(phi, self._by_basis)
        h_cov = products[:dof * dim].reshape(dof, dim)
        if type(noise) is float or noise.ndim == 1:
            # S = H C H^T + R row by row, R's diagonal added by the same BLAS call.
            diagonal = _noise_diagonal(dof, noise) if type(noise) is float \
                else (self._flat_eye.reshape(dof, dof) * (noise + OBSERVATION_FLOOR)).reshape(-1)
            # overwrite_y 0: the cached diagonal is copied (f2py writes into read-only
            # arrays).
            # The (D D, K) rows as their Fortran-ordered transpose (trans 1): no copy.
            flat = blas.dgemv(1.0, h_cov.reshape(dof * dof, count).T, phi, 1.0, diagonal,
                              0, 1, 0, 1, 1, 0)
            innovation = flat.reshape(dof, dof)
        else:
            flat = np.dot(h_cov.reshape(dof * dof, count), phi)   # S row by row, H C H^T
            innovation = flat.reshape(dof, dof)
            innovation += noise
            flat[::dof + 1] += OBSERVATION_FLOOR
        residual = value - products[dof * dim:]
        if not self.basis.normalized:
            residual -= self.offset
        return self._posterior(h_cov, innovation, residual)

    def condition_many(self, observations):
        """Posterior given several (phase, value, cov) observations, all in one update.

        Equivalent to conditioning on them one after the other (they are independent given
        the weights). No observation returns this (immutable) ProMP.
        """
        stacked = self._observations(observations)
        return self if stacked is None else self._kalman(*stacked)

    def conditioned_mean(self, observations):
        """The posterior mean of y(phase) given the observations of `condition_many`, as a
        function of phase (scalar or (N,)): its mean alone, without the covariance update
        that is most of its cost, for a controller that follows the mean."""
        stacked = self._observations(observations)
        if stacked is None:
            return self.mean
        h_cov, innovation, residual = self._innovation(*stacked)
        _, solved, info = lapack.dposv(innovation, residual)
        if info != 0:
            raise np.linalg.LinAlgError('innovation covariance is not positive definite')
        return PosteriorMean(self.basis, self.mean_w + np.dot(solved, h_cov), self.offset)

    def _observations(self, observations):
        """(phi (m, K), values (m D,), noise blocks) of checked observations, None if there
        are none; see `_innovation`."""
        rows, values, blocks = [], [], []
        dof = self.dof
        for index, (phase, value, cov) in enumerate(observations):
            label = f'observation {index}'
            phase = np.asarray(phase, dtype=float)
            if phase.ndim != 0:
                raise ValueError(f'{label}: phase must be a scalar')
            phase = float(phase)
            if not math.isfinite(phase):
                raise ValueError(f'{label}: phase must be finite, got {phase}')
            rows.append(self.basis._row_values(min(max(phase, 0.0), 1.0)))
            value = np.asarray(value, dtype=float)
            if value.shape != (dof,) or not _all_finite(value):
                raise ValueError(f'{label}: value must be a finite ({dof},) array')
            values.append(value)
            blocks.append(_observation_cov(cov, dof, label))
        if not rows:
            return None
        return np.array(rows), np.concatenate(values), blocks

    @functools.cached_property
    def _flat_eye(self):
        """The (D, D) identity, flat: where a diagonal noise goes in S row by row."""
        return read_only(np.eye(self.dof).reshape(-1))

    @functools.cached_property
    def _by_basis(self):
        """(K, D dim + D): cov_w rearranged so that row k holds the rows e K + k of cov_w for
        every DoF e, then the column k of mean_w as (D, K). For observations at basis rows
        phi (m, K), phi @ this holds H C (read as (m D, dim)) and then H mu, in one product.
        With a normalised basis the offset is added to that last block: its rows sum to 1,
        so the product holds H mu + offset and the residual costs one subtraction.
        Computed once per ProMP: a controller conditions the same prior every frame."""
        dof, count = self.dof, self.basis.count
        cov = self.cov_w.reshape(dof, count, dof * count).transpose(1, 0, 2).reshape(count, -1)
        mean = self.mean_w.reshape(dof, count).T
        if self.basis.normalized:
            mean = mean + self.offset
        return read_only(np.concatenate([cov, mean], axis=1))

    def _innovation(self, phi, values, blocks):
        """H C (m D, dim), S = H C H^T + R (m D, m D) and the residual y - offset - H mu
        (m D,) of observations at basis rows phi ((K,) for one, else (m, K)) with values
        (m D,) and noise blocks (a variance, (D,) variances or a (D, D) matrix each).

        OBSERVATION_FLOOR is added to the diagonal of S. Rows are ordered (observation,
        dof); H is never formed: its row (i, e) is phi[i] at the columns of DoF e. np.dot
        rather than @: on arrays this small its call costs ~0.5 us less.
        """
        dof, count = self.dof, self.basis.count
        dim = dof * count
        products = np.dot(phi, self._by_basis)
        if phi.ndim == 1:
            rows = dof
            h_cov = products[:dof * dim].reshape(dof, dim)
            innovation = np.dot(h_cov.reshape(dof * dof, count), phi).reshape(dof, dof)
            residual = values - products[dof * dim:]
        else:
            rows = phi.shape[0] * dof
            h_cov = products[:, :dof * dim].reshape(rows, dim)
            innovation = np.ascontiguousarray(
                np.dot(h_cov.reshape(rows * dof, count), phi.T).reshape(rows, dof, -1)
                .transpose(0, 2, 1)).reshape(rows, rows)
            residual = values - products[:, dof * dim:].reshape(rows)
        if not self.basis.normalized:   # else the offset is in _by_basis' product
            residual -= np.tile(self.offset, residual.shape[0] // dof)
        # The variances (and the floor) go onto the diagonal in one addition; full blocks
        # are added in place through views (`a[s] += b` would also copy the view back).
        variances = []
        for index, block in enumerate(blocks):
            if type(block) is float:
                variances += [block + OBSERVATION_FLOOR] * dof
            elif block.ndim == 1:
                variances += [variance + OBSERVATION_FLOOR for variance in block.tolist()]
            else:
                start = index * dof
                view = innovation[start:start + dof, start:start + dof]
                view += block
                variances += [OBSERVATION_FLOOR] * dof
        # A view (innovation is a fresh C-contiguous array): the addition reaches it.
        diagonal = innovation.reshape(-1)[::rows + 1]
        diagonal += variances
        return h_cov, innovation, residual

    def _kalman(self, phi, values, blocks):
        """Kalman update of the weights for observations at basis rows phi; see `_innovation`.

        Paper Eqs. gain / mu_update: K = C H^T S^-1 with S = H C H^T + R, mu' = mu + K (y -
        offset - H mu), C' = C - K H C. Written with the Cholesky factor S = L L^T and
        Z = L^-1 H C: C' = C - Z^T Z, mu' = mu + Z^T L^-1 r. No gain or inverse is formed,
        the subtracted term is a Gram matrix (positive semi-definite by construction), and
        C' comes out exactly symmetric: dgemm forms entries (i, j) and (j, i) from the same
        products in the same order (tested). Against a 40-digit reference this is as
        accurate as the Joseph form it replaced, and as far from indefinite, on priors with
        condition numbers up to 1e12 and observation variances down to the floor
        (test_posterior_matches_a_high_precision_reference), at about half its cost.
        """
        h_cov, innovation, residual = self._innovation(phi, values, blocks)
        return self._posterior(h_cov, innovation, residual)

    def _posterior(self, h_cov, innovation, residual):
        """The ProMP after the update of `_kalman` from the terms of `_innovation`."""
        # Raw BLAS / LAPACK (positional flags: f2py parses keywords slower): L, then
        # X = Z^T = (H C)^T L^-T by a right-sided triangular solve on the Fortran-ordered
        # (H C)^T (side, lower, trans_a), and L^-1 r.
        factor, info = lapack.dpotrf(innovation, 1)
        if info != 0:
            raise np.linalg.LinAlgError('innovation covariance is not positive definite')
        whitened = blas.dtrsm(1.0, factor, h_cov.T, 1, 1, 1)
        scaled = blas.dtrsv(factor, residual, 1, 0, 1)
        # C - X X^T in one BLAS call (trans_b); cov_w.T is the same symmetric matrix, in
        # the Fortran order that dgemm copies fastest.
        cov = blas.dgemm(-1.0, whitened, whitened, 1.0, self.cov_w.T, 0, 1)
        new = object.__new__(ProMP)
        # Skips __post_init__: the update preserves every invariant it checks, and
        # re-validating would cost more than the update itself on this per-frame path.
        # Only the fields are copied, not what is cached for this ProMP's covariance.
        # mu + X L^-1 r in one BLAS call; mean_w is copied, not overwritten (overwrite_y
        # is 0: f2py would write into it).
        mean = blas.dgemv(1.0, whitened, scaled, 1.0, self.mean_w)
        new.__dict__.update(basis=self.basis, noise=self.noise, offset=self.offset,
                            dof_names=self.dof_names, mean_w=read_only(mean), cov_w=read_only(cov))
        return new

    def affine(self, scale, shift, dof_names=None):
        """The ProMP of y' = scale @ y + shift exactly (scale (D', D), shift (D',)).

        If scale lacks full row rank (e.g. D' > D) the mapped covariances are singular; a
        relative jitter of 1e-10 keeps them positive definite. dof_names default to the
        current names when D' == D, else to 'dof0', 'dof1', ...
        """
        scale = np.asarray(scale, dtype=float)
        shift = np.asarray(shift, dtype=float)
        if scale.ndim != 2 or scale.shape[1] != self.dof or scale.shape[0] < 1:
            raise ValueError(f'scale must have shape (new_dof, {self.dof}), got {scale.shape}')
        new_dof, count = scale.shape[0], self.basis.count
        if shift.shape != (new_dof,):
            raise ValueError(f'shift must have shape ({new_dof},), got {shift.shape}')
        cov = np.einsum('ad,dkel,be->akbl', scale,
                        self.cov_w.reshape(self.dof, count, self.dof, count), scale)
        cov = cov.reshape(new_dof * count, new_dof * count)
        noise = scale @ self.noise @ scale.T
        if np.linalg.matrix_rank(scale) < new_dof:
            cov, noise = _regularised(cov, _AFFINE_JITTER), _regularised(noise, _AFFINE_JITTER)
        if dof_names is None:
            dof_names = self.dof_names if new_dof == self.dof else _default_names(new_dof)
        return replace(self, mean_w=(scale @ self.mean_w.reshape(self.dof, count)).reshape(-1),
                       cov_w=0.5 * (cov + cov.T), noise=0.5 * (noise + noise.T),
                       offset=scale @ self.offset + shift, dof_names=dof_names)

    def save(self, path):
        """Write a versioned npz (plain arrays only, loadable without pickle) to exactly path."""
        with open(path, 'wb') as stream:
            np.savez(stream, format=np.str_(FILE_FORMAT), version=np.int64(FILE_VERSION),
                     basis_count=np.int64(self.basis.count),
                     basis_width=np.float64(self.basis.width),
                     basis_normalized=np.bool_(self.basis.normalized),
                     mean_w=self.mean_w, cov_w=self.cov_w, noise=self.noise,
                     offset=self.offset, dof_names=np.array(self.dof_names, dtype=str))

    @classmethod
    def load(cls, path):
        """Read a file written by `save`; ValueError naming the file (and field) if invalid.

        Every field's shape is checked from its header, against `basis_count` and the
        DoFs of `offset`, before any array is read or the basis is built: a file declaring
        1e10 bases (or a 1e5 x 1e5 covariance) is refused at once, not after gigabytes.
        A missing or unreadable path raises the usual OSError.
        """
        try:
            archive = np.load(path, allow_pickle=False)
        except (ValueError, EOFError, zipfile.BadZipFile) as error:
            raise ValueError(f'{path}: not an npz file ({error})') from None
        if not isinstance(archive, np.lib.npyio.NpzFile):
            raise ValueError(f'{path}: not an npz file (a single array)')
        with archive:
            shapes = {name: _field_shape(archive, path, name, kinds, ndim)
                      for name, (kinds, ndim) in _FILE_FIELDS.items()}
            scalars = {name: _read_field(archive, path, name)
                       for name, shape in shapes.items() if shape == ()}
            if str(scalars['format']) != FILE_FORMAT:
                raise ValueError(f'{path}: field format is {scalars["format"]!r}, '
                                 f'not {FILE_FORMAT!r}')
            if int(scalars['version']) != FILE_VERSION:
                raise ValueError(f'{path}: field version is {scalars["version"]}, '
                                 f'only {FILE_VERSION} is supported')
            _check_shapes(path, shapes, int(scalars['basis_count']))
            fields = {name: _read_field(archive, path, name)
                      for name, shape in shapes.items() if shape != ()}
        try:
            basis = RbfBasis(int(scalars['basis_count']), float(scalars['basis_width']),
                             bool(scalars['basis_normalized']))
            return cls(basis=basis, mean_w=fields['mean_w'], cov_w=fields['cov_w'],
                       noise=fields['noise'], offset=fields['offset'],
                       dof_names=tuple(str(name) for name in fields['dof_names']))
        except ValueError as error:
            raise ValueError(f'{path}: {error}') from None


# name -> (allowed dtype kinds, ndim) of each field of the npz file format.
_FILE_FIELDS = {
    'format': ('U', 0), 'version': ('iu', 0), 'basis_count': ('iu', 0),
    'basis_width': ('f', 0), 'basis_normalized': ('b', 0), 'mean_w': ('f', 1),
    'cov_w': ('f', 2), 'noise': ('f', 2), 'offset': ('f', 1), 'dof_names': ('U', 1),
}
#: The most a field of a ProMP file may hold (bytes): a 2048 x 2048 cov_w, far above
#: any fit (4 DoFs x 12 bases: 48 weights); a hostile header allocates no more.
MAX_FIELD_BYTES = 8 * 2048 ** 2
_HEADER_READERS = {(1, 0): np.lib.format.read_array_header_1_0,
                   (2, 0): np.lib.format.read_array_header_2_0}


def _field_shape(archive, path, name, kinds, ndim):
    """A field's shape from its npy header alone, checked against its kind and size."""
    if name not in archive.files:
        raise ValueError(f'{path}: missing field {name!r}')
    try:
        with archive.zip.open(f'{name}.npy') as stream:
            version = np.lib.format.read_magic(stream)
            if version not in _HEADER_READERS:
                raise ValueError(f'npy format version {version} is not supported')
            shape, _, dtype = _HEADER_READERS[version](stream)
    except (ValueError, OSError, KeyError, zipfile.BadZipFile) as error:
        raise ValueError(f'{path}: unreadable field {name!r} ({error})') from None
    if dtype.kind not in kinds or len(shape) != ndim:
        raise ValueError(f'{path}: field {name!r} has dtype {dtype} and {len(shape)} '
                         f'dimensions, expected kind {kinds!r} and {ndim}')
    size = math.prod(shape) * dtype.itemsize
    if size > MAX_FIELD_BYTES:
        raise ValueError(f'{path}: field {name!r} declares shape {shape} of {dtype} '
                         f'({size} bytes), more than a ProMP file holds ({MAX_FIELD_BYTES})')
    return shape


def _check_shapes(path, shapes, count):
    """The arrays' shapes (from their headers) against basis_count and the DoFs."""
    if count < 1:
        raise ValueError(f"{path}: field 'basis_count' must be >= 1, got {count}")
    dof = shapes['offset'][0]
    if dof < 1:
        raise ValueError(f"{path}: field 'offset' must hold at least one DoF")
    dim = dof * count
    expected = {'mean_w': (dim,), 'cov_w': (dim, dim), 'noise': (dof, dof),
                'dof_names': (dof,)}
    for name, shape in expected.items():
        if shapes[name] != shape:
            raise ValueError(f'{path}: field {name!r} must have shape {shape} for '
                             f"'basis_count' {count} and {dof} DoFs ('offset'), got "
                             f'{shapes[name]}')


def _read_field(archive, path, name):
    try:
        array = archive[name]
    except (ValueError, OSError, zipfile.BadZipFile) as error:
        raise ValueError(f'{path}: unreadable field {name!r} ({error})') from None
    return array[()] if array.ndim == 0 else array
