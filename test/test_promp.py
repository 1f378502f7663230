import io
import re
import tracemalloc
import zipfile

from hypothesis import given, settings, strategies as st
import mpmath
import numpy as np
import pytest

from handshake_ros.benchmarks.promp import benchmark_promp, synthetic_demos
from handshake_ros.core.promp import (fit_weights, OBSERVATION_FLOOR, ProMP,
                                      reconstruction_rmse, resample)
from handshake_ros.core.rbf_basis import basis_from_name, BASIS_PRESETS, RbfBasis

K8 = BASIS_PRESETS['k8']


@pytest.fixture(scope='module')
def promp():
    demos = synthetic_demos(np.random.default_rng(0), count=60)
    return ProMP.fit(demos, K8, dof_names=('yaw', 'pitch', 'roll', 'elbow'))


def kron_h(basis, phase, dof):
    """The paper's block-diagonal Psi(t)^T, built literally."""
    return np.kron(np.eye(dof), basis(phase))


def random_spd(rng, dim, scale=1.0):
    a = rng.normal(size=(dim, dim))
    return scale * (a @ a.T / dim + 0.1 * np.eye(dim))


def assert_spd(matrix):
    assert np.array_equal(matrix, matrix.T)
    np.linalg.cholesky(matrix)
    assert np.linalg.eigvalsh(matrix).min() > 0.0


# --- basis -------------------------------------------------------------------------------

@pytest.mark.parametrize('basis', list(BASIS_PRESETS.values()) + [RbfBasis(1, 1e-4)])
def test_normalised_rows_sum_to_one_and_phase_is_clipped(basis):
    phase = np.linspace(-0.5, 1.5, 41)
    rows = basis(phase)
    assert rows.shape == (41, basis.count)
    np.testing.assert_allclose(rows.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(basis(-3.0), basis(0.0))
    np.testing.assert_array_equal(basis(7.0), basis([1.0]))


def test_unnormalised_basis_is_the_gaussian_formula():
    basis = RbfBasis(4, 0.02, normalized=False)
    phase = np.array([0.0, 0.3, 1.0])
    centres = np.array([0.0, 1 / 3, 2 / 3, 1.0])
    expected = np.exp(-(phase[:, None] - centres) ** 2 / (2 * 0.02))
    np.testing.assert_allclose(basis(phase), expected, rtol=1e-14)
    np.testing.assert_allclose(RbfBasis(1, 0.1, normalized=False)(0.5), [[1.0]])


@pytest.mark.parametrize('basis', [RbfBasis(3, 0.01), RbfBasis(5, 0.03, normalized=False),
                                   RbfBasis(12, 0.004), RbfBasis(1, 0.05, normalized=False)])
def test_third_derivative_matches_finite_differences(basis):
    phase, h = np.linspace(0.05, 0.95, 37), 1e-3
    numeric = (basis(phase + 2 * h) - 2 * basis(phase + h) + 2 * basis(phase - h)
               - basis(phase - 2 * h)) / (2 * h ** 3)
    analytic = basis.third_derivative(phase)
    assert analytic.shape == (37, basis.count)
    assert np.abs(analytic - numeric).max() < 2e-3 * np.abs(analytic).max()


def test_presets_and_names():
    assert BASIS_PRESETS['paper'] == RbfBasis(3, 0.01, normalized=True)
    assert {'paper', 'k5', 'k8', 'k12'} <= set(BASIS_PRESETS)
    assert basis_from_name('k12') is BASIS_PRESETS['k12']
    with pytest.raises(ValueError, match='paper'):
        basis_from_name('k7')


@pytest.mark.parametrize('count, width', [(0, 0.01), (2.5, 0.01), (3, 0.0), (3, -1.0),
                                          (3, float('nan')), (3, float('inf'))])
def test_invalid_basis(count, width):
    with pytest.raises(ValueError):
        RbfBasis(count, width)


def test_basis_rejects_bad_phase():
    with pytest.raises(ValueError):
        K8([0.2, float('nan')])
    with pytest.raises(ValueError):
        K8(np.zeros((2, 2)))


# --- resampling and weight fitting --------------------------------------------------------

def test_resample():
    rng = np.random.default_rng(1)
    demo = rng.normal(size=(17, 3))
    np.testing.assert_allclose(resample(demo, 17), demo, atol=1e-15)
    line = np.linspace(0.0, 1.0, 9)[:, None] * [2.0, -1.0]
    np.testing.assert_allclose(resample(line, 50), np.linspace(0.0, 1.0, 50)[:, None]
                               * [2.0, -1.0], atol=1e-14)
    out = resample(demo, 40)
    np.testing.assert_array_equal(out[[0, -1]], demo[[0, -1]])
    expected = np.stack([np.interp(np.linspace(0, 1, 40), np.linspace(0, 1, 17), demo[:, d])
                         for d in range(3)], axis=1)
    np.testing.assert_allclose(out, expected, atol=1e-14)
    for bad_demo, steps in ((demo[:1], 10), (demo, 1), (demo[:, 0], 10)):
        with pytest.raises(ValueError):
            resample(bad_demo, steps)


def test_fit_weights_shares_one_grid_across_lengths():
    rng = np.random.default_rng(2)
    demos = [rng.normal(size=(length, 2)) for length in (2, 5, 31, 100, 160)]
    weights, residuals = fit_weights(demos, K8, steps=60)
    assert weights.shape == (5, 2 * 8) and residuals.shape == (5, 60, 2)
    phi = K8(np.linspace(0.0, 1.0, 60))
    for demo, w, r in zip(demos, weights, residuals):
        # Weight layout [dof0 (K), dof1 (K)], residual = resampled demo - fit.
        fitted = phi @ w.reshape(2, 8).T
        np.testing.assert_allclose(fitted + r, resample(demo, 60), atol=1e-12)
        ridge = np.linalg.solve(phi.T @ phi + 1e-10 * np.eye(8), phi.T @ resample(demo, 60))
        np.testing.assert_allclose(w.reshape(2, 8).T, ridge, atol=1e-8)


def test_fit_recovers_a_known_linear_gaussian_model():
    rng = np.random.default_rng(3)
    basis, dof, steps, count = BASIS_PRESETS['k5'], 3, 100, 400
    dim = dof * basis.count
    true_mean = rng.normal(size=dim)
    true_cov = random_spd(rng, dim, scale=0.05)
    weights = rng.multivariate_normal(true_mean, true_cov, size=count)
    noise_std = np.array([1e-3, 2e-3, 3e-3])
    phi = basis(np.linspace(0.0, 1.0, steps))
    demos = [phi @ w.reshape(dof, basis.count).T + noise_std * rng.normal(size=(steps, dof))
             for w in weights]
    model = ProMP.fit(demos, basis, steps=steps)
    # The fit must reproduce the moments of the weights that generated the data...
    np.testing.assert_allclose(model.mean_w, weights.mean(axis=0), atol=3e-4)
    np.testing.assert_allclose(model.cov_w, np.cov(weights, rowvar=False), atol=3e-4)
    # ...and therefore the true model, up to sampling error.
    assert np.all(np.abs(model.mean_w - true_mean) < 5 * np.sqrt(np.diag(true_cov) / count))
    assert np.linalg.norm(model.cov_w - true_cov) < 0.25 * np.linalg.norm(true_cov)
    # Mean squared residual of a K-parameter least-squares fit: sigma^2 (1 - K / steps).
    expected_noise = noise_std ** 2 * (1 - basis.count / steps)
    np.testing.assert_allclose(np.diag(model.noise), expected_noise, rtol=0.05)
    assert np.count_nonzero(model.noise - np.diag(np.diag(model.noise))) == 0


def smooth_demos(rng, count):
    return [d - d.mean(axis=0) for d in synthetic_demos(rng, count=count, frames=(60, 80))]


def test_jerk_regularisation_smooths_noise_and_keeps_clean_data():
    rng = np.random.default_rng(4)
    basis = BASIS_PRESETS['k12']
    clean = smooth_demos(rng, 6)
    noisy = [d + rng.normal(scale=0.03, size=d.shape) for d in clean]
    for method in ('ridge', 'jerk'):
        assert reconstruction_rmse(clean, basis, method=method, jerk=1e-8).max() < 2e-3

    def roughness(method):
        mean = ProMP.fit(noisy, basis, method=method, jerk=1e-8).mean_trajectory(200)
        return np.abs(np.diff(mean, n=3, axis=0)).mean()

    assert roughness('jerk') < 0.6 * roughness('ridge')


def test_reconstruction_rmse_is_per_dof():
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 1.0, 50)[:, None]
    smooth = np.cos(np.pi * t)  # at rest at both ends, like a reach
    demos = [np.hstack([smooth, rng.normal(scale=0.1, size=t.shape)]) for _ in range(4)]
    rmse = reconstruction_rmse(demos, K8)
    assert rmse.shape == (2,)
    assert rmse[0] < 3e-3 < 0.05 < rmse[1] < 0.1


