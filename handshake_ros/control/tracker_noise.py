"""How noisy is this tracker? A robust estimate from the partner's own resting frames.

Trackers differ by more than a factor of ten: the synthetic Kinect model puts 1 cm per
frame and axis on the hands, a smoothed tracker such as Nuitrack moves a resting hand
by tenths of a millimetre from frame to frame, a poor one jitters by centimetres. The
onset test weighs a motion against the noise, so it has to learn the noise of the
tracker it is given, per joint and axis (depth is usually the worst axis).

Estimate, per axis: the residual of each frame from the centred running mean of
RUNNING_FRAMES frames around it; the median of its absolute value over the last
`frames` residuals, as the standard deviation of AR(1) noise with the assumed
frame-to-frame correlation that gives that median (exact for a running mean of AR(1)
noise). The prior stands while the estimate is consistent with it; the estimate takes
over once its interval lies wholly above the prior (RAISE_Z spreads: a noisier tracker
is recognised within a second) or wholly below it (LOWER_Z spreads: an estimate that
came out low by chance would let the noise fire the test, so lowering needs more
evidence), and then as the upper end of that interval. Until PRIOR_FRAMES residuals
are in, the same rule on second differences (three frames suffice, and neither a
reach's start nor body sway moves them; QUICK_Z) may raise it: a jittery tracker is
recognised within a few frames, before it can fire the test. Why these:
* the residual around a running mean, not the frame-to-frame difference: it sees
  more of a smoothed tracker's drift, and little of a reach's start (its curvature is
  small: 2 mm at the strongest of a 0.45 m reach) or of slow body sway;
* the median, not the standard deviation: a glitch or a short motion among the frames
  does not move it;
* only measured frames count, with all their neighbours measured: frames filled in
  over a dropout or a discarded glitch are smooth by construction.
Bounds (per axis): FLOOR_M = 5 mm. An idle hand is not still: weight shifts and small
adjustments move it by centimetres at several cm/s, which no model of tracker noise
describes. With 5 mm assumed, the test does not take a hand that starts drifting at up
to 6 cm/s for a reach (test_motion_onset checks it), while a reach is past 0.3 m/s
within 0.3 s of its onset. CEILING_M = 5 cm: beyond it the tracker does not follow a
hand (a forearm is 25-30 cm long) and the test would wait for motions of half a metre
(the held-out-hand rule still answers then).
"""
import numpy as np

from handshake_ros.core.column_median import column_median

#: Frames of the centred running mean the residuals are taken from (1/6 s at 30 fps).
RUNNING_FRAMES = 5
FLOOR_M = 0.005
CEILING_M = 0.05
#: Once it is settled, the estimate is brought up to date every this many residuals.
REFRESH_FRAMES = 5
#: Residuals before the second differences stop raising the estimate (1 s at 30 fps).
PRIOR_FRAMES = 30
#: The relative standard deviation of the estimate from n residuals is about
#: RELATIVE_SPREAD / sqrt(n) (simulated, AR(1) noise with rho 0.6, 90-300 residuals);
#: the interval rule's spreads are that times RAISE_Z, QUICK_Z or LOWER_Z.
RELATIVE_SPREAD = 1.2
RAISE_Z = 1.64
QUICK_Z = 1.0
LOWER_Z = 2.5
#: Median of |x| for a standard normal x.
_NORMAL_MAD = 0.6744897501960817


