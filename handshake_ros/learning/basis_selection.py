"""Choosing the ProMP basis from data.

Reconstruction error alone cannot choose: the joint angles of skeleton recordings
are noisy, so the error keeps falling with every basis added. The choice is the
preset under which a ProMP fitted on the training performers gives the highest
log-likelihood to the whole trajectories of held-out performers. Kinect noise is
correlated over frames, so even that keeps rising slowly beyond 12 bases; the
presets therefore stop at 12, whose centres lie about 0.1 s apart on a median
reach (1.1 s): enough for arm motion up to about 5 Hz, the band of voluntary
reaching, and no finer.
"""
import numpy as np
from scipy.linalg import cho_factor, cho_solve

from handshake_ros.core.promp import ProMP, reconstruction_rmse, resample
from handshake_ros.core.rbf_basis import basis_from_name, BASIS_PRESETS

STEPS = 100


def held_out_log_likelihood(promp, demos, steps=STEPS):
    """Mean log-density per demo of whole trajectories resampled to `steps` phases."""
    phi = promp.basis(np.linspace(0.0, 1.0, steps))
    design = np.kron(np.eye(promp.dof), phi)   # values ordered DoF-major
    mean = design @ promp.mean_w + np.repeat(promp.offset, steps)
    cov = design @ promp.cov_w @ design.T + np.kron(promp.noise, np.eye(steps))
    factor = cho_factor(cov, lower=True)
    logdet = 2.0 * np.log(np.diag(factor[0])).sum()
    values = np.stack([resample(d, steps).T.reshape(-1) for d in demos]) - mean
    mahalanobis = np.einsum('md,dm->m', values, cho_solve(factor, values.T))
    return float(np.mean(-0.5 * (mahalanobis + logdet + len(mean) * np.log(2 * np.pi))))


def compare_bases(train_demos, held_out_demos, all_demos, choice='auto', dof_names=None):
    """(ProMP on `all_demos` with the chosen basis, its name, its per-DoF reconstruction
    RMSE, and per candidate: mean RMSE and held-out log-likelihood)."""
    names = list(BASIS_PRESETS) if choice == 'auto' else [choice]
    everything = list(all_demos)
    candidates = {}
    for name in names:
        basis = basis_from_name(name)
        fitted = ProMP.fit(train_demos, basis, dof_names=dof_names)
        candidates[name] = {
            'count': basis.count, 'width': basis.width,
            'reconstruction_rmse_rad': round(float(np.mean(
                reconstruction_rmse(everything, basis))), 5),
            'held_out_log_likelihood': round(held_out_log_likelihood(fitted, held_out_demos), 2)}
    best = max(names, key=lambda n: candidates[n]['held_out_log_likelihood'])
    basis = basis_from_name(best)
    promp = ProMP.fit(everything, basis, dof_names=dof_names)
    return promp, best, reconstruction_rmse(everything, basis), candidates