def test_single_demo_gives_a_valid_promp():
    demo = synthetic_demos(np.random.default_rng(6), count=1)[0]
    model = ProMP.fit([demo], K8)
    assert model.dof_names == ('dof0', 'dof1', 'dof2', 'dof3')
    np.linalg.cholesky(model.cov_w)
    np.testing.assert_allclose(model.mean_trajectory(100), resample(demo, 100), atol=0.01)


@pytest.mark.parametrize('demos, kwargs, message', [
    ([], {}, 'no demos'),
    ([np.zeros((5, 2)), np.zeros(5)], {}, 'demo 1'),
    ([np.zeros((5, 2)), np.zeros((1, 2))], {}, 'demo 1: needs >= 2 frames'),
    ([np.zeros((5, 2)), np.zeros((5, 2)), np.zeros((5, 3))], {}, 'demo 2: has 3 dofs'),
    ([np.zeros((5, 2)), np.array([[0.0, 1.0], [np.nan, 0.0]])], {}, 'demo 1: contains NaN'),
    ([np.zeros((5, 2)), np.full((3, 2), np.inf)], {}, 'demo 1: contains NaN or inf'),
    ([np.zeros((5, 0))], {}, 'demo 0: has no dofs'),
    ([[['a', 'b'], ['c', 'd']]], {}, 'demo 0: not a numeric array'),
    ([np.zeros((5, 2))], {'method': 'lasso'}, 'unknown fit method'),
    ([np.zeros((5, 2))], {'dof_names': ('a',)}, 'dof_names'),
    ([np.zeros((5, 2))], {'dof_names': ('a', 'a')}, 'unique'),
    ([np.zeros((5, 2))], {'shrinkage': 0.0}, 'shrinkage'),
    ([np.zeros((5, 2))], {'min_noise': -1.0}, 'min_noise'),
    ([np.zeros((5, 2))], {'steps': 1}, 'steps'),
    ([np.zeros((5, 2))], {'ridge': float('nan')}, 'ridge'),
    ([np.zeros((5, 2))], {'basis': 'k8'}, 'basis must be an RbfBasis'),
])
def test_fit_validation(demos, kwargs, message):
    kwargs = {'basis': K8, **kwargs}
    with pytest.raises(ValueError, match=re.escape(message)):
        ProMP.fit(demos, **kwargs)