def residual_scale(correlation, frames=RUNNING_FRAMES):
    """Standard deviation of a frame's residual from the centred mean of `frames` frames,
    in units of the standard deviation of AR(1) noise with that correlation."""
    index = np.arange(frames)
    covariance = correlation ** np.abs(index[:, None] - index[None, :])
    weights = -np.full(frames, 1.0 / frames)
    weights[frames // 2] += 1.0
    return float(np.sqrt(weights @ covariance @ weights))


class TrackerNoise:
    """Online per-axis noise (m) of one tracked point (or several: any shape (..., 3)).

    prior: the noise assumed before frames are seen (scalar, or one per axis of `shape`).
    correlation: the AR(1) frame-to-frame correlation the test assumes.
    frames: how many recent residuals the median is over (10 s at 30 fps).
    """

    def __init__(self, prior, correlation, shape=(3,), frames=300, floor=FLOOR_M,
                 ceiling=CEILING_M):
        if not (0 < floor <= ceiling and np.all(np.asarray(prior) > 0) and frames >= 1
                and 0 <= correlation < 1):
            raise ValueError(f'tracker noise: 0 < floor <= ceiling, prior > 0, frames >= 1 and '
                             f'0 <= correlation < 1 are required, got floor {floor}, ceiling '
                             f'{ceiling}, prior {prior}, frames {frames}, correlation '
                             f'{correlation}')
        self.prior = np.broadcast_to(np.asarray(prior, dtype=float), shape).copy()
        self.floor, self.ceiling = float(floor), float(ceiling)
        self._residual_sigma = 1.0 / (_NORMAL_MAD * residual_scale(correlation))
        self._second_sigma = 1.0 / (_NORMAL_MAD * np.sqrt(2 * (1 - correlation)
                                                          * (3 - correlation)))
        self._residuals = np.zeros((int(frames),) + tuple(shape))
        self._seconds = np.zeros((PRIOR_FRAMES + RUNNING_FRAMES,) + tuple(shape))
        self._recent = np.zeros((RUNNING_FRAMES,) + tuple(shape))
        self.reset()

    def reset(self):
        self._run = 0        # measured frames in a row, the newest last in _recent
        self._count = 0      # residuals in the ring
        self._next = 0       # where the next one goes
        self._second_count = 0
        self._sigma = self.prior.copy()
        self._stale = 0      # residuals since _sigma was computed
        self.version = 0     # counts the changes of `sigma`

    @property
    def samples(self):
        return self._count

    @property
    def sigma(self):
        """Per-axis standard deviation (m) to assume now (module docstring)."""
        return self._sigma.copy()

    def add(self, point, measured=True):
        """One frame on the regular frame grid; `measured` False for a filled-in frame."""
        if not measured:
            self._run = 0
            return
        self._recent[:-1] = self._recent[1:]
        self._recent[-1] = point
        self._run += 1
        changed = False
        if self._run >= 3 and self._count < PRIOR_FRAMES \
                and self._second_count < len(self._seconds):
            self._seconds[self._second_count] = np.abs(
                self._recent[-1] - 2 * self._recent[-2] + self._recent[-3])
            self._second_count += 1
            changed = True
        if self._run >= RUNNING_FRAMES:
            self._residuals[self._next] = np.abs(self._recent[RUNNING_FRAMES // 2]
                                                 - self._recent.mean(axis=0))
            self._next = (self._next + 1) % len(self._residuals)
            self._count = min(self._count + 1, len(self._residuals))
            self._stale += 1
            changed = changed or self._stale >= REFRESH_FRAMES or self._count < 2 * PRIOR_FRAMES
        if changed:
            self._sigma, self._stale = self._estimate(), 0
            self.version += 1

    def gap(self):
        """Frames were lost: no residual spans the gap."""
        self._run = 0

    def _estimate(self):
        sigma = self.prior
        if self._count:
            sigma = _interval_rule(self.prior, self._residual_sigma * column_median(
                self._residuals[:self._count]), self._count, RAISE_Z)
        if self._count < PRIOR_FRAMES and self._second_count >= 3:
            quick = _interval_rule(self.prior, self._second_sigma * column_median(
                self._seconds[:self._second_count]), self._second_count, QUICK_Z)
            sigma = np.maximum(sigma, quick)
        return np.clip(sigma, self.floor, self.ceiling)


def _interval_rule(prior, estimate, count, raise_z, lower_z=LOWER_Z):
    """Per axis: the upper end of the estimate's interval where it lies wholly above the
    prior (raise_z spreads below the estimate) or wholly below it (lower_z spreads above
    the estimate), else the prior."""
    spread = RELATIVE_SPREAD / np.sqrt(count)
    high, low = estimate * (1 + raise_z * spread), estimate * (1 + lower_z * spread)
    return np.where(estimate * (1 - raise_z * spread) > prior, high,
                    np.where(low < prior, low, prior))
