"""Figures of `handshake evaluate`, after the paper's Fig. "interaction" (rows 2-3: joint
angles against the ProMP band, end effector against the target) and Fig. "spatial
robustness" (final positions over many partner hands)."""
import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402


def plot_interaction(path, run, prior, expected_duration, robot):
    """Commanded and measured joints over the ProMP band; end effector vs target."""
    dof = run.joints.shape[1]
    fig, axes = plt.subplots(2, max(dof, 3), figsize=(3.2 * max(dof, 3), 6), squeeze=False)
    times = run.times
    phase = np.clip(times / expected_duration, 0, 1)
    mean, cov = prior.marginal(phase)
    for d in range(dof):
        ax = axes[0][d]
        sd = np.sqrt(cov[:, d, d])
        ax.fill_between(times, mean[:, d] - 2 * sd, mean[:, d] + 2 * sd, alpha=0.2,
                        label='learnt ProMP $\\pm$ 2$\\sigma$')
        ax.plot(times, run.joints[:, d], label='measured')
        ax.plot(times, run.commands[:, d], ls='--', label='commanded')
        ax.axvline(times[run.arrival_frame], color='0.5', ls=':')
        ax.set_title(prior.dof_names[d], fontsize=9)
        ax.set_xlabel('time since partner onset (s)')
    axes[0][0].set_ylabel('joint angle (rad)')
    axes[0][0].legend(fontsize=7)
    for axis in range(3):
        ax = axes[1][axis]
        ax.plot(times, run.end_effector[:, axis], label='end effector')
        ax.plot(times, run.partner_hand[:, axis], label='partner hand (tracked)')
        ax.plot(times, run.target[:, axis], ls='--', label='target (blended)')
        ax.plot(times, run.predicted[:, axis], ls=':', label='LSTM prediction')
        ax.axvline(times[run.arrival_frame], color='0.5', ls=':')
        ax.set_title('xyz'[axis] + ' in the robot base frame (m)', fontsize=9)
        ax.set_xlabel('time since partner onset (s)')
    axes[1][0].legend(fontsize=7)
    for extra in range(3, axes.shape[1]):
        axes[1][extra].axis('off')
    fig.suptitle(f'{robot}: {run.method}, episode {run.source}')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_spatial(path, runs, robot):
    """Final robot hand vs partner hand at arrival, top and side view."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
    for ax, (a, b, label) in zip(axes, ((0, 1, 'top view: x, y'), (0, 2, 'side view: x, z'))):
        for run in runs:
            k = run.arrival_frame
            hand, ee = run.partner_hand[k], run.end_effector[k]
            colour = 'C0' if run.reachable else 'C3'
            ax.plot([hand[a], ee[a]], [hand[b], ee[b]], color='0.7', lw=0.8)
            ax.scatter(hand[a], hand[b], marker='o', facecolors='none', edgecolors=colour)
            ax.scatter(ee[a], ee[b], marker='x', color=colour)
        ax.set_title(label)
        ax.set_aspect('equal', adjustable='datalim')
        ax.set_xlabel('m')
    axes[0].scatter([], [], marker='o', facecolors='none', edgecolors='C0',
                    label='partner hand (reachable)')
    axes[0].scatter([], [], marker='o', facecolors='none', edgecolors='C3',
                    label='partner hand (out of reach)')
    axes[0].scatter([], [], marker='x', color='0.3', label='robot hand')
    axes[0].legend(fontsize=7)
    fig.suptitle(f'{robot}: final positions when the partner arrives')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