def test_singular_normal_equations_are_reported():
    with pytest.raises(ValueError, match='singular'):
        fit_weights([np.zeros((5, 1))], RbfBasis(12, 0.004), steps=4, ridge=0.0)


# --- marginals and sampling ---------------------------------------------------------------

def test_marginal_matches_the_kron_formula(promp):
    phases = np.array([0.0, 0.13, 0.5, 0.97, 1.0])
    mean, cov = promp.marginal(phases)
    noisy_mean, noisy_cov = promp.marginal(phases, include_noise=True)
    assert mean.shape == (5, 4) and cov.shape == (5, 4, 4)
    for index, phase in enumerate(phases):
        h = kron_h(K8, phase, 4)
        np.testing.assert_allclose(mean[index], h @ promp.mean_w, atol=1e-12)
        np.testing.assert_allclose(cov[index], h @ promp.cov_w @ h.T, atol=1e-12)
        np.testing.assert_allclose(noisy_cov[index], cov[index] + promp.noise, atol=1e-12)
        scalar_mean, scalar_cov = promp.marginal(phase)
        assert scalar_mean.shape == (4,) and scalar_cov.shape == (4, 4)
        np.testing.assert_allclose(scalar_cov, cov[index], atol=1e-12)
    np.testing.assert_array_equal(noisy_mean, mean)


def test_mean_trajectory_matches_marginal_and_is_not_shared(promp):
    first = promp.mean_trajectory(100)
    np.testing.assert_allclose(first, promp.marginal(np.linspace(0, 1, 100))[0], atol=1e-12)
    first += 1.0
    np.testing.assert_allclose(promp.mean_trajectory(100) + 1.0, first, atol=0)
    assert promp.mean_trajectory(7).shape == (7, 4)
    with pytest.raises(ValueError):
        promp.mean_trajectory(1)


def test_samples_follow_the_marginals(promp):
    samples = promp.sample(np.random.default_rng(7), 4000, steps=11)
    assert samples.shape == (4000, 11, 4)
    mean, cov = promp.marginal(np.linspace(0.0, 1.0, 11))
    std = np.sqrt(np.einsum('ndd->nd', cov))
    assert np.all(np.abs(samples.mean(axis=0) - mean) < 5 * std / np.sqrt(4000))
    empirical = np.einsum('snd,sne->nde', samples - mean, samples - mean) / 4000
    assert np.all(np.abs(empirical - cov) < 0.15 * std[:, :, None] * std[:, None, :])
    np.testing.assert_array_equal(promp.sample(3, 2), promp.sample(3, 2))


# --- conditioning ------------------------------------------------------------------------

@pytest.mark.parametrize('offset', [np.zeros(4), np.array([0.5, -1.0, 2.0, 0.1])])
def test_condition_matches_the_paper_equations(promp, offset):
    promp = promp.affine(np.eye(4), offset)
    rng = np.random.default_rng(8)
    phase, value, noise = 0.62, rng.normal(size=4), random_spd(rng, 4, 1e-3)
    h = kron_h(K8, phase, 4)
    gain = promp.cov_w @ h.T @ np.linalg.inv(noise + OBSERVATION_FLOOR * np.eye(4)
                                             + h @ promp.cov_w @ h.T)
    expected_mean = promp.mean_w + gain @ (value - offset - h @ promp.mean_w)
    expected_cov = promp.cov_w - gain @ h @ promp.cov_w
    posterior = promp.condition(phase, value, noise)
    np.testing.assert_allclose(posterior.mean_w, expected_mean, atol=1e-9)
    np.testing.assert_allclose(posterior.cov_w, expected_cov, atol=1e-9)
    assert posterior.basis == promp.basis and posterior.dof_names == promp.dof_names
    np.testing.assert_array_equal(posterior.noise, promp.noise)


def test_condition_hits_a_via_point(promp):
    phase = 0.7
    prior_mean, prior_cov = promp.marginal(phase)
    value = prior_mean + 2.0 * np.sqrt(np.diag(prior_cov)) * np.array([1, -1, 1, -1])
    variance = 1e-4
    mean, cov = promp.condition(phase, value, variance).marginal(phase)
    assert np.all(np.abs(mean - value) < 3 * np.sqrt(variance))
    assert np.linalg.eigvalsh(variance * np.eye(4) - cov).min() > -1e-12
    # The update is not a no-op far from the via-point either: the end moves with it.
    assert not np.allclose(promp.condition(phase, value, variance).marginal(1.0)[0],
                           promp.marginal(1.0)[0])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 2)), min_size=1, max_size=5),
       st.integers(0, 2 ** 32 - 1))
