"""The ProMP's basis functions (core/promp.py): normalised Gaussian RBFs on the phase, and
the named presets `handshake train --basis` offers. Apart from the ProMP so that the
command line lists the presets without loading scipy."""
from dataclasses import dataclass
import math
import operator

import numpy as np


def read_only(array):
    array.setflags(write=False)   # a third of the cost of `array.flags.writeable = False`
    return array


def _phases(phase):
    """Phase as a finite 1-D float array clipped to [0, 1]."""
    z = np.asarray(phase, dtype=float)
    if z.ndim > 1:
        raise ValueError(f'phase must be a scalar or 1-D, got shape {z.shape}')
    z = z.reshape(-1)
    if not np.isfinite(z).all():
        raise ValueError('phase must be finite')
    return np.minimum(np.maximum(z, 0.0), 1.0)


def positive_number(value, name, allow_zero=False):
    value = float(value)
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = '>= 0' if allow_zero else '> 0'
        raise ValueError(f'{name} must be finite and {bound}, got {value}')
    return value


@dataclass(frozen=True)
class RbfBasis:
    """Gaussian RBFs exp(-(z - c)^2 / (2 width)) with centres equally spaced on [0, 1].

    `width` is a variance in phase units (the paper's "scale"). Normalising by the sum over
    the bases makes the rows a partition of unity, so constants are represented exactly even
    with the paper's narrow, barely overlapping kernels.
    """

    count: int
    width: float
    normalized: bool = True

    def __post_init__(self):
        try:
            count = operator.index(self.count)
        except TypeError:
            raise ValueError(f'basis count must be an integer, got {self.count!r}') from None
        if count < 1:
            raise ValueError(f'basis count must be >= 1, got {count}')
        # Canonical types keep equality and hashing (used as a cache key) consistent.
        object.__setattr__(self, 'count', count)
        object.__setattr__(self, 'width', positive_number(self.width, 'basis width'))
        object.__setattr__(self, 'normalized', bool(self.normalized))
        centres = np.linspace(0.0, 1.0, count) if count > 1 else np.array([0.5])
        object.__setattr__(self, '_centres', read_only(centres))
        object.__setattr__(self, '_centre_list', tuple(centres.tolist()))
        # Phases and centres lie in [0, 1], so no exponent is below -0.5 / width: above
        # -700 no Gaussian underflows and the rows need no shift by the nearest centre.
        object.__setattr__(self, '_unshifted', -0.5 / self.width > -700.0)
        # Around the nearest centre c_n (z = c_n + d, |d| <= h / 2 for spacing h), the
        # Gaussian of centre k is exp(-d^2 / 2w) r^(k - n) exp(-((k - n) h)^2 / 2w) with
        # r = exp(d h / w). The first factor cancels in the normalisation, so a row costs
        # two exps (r, r^-n) and K products, and r's exponent stays small (well
        # conditioned: the row is as accurate as K exps). Nothing under- or overflows
        # while exp(-1 / 2w) does not (`_unshifted`). Per n: exp(-((k - n) h)^2 / 2w), k < K.
        ladder = None
        if self.normalized and count > 1 and self._unshifted:
            spacing = 1.0 / (count - 1)
            factors = [math.exp(-0.5 / self.width * (k * spacing) ** 2) for k in range(count)]
            ladder = (tuple(tuple(factors[abs(k - n)] for k in range(count))
                            for n in range(count)), spacing / self.width)
        object.__setattr__(self, '_ladder', ladder)
        # The ends of the phase, computed once: every frame conditions the goal at phase 1,
        # and phases saturate there.
        object.__setattr__(self, '_end_rows', {})
        object.__setattr__(self, '_end_rows', {end: tuple(self._row_values(end))
                                               for end in (0.0, 1.0)})

    def __call__(self, phase):
        """(N, K) basis values; phase (scalar or (N,)) is clipped to [0, 1]."""
        return self._rows(_phases(phase))

    def third_derivative(self, phase):
        """(N, K) analytic d^3 phi / dz^3 at the clipped phase.

        For a Gaussian g with u = (z - c) / width: g' = -u g, g'' = (u^2 - 1/width) g,
        g''' = (3/width - u^2) u g. The normalised phi = g / s (s = sum of g) follows from
        Leibniz' rule on g = phi s, solved order by order.
        """
        z = _phases(phase)
        inv_width = 1.0 / self.width
        u = (z[:, None] - self._centres) * inv_width
        g0 = self._gaussians(z)
        g3 = (3.0 * inv_width - u * u) * u * g0
        if not self.normalized:
            return g3
        g1 = -u * g0
        g2 = (u * u - inv_width) * g0
        s0, s1, s2, s3 = (g.sum(axis=1, keepdims=True) for g in (g0, g1, g2, g3))
        p0 = g0 / s0
        p1 = (g1 - p0 * s1) / s0
        p2 = (g2 - 2.0 * p1 * s1 - p0 * s2) / s0
        return (g3 - 3.0 * p2 * s1 - 3.0 * p1 * s2 - p0 * s3) / s0

    def _row(self, z):
        """(K,) basis at one clipped phase (a float)."""
        return np.array(self._row_values(z))

    def _row_values(self, z):
        """The K basis values at one clipped phase (a float) as a sequence: plain math beats
        numpy's call overhead at this size."""
        row = self._end_rows.get(z)
        if row is not None:
            return row
        coef = -0.5 / self.width
        if not self.normalized:
            return [math.exp(coef * (z - c) ** 2) for c in self._centre_list]
        if self._ladder is not None:
            factors, step = self._ladder
            nearest = int(z * (self.count - 1) + 0.5)
            exponent = (z - self._centre_list[nearest]) * step
            ratio, power, values = math.exp(exponent), math.exp(-nearest * exponent), []
            for factor in factors[nearest]:
                values.append(factor * power)
                power *= ratio
            total = sum(values)
            return [value / total for value in values]
        if self._unshifted:
            exp = math.exp
            values = [exp(coef * ((z - c) * (z - c))) for c in self._centre_list]
            total = sum(values)
            return [value / total for value in values]
        squares = [(z - c) * (z - c) for c in self._centre_list]
        nearest = min(squares)
        values = [math.exp(coef * (square - nearest)) for square in squares]
        total = sum(values)
        return [value / total for value in values]

    def _rows(self, z):
        gauss = self._gaussians(z)
        if self.normalized:
            gauss /= gauss.sum(axis=1, keepdims=True)
        return gauss

    def _gaussians(self, z):
        exponent = (z[:, None] - self._centres) ** 2 * (-0.5 / self.width)
        if self.normalized:
            # A common factor per row cancels in the normalisation; removing it keeps phases
            # far from every centre from underflowing to 0 / 0.
            exponent -= exponent.max(axis=1, keepdims=True)
        return np.exp(exponent)


# 'paper' is the paper's setting (Sec. IV-A: 3 RBFs, scale 0.01). The others use
# width = (spacing / 1.5)^2 rounded to one significant digit, spacing = 1 / (K - 1):
# neighbouring Gaussians cross at ~0.75 of their peak, so the normalised basis is smooth.
BASIS_PRESETS = {
    'paper': RbfBasis(3, 0.01),
    'k5': RbfBasis(5, 0.03),
    'k8': RbfBasis(8, 0.009),
    'k12': RbfBasis(12, 0.004),
}


def basis_from_name(name):
    """Preset basis by name (see BASIS_PRESETS)."""
    try:
        return BASIS_PRESETS[name]
    except (KeyError, TypeError):
        known = ', '.join(sorted(BASIS_PRESETS))
        raise ValueError(f'unknown basis {name!r}; known: {known}') from None
