"""Figures of `handshake train`: loss curves (paper Fig. "Accuracy of the hand prediction
network") and the ProMP over its demonstrations."""
import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from handshake_ros.core.promp import resample  # noqa: E402


def plot_losses(path, result):
    """Train / validation / test loss per epoch of a TrainingResult, best epoch marked."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    epochs = np.arange(1, len(result.train_loss) + 1)
    ax.plot(epochs, result.train_loss, label='train')
    ax.plot(epochs, result.validation_loss, label='validation')
    ax.plot(epochs, result.test_loss, label='test (unseen performers)')
    ax.axvline(result.best_epoch, color='0.5', ls=':', label='kept (best validation)')
    ax.set_yscale('log')
    ax.set_xlabel('epoch')
    ax.set_ylabel('masked MSE of the final hand (m$^2$)')
    ax.set_title('Hand prediction network')
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_promp(path, promp, demos, steps=100):
    phase = np.linspace(0.0, 1.0, steps)
    mean, cov = promp.marginal(phase)
    fig, axes = plt.subplots(1, promp.dof, figsize=(3.2 * promp.dof, 3.2), squeeze=False)
    for d, ax in enumerate(axes[0]):
        for demo in demos:
            ax.plot(phase, resample(demo, steps)[:, d], color='0.75', lw=0.4, zorder=1)
        sd = np.sqrt(cov[:, d, d])
        ax.plot(phase, mean[:, d] - 2 * sd, color='C0', ls='--', lw=1, zorder=3)
        ax.plot(phase, mean[:, d] + 2 * sd, color='C0', ls='--', lw=1, zorder=3,
                label='mean $\\pm$ 2$\\sigma$')
        ax.plot(phase, mean[:, d], color='C0', lw=2, zorder=4, label='mean')
        ax.set_title(promp.dof_names[d])
        ax.set_xlabel('phase')
    axes[0][0].set_ylabel('angle (rad)')
    axes[0][0].legend(loc='best', fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