def test_sequential_conditioning_equals_conditioning_at_once(promp, observations, seed):
    model = promp
    rng = np.random.default_rng(seed)
    stacked = []
    for phase, kind in observations:
        cov = [rng.uniform(1e-3, 1e-1), rng.uniform(1e-3, 1e-1, 4),
               random_spd(rng, 4, 1e-2)][kind]
        stacked.append((phase, model.marginal(phase)[0] + rng.normal(scale=0.1, size=4), cov))
    sequential = model
    for observation in stacked:
        sequential = sequential.condition(*observation)
    at_once = model.condition_many(stacked)
    np.testing.assert_allclose(at_once.mean_w, sequential.mean_w, atol=1e-8)
    np.testing.assert_allclose(at_once.cov_w, sequential.cov_w, atol=1e-8)


def test_condition_far_from_every_centre():
    # exp(-0.25 / (2 * 1e-4)) underflows to 0: only the normalised ratio is representable.
    narrow = ProMP(RbfBasis(2, 1e-4), np.zeros(2), np.eye(2), np.eye(1), np.zeros(1), ('a',))
    posterior = narrow.condition(0.5, [1.0], 1.0)
    np.testing.assert_allclose(posterior.mean_w, [1 / 3, 1 / 3], rtol=1e-6)
    np.testing.assert_allclose(narrow.condition_many([(0.5, [1.0], 1.0)]).cov_w,
                               posterior.cov_w, atol=1e-15)


def test_condition_many_edge_cases(promp):
    value = np.array([0.1, 0.2, 0.3, 0.4])
    single = promp.condition_many([(0.3, value, 1e-3)])
    direct = promp.condition(0.3, value, 1e-3)
    np.testing.assert_allclose(single.mean_w, direct.mean_w, atol=1e-12)
    np.testing.assert_allclose(single.cov_w, direct.cov_w, atol=1e-12)
    assert promp.condition_many([]) is promp
    mixed = promp.condition_many(iter([(0.2, value, 1e-3), (0.8, value, np.eye(4) * 1e-3)]))
    diagonal = promp.condition_many([(0.2, value, 1e-3), (0.8, value, np.full(4, 1e-3))])
    np.testing.assert_allclose(mixed.cov_w, diagonal.cov_w, atol=1e-12)


def test_nothing_is_modified_and_nothing_accumulates(promp):
    prior = {name: getattr(promp, name).copy() for name in ('mean_w', 'cov_w', 'noise', 'offset')}
    value, cov = np.array([0.5, -0.5, 0.2, 1.0]), np.diag([1e-3, 2e-3, 3e-3, 4e-3])
    value_copy, cov_copy = value.copy(), cov.copy()
    first = promp.condition(0.4, value, cov)
    second = promp.condition(0.4, value, cov)
    promp.condition_many([(0.4, value, cov), (1.0, value, cov)])
    promp.affine(cov, value)
    np.testing.assert_array_equal(value, value_copy)
    np.testing.assert_array_equal(cov, cov_copy)
    for name, array in prior.items():
        np.testing.assert_array_equal(getattr(promp, name), array)
        with pytest.raises(ValueError):
            getattr(first, name)[0] = 1.0
    np.testing.assert_array_equal(first.mean_w, second.mean_w)
    np.testing.assert_array_equal(first.cov_w, second.cov_w)
    demos = synthetic_demos(np.random.default_rng(9), count=3)
    demos_copy = [d.copy() for d in demos]
    model = ProMP.fit(demos, K8)
    for demo, original in zip(demos, demos_copy):
        np.testing.assert_array_equal(demo, original)
    mean = np.zeros(8)
    other = ProMP(K8, mean, np.eye(8), np.eye(1), np.zeros(1), ('a',))
    mean[0] = 5.0
    assert other.mean_w[0] == 0.0 and model.mean_w.flags.writeable is False


def test_covariance_stays_positive_definite_under_many_tiny_observations(promp):
    rng = np.random.default_rng(10)
    model = promp
    for step in range(200):
        phase = 0.5 + 1e-9 * (step % 3) if step % 2 else rng.uniform(0.0, 1.0)
        value = promp.marginal(phase)[0] + rng.normal(scale=1e-3, size=4)
        cov = 1e-15 if step % 4 else random_spd(rng, 4, 1e-14)
        model = model.condition(phase, value, cov)
        if step % 50 == 49:
            assert_spd(model.cov_w)
    assert_spd(model.cov_w)
    assert np.all(np.isfinite(model.mean_w))
    assert np.all(np.diag(model.marginal(0.5)[1]) < 2 * OBSERVATION_FLOOR)
    duplicates = [(0.3 + 1e-12 * i, np.full(4, 0.1 * (i % 2)), 1e-15) for i in range(50)]
    assert_spd(promp.condition_many(duplicates).cov_w)


@pytest.mark.parametrize('phase, value, cov, message', [
    (0.5, [0.0, 0.0, np.nan, 0.0], 1e-3, 'value'),
    (0.5, [0.0, 0.0, 0.0], 1e-3, 'value'),
    (np.nan, [0.0] * 4, 1e-3, 'phase'),
    (0.5, [0.0] * 4, 0.0, 'variance'),
    (0.5, [0.0] * 4, -1e-3, 'variance'),
    (0.5, [0.0] * 4, np.inf, 'variance'),
    (0.5, [0.0] * 4, [1e-3, 1e-3, 0.0, 1e-3], 'variances'),
    (0.5, [0.0] * 4, [1e-3, 1e-3, np.nan, 1e-3], 'variances'),
    (0.5, [0.0] * 4, [1e-3, 1e-3], 'shape'),
    (0.5, [0.0] * 4, np.eye(3), 'shape'),
    (0.5, [0.0] * 4, np.triu(np.ones((4, 4))), 'symmetric'),
    (0.5, [0.0] * 4, np.where(np.eye(4) > 0, np.nan, 0.0), 'finite'),
    (0.5, [0.0] * 4, -np.eye(4), 'positive definite'),
    (0.5, [0.0] * 4, np.ones((4, 4)), 'positive definite'),
])
def test_condition_rejects_bad_observations(promp, phase, value, cov, message):
    with pytest.raises(ValueError, match=message):
        promp.condition(phase, value, cov)
    with pytest.raises(ValueError, match=message):
        promp.condition_many([(0.1, np.zeros(4), 1e-3), (phase, value, cov)])


