import numpy as np

from handshake_ros.core.promp import ProMP
from handshake_ros.core.rbf_basis import BASIS_PRESETS
from handshake_ros.learning.basis_selection import compare_bases, held_out_log_likelihood


def demos_from(promp, count, seed, noise=0.01):
    rng = np.random.default_rng(seed)
    trajectories = promp.sample(rng, count, steps=40)
    return list(trajectories + rng.normal(0, noise, trajectories.shape))


def test_held_out_likelihood_prefers_a_basis_that_can_represent_the_data():
    rng = np.random.default_rng(0)
    basis = BASIS_PRESETS['k8']
    truth = ProMP(basis=basis, mean_w=rng.normal(0, 0.5, 2 * basis.count),
                  cov_w=0.01 * np.eye(2 * basis.count), noise=1e-4 * np.eye(2),
                  offset=np.zeros(2), dof_names=('a', 'b'))
    train, held_out = demos_from(truth, 150, 1), demos_from(truth, 50, 2)
    coarse = ProMP.fit(train, BASIS_PRESETS['paper'])
    right = ProMP.fit(train, basis)
    assert held_out_log_likelihood(right, held_out) > held_out_log_likelihood(coarse, held_out)
    promp, name, rmse, candidates = compare_bases(train, held_out, train + held_out,
                                                  dof_names=('a', 'b'))
    assert name != 'paper' and set(candidates) == set(BASIS_PRESETS)
    assert promp.dof_names == ('a', 'b') and rmse.shape == (2,)
    assert candidates[name]['held_out_log_likelihood'] == max(
        c['held_out_log_likelihood'] for c in candidates.values())
    assert candidates['paper']['reconstruction_rmse_rad'] > candidates['k8'][
        'reconstruction_rmse_rad']


def test_a_named_basis_is_used_as_is():
    rng = np.random.default_rng(3)
    demos = [np.cumsum(rng.normal(0, 0.02, (30, 2)), axis=0) for _ in range(20)]
    promp, name, _, candidates = compare_bases(demos[:15], demos[15:], demos, choice='k5')
    assert name == 'k5' and list(candidates) == ['k5'] and promp.basis.count == 5