def test_condition_many_names_the_bad_observation(promp):
    with pytest.raises(ValueError, match='observation 1'):
        promp.condition_many([(0.1, np.zeros(4), 1e-3), (0.2, np.zeros(4), 0.0)])
    with pytest.raises(ValueError, match='observation 0: phase'):
        promp.condition_many([([0.1, 0.2], np.zeros(4), 1e-3)])


# --- affine maps ------------------------------------------------------------------------

@pytest.mark.parametrize('new_dof', [2, 4, 6])
def test_affine_map_is_exact(promp, new_dof):
    rng = np.random.default_rng(11)
    scale, shift = rng.normal(size=(new_dof, 4)), rng.normal(size=new_dof)
    mapped = promp.affine(scale, shift)
    assert mapped.dof == new_dof and mapped.basis == promp.basis
    phases = rng.uniform(0.0, 1.0, 9)
    mean, cov = promp.marginal(phases, include_noise=True)
    new_mean, new_cov = mapped.marginal(phases, include_noise=True)
    np.testing.assert_allclose(new_mean, mean @ scale.T + shift, atol=1e-10)
    expected = scale @ cov @ scale.T
    np.testing.assert_allclose(new_cov, expected, atol=1e-8 * np.abs(expected).max())
    np.linalg.cholesky(mapped.cov_w)
    np.linalg.cholesky(mapped.noise)
    names = promp.dof_names if new_dof == 4 else tuple(f'dof{i}' for i in range(new_dof))
    assert mapped.dof_names == names


def test_affine_samples_map_consistently(promp):
    scale = np.array([[1.0, 0.5, 0.0, 0.0], [0.0, 0.0, -2.0, 1.0]])
    shift = np.array([0.3, -1.0])
    mapped = promp.affine(scale, shift, dof_names=('a', 'b'))
    assert mapped.dof_names == ('a', 'b')
    direct = mapped.sample(np.random.default_rng(12), 4000, steps=9)
    through = promp.sample(np.random.default_rng(13), 4000, steps=9) @ scale.T + shift
    std = direct.std(axis=0)
    assert np.all(np.abs(direct.mean(axis=0) - through.mean(axis=0)) < 5 * std / np.sqrt(2000))
    assert np.all(np.abs(direct.std(axis=0) / through.std(axis=0) - 1.0) < 0.1)
    np.testing.assert_allclose(mapped.mean_trajectory(9), promp.mean_trajectory(9) @ scale.T
                               + shift, atol=1e-12)


def test_affine_validation(promp):
    with pytest.raises(ValueError, match='scale'):
        promp.affine(np.eye(3), np.zeros(3))
    with pytest.raises(ValueError, match='shift'):
        promp.affine(np.eye(4), np.zeros(3))
    with pytest.raises(ValueError, match='dof_names'):
        promp.affine(np.eye(4), np.zeros(4), dof_names=('a',))


# --- construction, saving and loading ------------------------------------------------------

@pytest.mark.parametrize('changes, message', [
    ({'cov_w': -np.eye(8)}, 'cov_w is not positive definite'),
    ({'cov_w': np.triu(np.ones((8, 8))) + np.eye(8)}, 'cov_w is not symmetric'),
    ({'noise': np.zeros((1, 1))}, 'noise is not positive definite'),
    ({'mean_w': np.zeros(7)}, 'mean_w must have shape'),
    ({'mean_w': np.full(8, np.nan)}, 'mean_w contains NaN'),
    ({'offset': np.zeros((1, 1))}, 'offset'),
    ({'dof_names': ('a', 'b')}, 'dof_names'),
    ({'basis': 'k8'}, 'basis'),
])
def test_construction_validates(changes, message):
    fields = {'basis': K8, 'mean_w': np.zeros(8), 'cov_w': np.eye(8), 'noise': np.eye(1),
              'offset': np.zeros(1), 'dof_names': ('a',)}
    fields.update(changes)
    with pytest.raises(ValueError, match=re.escape(message)):
        ProMP(**fields)


def test_save_load_roundtrip(promp, tmp_path):
    path = tmp_path / 'model.promp'
    promp.save(path)
    loaded = ProMP.load(path)
    assert loaded.basis == promp.basis and loaded.dof_names == promp.dof_names
    for name in ('mean_w', 'cov_w', 'noise', 'offset'):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(promp, name))
    raw = RbfBasis(5, 0.03, normalized=False)
    other = ProMP(raw, np.arange(10.0), np.eye(10), np.eye(2), np.ones(2), ('x', 'y'))
    other.save(str(tmp_path / 'raw.npz'))
    assert ProMP.load(tmp_path / 'raw.npz').basis == raw


def rewrite(source, target, **changes):
    with np.load(source) as archive:
        fields = dict(archive)
    fields.update(changes)
    for name in [name for name, value in changes.items() if value is None]:
        del fields[name]
    with open(target, 'wb') as stream:
        np.savez(stream, **fields)


@pytest.mark.parametrize('changes, message', [
    ({'version': np.int64(2)}, 'field version'),
    ({'format': np.str_('other')}, 'field format'),
    ({'cov_w': None}, "missing field 'cov_w'"),
    ({'dof_names': None}, "missing field 'dof_names'"),
    ({'cov_w': -np.eye(32)}, 'cov_w is not positive definite'),
    ({'noise': np.zeros((4, 4))}, 'noise is not positive definite'),
    ({'mean_w': np.zeros(31)}, "field 'mean_w' must have shape (32,) for 'basis_count' 8"),
    ({'basis_width': np.float64(-1.0)}, 'basis width'),
    ({'basis_count': np.float64(8.0)}, "field 'basis_count'"),
    ({'offset': np.zeros((4, 1))}, "field 'offset'"),
])
def test_load_rejects_bad_files(promp, tmp_path, changes, message):
    good, bad = tmp_path / 'good.npz', tmp_path / 'bad.npz'
    promp.save(good)
    rewrite(good, bad, **changes)
    with pytest.raises(ValueError, match=re.escape(str(bad))) as error:
        ProMP.load(bad)
    assert message in str(error.value)


@pytest.mark.parametrize('content', [b'mean_w = 1, 2, 3\n', b'', b'PK\x03\x04broken'])
def test_load_rejects_non_npz_files(tmp_path, content):
    path = tmp_path / 'model.npz'
    path.write_bytes(content)
    with pytest.raises(ValueError, match=re.escape(str(path))):
        ProMP.load(path)


def test_load_rejects_a_single_array(tmp_path):
    path = tmp_path / 'array.npy'
    np.save(path, np.zeros(3))
    with pytest.raises(ValueError, match=re.escape(str(path))):
        ProMP.load(path)


def refused_cheaply(path):
    """The one-line error of loading `path`, which must come before any big allocation."""
    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as error:
            ProMP.load(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2 ** 20, f'{peak} bytes allocated before refusing'
    text = str(error.value)
    assert text.startswith(str(path)) and '\n' not in text
    return text


@pytest.mark.parametrize('count', [10 ** 6, 10 ** 8, 10 ** 10, 2 ** 63 - 1])
def test_a_declared_basis_count_that_does_not_fit_the_arrays_is_refused_first(
        promp, tmp_path, count):
    # 1e8 used to build the basis first (5.6 GB, 12-21 s), 1e10 to end in MemoryError.
    good, bad = tmp_path / 'good.npz', tmp_path / 'bad.npz'
    promp.save(good)
    rewrite(good, bad, basis_count=np.int64(count))
    text = refused_cheaply(bad)
    assert f"field 'mean_w' must have shape ({4 * count},) for 'basis_count' {count}" in text


@pytest.mark.parametrize('changes, message', [
    ({'noise': np.eye(3)}, "field 'noise' must have shape (4, 4)"),
    ({'dof_names': np.array(['a', 'b'])}, "field 'dof_names' must have shape (4,)"),
    ({'cov_w': np.eye(31)}, "field 'cov_w' must have shape (32, 32)"),
    ({'offset': np.zeros(0)}, "field 'offset' must hold at least one DoF"),
    ({'basis_count': np.int64(0)}, "field 'basis_count' must be >= 1, got 0"),
])
def test_shapes_that_do_not_fit_each_other_are_named(promp, tmp_path, changes, message):
    good, bad = tmp_path / 'good.npz', tmp_path / 'bad.npz'
    promp.save(good)
    rewrite(good, bad, **changes)
    assert message in refused_cheaply(bad)


def header_only(name, shape, descr='<f8'):
    """An npy member that declares `shape` but holds no data, as a hostile file would."""
    stream = io.BytesIO()
    np.lib.format.write_array_header_1_0(stream, {'descr': descr, 'fortran_order': False,
                                                  'shape': shape})
    return f'{name}.npy', stream.getvalue()


@pytest.mark.parametrize('arrays, headers, message', [
    # Shapes that fit each other, 80 GB of covariance.
    ({'basis_count': np.int64(25000)},
     {'mean_w': ((100000,), '<f8'), 'cov_w': ((100000, 100000), '<f8')},
     "field 'cov_w' declares shape (100000, 100000)"),
    ({}, {'dof_names': ((4,), '<U100000000')}, "field 'dof_names' declares shape (4,)"),
    ({}, {'cov_w': ((32, 32), '<f8')}, "unreadable field 'cov_w'"),   # a header, no data
])
def test_a_header_declaring_a_huge_array_is_refused_before_reading_it(promp, tmp_path,
                                                                      arrays, headers,
                                                                      message):
    good, bad = tmp_path / 'good.npz', tmp_path / 'bad.npz'
    promp.save(good)
    rewrite(good, bad, **arrays)
    with zipfile.ZipFile(bad) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    members.update(header_only(name, shape, descr) for name, (shape, descr) in headers.items())
    with zipfile.ZipFile(bad, 'w') as archive:
        for member, data in members.items():
            archive.writestr(member, data)
    assert message in refused_cheaply(bad)


def test_benchmark_reports_every_case():
    result = benchmark_promp(repeats=3)
    assert set(result) == {'fit_200x4', 'condition', 'condition_full_cov',
                           'conditioned_mean_two', 'mean_trajectory_100'}
    for case in result.values():
        assert 0.0 < case['p50_us'] <= case['p99_us']


def test_mean_alone_matches_the_marginal_mean(promp):
    phases = np.linspace(0.0, 1.0, 7)
    np.testing.assert_allclose(promp.mean(phases), promp.marginal(phases)[0], atol=1e-12)
    np.testing.assert_allclose(promp.mean(0.3), promp.marginal(0.3)[0], atol=1e-12)


@pytest.mark.parametrize('covs', [(1e-4, 1e-3), (np.full(4, 1e-4), np.eye(4) * 2e-3 + 1e-4)])
def test_conditioned_mean_is_the_posterior_mean(promp, covs):
    rng = np.random.default_rng(5)
    observations = [(0.3, rng.normal(size=4), covs[0]), (1.0, rng.normal(size=4), covs[1])]
    phases = np.linspace(0.0, 1.0, 9)
    mean = promp.conditioned_mean(observations)
    np.testing.assert_allclose(mean(phases), promp.condition_many(observations).mean(phases),
                               atol=1e-9)
    np.testing.assert_allclose(mean(0.5), promp.condition_many(observations).mean(0.5),
                               atol=1e-9)
    np.testing.assert_allclose(promp.conditioned_mean([])(phases), promp.mean(phases))


# --- the fast conditioning against the textbook update ------------------------------------

def reference_posterior(promp, observations):
    """Conditioning as the paper writes it, H built literally, every observation at once: the
    Kalman update with OBSERVATION_FLOOR on R's diagonal and the Joseph-form covariance
    (I - KH) C (I - KH)^T + K R K^T, what the earlier code computed (its _kalman)."""
    dof = promp.dof
    h = np.vstack([kron_h(promp.basis, phase, dof) for phase, _, _ in observations])
    blocks = [np.diag(np.broadcast_to(np.asarray(cov, dtype=float), (dof,)))
              if np.ndim(cov) < 2 else np.asarray(cov, dtype=float)
              for _, _, cov in observations]
    noise = np.zeros((len(blocks) * dof,) * 2)
    for index, block in enumerate(blocks):
        noise[index * dof:(index + 1) * dof, index * dof:(index + 1) * dof] = block
    noise += OBSERVATION_FLOOR * np.eye(len(noise))
    value = np.concatenate([np.asarray(v, dtype=float) - promp.offset for _, v, _ in observations])
    innovation = h @ promp.cov_w @ h.T + noise
    gain = np.linalg.solve(innovation, h @ promp.cov_w).T
    mean = promp.mean_w + gain @ (value - h @ promp.mean_w)
    keep = np.eye(len(mean)) - gain @ h
    return mean, keep @ promp.cov_w @ keep.T + gain @ noise @ gain.T


def assert_matches_reference(posterior, promp, observations):
    mean, cov = reference_posterior(promp, observations)
    # Round-off only, amplified by the innovation's condition number: via-points 0.05 apart
    # in phase move the mean by ~1e-12 (relative) between any two exact implementations (the
    # earlier code too). The covariance shrinks a thousandfold at a via-point, so it is
    # compared at the prior's scale.
    np.testing.assert_allclose(posterior.mean_w, mean, rtol=0, atol=1e-10 * np.abs(mean).max())
    np.testing.assert_allclose(posterior.cov_w, cov, rtol=0,
                               atol=1e-12 * np.abs(promp.cov_w).max())
    assert_spd(posterior.cov_w)


COVARIANCES = [1e-4, np.array([1e-4, 2e-4, 5e-5, 1e-3]),
               random_spd(np.random.default_rng(3), 4, 1e-3)]


@pytest.mark.parametrize('offset', [np.zeros(4), np.array([0.5, -1.0, 2.0, 0.1])])
@pytest.mark.parametrize('cov', COVARIANCES, ids=['variance', 'variances', 'full'])
def test_condition_equals_the_textbook_update(promp, offset, cov):
    model = promp.affine(np.eye(4), offset)
    rng = np.random.default_rng(11)
    for phase in [0.0, 1.0, -0.2, 1.3, *rng.uniform(0.0, 1.0, 6)]:
        value = model.mean(phase) + rng.normal(scale=0.1, size=4)
        observation = (min(max(phase, 0.0), 1.0), value, cov)
        assert_matches_reference(model.condition(phase, value, cov), model, [observation])


@pytest.mark.parametrize('kinds', [(2, 0), (0, 1), (1, 2, 0), (2,)])
def test_condition_many_and_conditioned_mean_equal_the_textbook_update(promp, kinds):
    model = promp.affine(np.eye(4), np.array([0.3, 0.0, -0.4, 1.0]))
    rng = np.random.default_rng(12)
    observations = [(phase, model.mean(phase) + rng.normal(scale=0.1, size=4), COVARIANCES[kind])
                    for phase, kind in zip([1.0, *rng.uniform(0.0, 1.0, 2)], kinds)]
    assert_matches_reference(model.condition_many(observations), model, observations)
    mean, _ = reference_posterior(model, observations)
    phases = np.linspace(0.0, 1.0, 11)
    expected = kron_h(model.basis, phases, 4) @ mean
    np.testing.assert_allclose(model.conditioned_mean(observations)(phases).T.reshape(-1),
                               expected + np.repeat(model.offset, 11), atol=1e-10)


def test_conditioning_twice_on_one_variance_gives_the_same_posterior(promp):
    # What one variance adds to S is cached; a BLAS call once wrote into that cache, and
    # the second conditioning then used the first one's S.
    first = promp.condition(0.4, promp.mean(0.4) + 0.1, 1e-3)
    promp.condition(0.9, promp.mean(0.9) - 0.2, 1e-3)
    again = promp.condition(0.4, promp.mean(0.4) + 0.1, 1e-3)
    np.testing.assert_array_equal(first.mean_w, again.mean_w)
    np.testing.assert_array_equal(first.cov_w, again.cov_w)


@pytest.mark.parametrize('cov', COVARIANCES, ids=['variance', 'variances', 'full'])
def test_condition_with_an_unnormalised_basis_and_an_offset(cov):
    # Rows that do not sum to one: the offset is not in the cached product (see _by_basis).
    basis = RbfBasis(5, 0.03, normalized=False)
    demos = synthetic_demos(np.random.default_rng(4), count=30)
    model = ProMP.fit(demos, basis).affine(np.eye(4), np.array([0.5, -1.0, 2.0, 0.1]))
    rng = np.random.default_rng(13)
    observations = []
    for phase in [0.0, 0.37, 1.0]:
        observation = (phase, model.mean(phase) + rng.normal(scale=0.1, size=4), cov)
        assert_matches_reference(model.condition(*observation), model, [observation])
        observations.append(observation)
    assert_matches_reference(model.condition_many(observations), model, observations)


def _ill_conditioned_spd(rng, dim, condition):
    rotation, _ = np.linalg.qr(rng.normal(size=(dim, dim)))
    cov = (rotation * np.logspace(0.0, -np.log10(condition), dim)) @ rotation.T
    return 0.5 * (cov + cov.T)


def _reference_posterior(promp, phase, value, noise):
    """mean_w, cov_w after conditioning, from the textbook formulas in 40 digits."""
    mpmath.mp.dps = 40
    h = mpmath.matrix(kron_h(promp.basis, phase, promp.dof).tolist())
    cov = mpmath.matrix(promp.cov_w.tolist())
    gain = cov * h.T * mpmath.inverse(h * cov * h.T + mpmath.matrix(noise.tolist()))
    residual = mpmath.matrix((value - promp.offset).tolist()) - h * mpmath.matrix(
        promp.mean_w.tolist())
    mean = mpmath.matrix(promp.mean_w.tolist()) + gain * residual
    return (np.array(mean.tolist(), dtype=float).reshape(-1),
            np.array((cov - gain * h * cov).tolist(), dtype=float))


@pytest.mark.parametrize('seed', range(6))
def test_posterior_matches_a_high_precision_reference(seed):
    # Priors with condition numbers 1e4-1e12 and observations down to the noise floor: the
    # update stays as accurate as float64 allows, exactly symmetric and positive definite.
    rng = np.random.default_rng(seed)
    cov = _ill_conditioned_spd(rng, 32, 10 ** rng.uniform(4, 12)) * 10 ** rng.uniform(-3, 0)
    model = ProMP(K8, rng.normal(size=32), cov, 1e-4 * np.eye(4), rng.normal(size=4),
                  ('yaw', 'pitch', 'roll', 'elbow'))
    for phase, variance, kind in [(rng.uniform(), 10 ** rng.uniform(-9, -2), kind)
                                  for kind in ('variance', 'variances', 'full')]:
        value = model.mean(phase) + rng.normal(scale=0.05, size=4)
        noise = {'variance': variance, 'variances': variance * rng.uniform(0.5, 2.0, 4),
                 'full': variance * random_spd(rng, 4)}[kind]
        posterior = model.condition(phase, value, noise)
        total = np.broadcast_to(noise, (4,)) if np.ndim(noise) < 2 else noise
        mean, expected = _reference_posterior(
            model, phase, value, np.diag(total) + OBSERVATION_FLOOR * np.eye(4)
            if np.ndim(noise) < 2 else total + OBSERVATION_FLOOR * np.eye(4))
        scale = np.abs(cov).max()
        np.testing.assert_allclose(posterior.cov_w, expected, rtol=0, atol=1e-14 * scale)
        np.testing.assert_allclose(posterior.mean_w, mean, rtol=0,
                                   atol=1e-13 * np.abs(mean).max())
        assert_spd(posterior.cov_w)
        assert np.linalg.eigvalsh(posterior.cov_w).min() > 0.5 * np.linalg.eigvalsh(
            expected).min()


def test_a_posterior_is_conditioned_on_its_own_covariance(promp):
    # Each ProMP caches a rearranged copy of its covariance for conditioning; a posterior
    # must not inherit its prior's.
    first = (0.3, promp.mean(0.3) + 0.1, 1e-3)
    second = (0.8, promp.mean(0.8) - 0.1, COVARIANCES[2])
    posterior = promp.condition(*first)
    assert_matches_reference(posterior.condition(*second), posterior, [second])
    assert_matches_reference(posterior.condition(*second), promp, [first, second])


def test_single_basis_rows_equal_the_vectorised_basis():
    # RbfBasis(30, 1e-3): too narrow for the one-exp rows (see RbfBasis._ladder).
    for basis in [*BASIS_PRESETS.values(), RbfBasis(2, 1e-4), RbfBasis(4, 0.02, False),
                  RbfBasis(30, 1e-3)]:
        for phase in [0.0, 1.0, 0.5, 0.123, 0.999]:
            # Rows sum to one: an absolute round-off bound (math.exp vs numpy's exp).
            np.testing.assert_allclose(basis._row(phase), basis(phase)[0], rtol=0, atol=1e-15)
