"""When did the partner's hand start to move? The robot starts its reach then.

Kinect hands are noisy (about 1 cm per frame and axis, correlated from frame to frame;
see handshake_ros/synth/kinect_sensor.py) and a reach starts slowly: a minimum-jerk
hand has moved about 1 cm 0.15 s after its onset. A radius around the rest position
must be wide to stay clear of the noise and fires late; a frame-to-frame speed fires on
noise. This detector asks every frame how much better the recent frames are explained
by "the hand rested, then a reach began L frames ago" than by "the hand rests", for all
recent L at once:

* a reach's start is a displacement growing with the cube of the time since its onset
  (the start of a minimum-jerk profile), in one direction, whatever it is; the rest is
  an unknown constant. The fit is generalised least squares under the sensor's AR(1)
  noise, so every frame counts for what it adds, and the rest is estimated with it;
* the evidence is the Bayes factor of that model with a Gaussian prior on how far a
  reach gets in L frames (`reach_growth` * L^3), averaged over L. The prior is what
  keeps a one-frame glitch (a reach cannot get far in a frame) and body sway (a reach
  of many frames gets farther than a few millimetres) from looking like a reach;
* the reach counts as started once the log Bayes factor passes `threshold` and already
  favoured a reach one frame earlier: evidence of a real reach builds up over frames;
* the onset is the median of the posterior over L: dated from all frames of the reach
  rather than from one noisy threshold crossing (about a frame late on average).

A frame farther than `gate` from the recent frames is a tracking glitch and replaced by
them; only a jump that persists moves the rest. `distance` is an absolute floor on the
fitted displacement (the test itself is relative to the assumed noise).
handshake_ros/evaluation/onset_benchmark.py measures delay, dating and false starts.
"""
from functools import lru_cache

import numpy as np

#: Consecutive frames beyond `gate` after which the hand is taken to rest elsewhere.
PERSISTENT_JUMP = 4
#: Log Bayes factor that must already hold one frame before the onset is accepted.
PREVIOUS_EVIDENCE = 2.0


@lru_cache(maxsize=64)
def onset_fits(frames, max_lag, correlation):
    """The reach fits over a window of `frames` frames, as fixed linear filters.

    Returns lags (L,), weights (L, frames) that give the displacement at the newest
    frame of a reach that began `lag` frames before it, and the variance (L,) of that
    estimate in units of the noise variance. Cached: the same for every detector.
    """
    index = np.arange(frames)
    precision = np.linalg.inv(correlation ** np.abs(index[:, None] - index[None, :]))
    lags = np.arange(1, min(max_lag, frames - 1) + 1)
    weights = np.empty((len(lags), frames))
    variances = np.empty(len(lags))
    for i, lag in enumerate(lags):
        since = np.clip(index - (frames - 1 - lag), 0, None)
        design = np.stack([np.ones(frames), (since / lag) ** 3], axis=1)
        covariance = np.linalg.inv(design.T @ precision @ design)
        weights[i] = (covariance @ design.T @ precision)[1]
        variances[i] = covariance[1, 1]
    for array in (lags, weights, variances):
        array.flags.writeable = False
    return lags, weights, variances


class MotionOnsetDetector:
    """Sequential test for the start of a reach on a noisy tracked hand (30 fps frames).

    distance: the fitted displacement must also exceed this (m).
    noise, correlation: per-axis standard deviation (m) and frame-to-frame correlation
        of the tracked hand at rest.
    reach_growth: a typical reach has moved reach_growth * L^3 (m) L frames after its
        onset; 1e-4 is a 0.5 m minimum-jerk reach over 1.2 s.
    threshold: log Bayes factor at which the reach counts as started.
    window: frames in the fit; max_lag: the oldest onset considered, in frames back.
    gate: a frame this far (m) from the recent frames is a tracking glitch.
    """

    def __init__(self, distance=0.03, noise=0.01, correlation=0.6, reach_growth=1e-4,
                 threshold=9.0, window=20, max_lag=15, gate=0.1):
        if not (distance >= 0 and noise > 0 and 0 <= correlation < 1 and reach_growth > 0
                and gate > 0 and np.isfinite([distance, threshold]).all()):
            raise ValueError('onset detector: distance >= 0, noise > 0, 0 <= correlation < 1, '
                             'reach_growth > 0, gate > 0 and a finite threshold are required')
        if not 1 <= max_lag < window:
            raise ValueError(f'onset detector: 1 <= max_lag < window is required, got '
                             f'max_lag {max_lag}, window {window}')
        self.distance = float(distance)
        self.threshold = float(threshold)
        self.gate = float(gate)
        self.window = int(window)
        # Per window length (the first frames after a reset count too): log Bayes factor
        # of each lag = offset + gain * |displacement|^2.
        self._fits = {}
        for frames in range(2, self.window + 1):
            lags, weights, variances = onset_fits(frames, int(max_lag), float(correlation))
            prior = (reach_growth * lags.astype(float) ** 3 / noise) ** 2
            offset = -1.5 * np.log1p(prior / variances)
            gain = 0.5 * prior / (prior + variances) / (variances * noise ** 2)
            self._fits[frames] = (lags, weights, offset, gain)
        self.reset()

    def reset(self):
        self.onset_time = None
        self._positions = np.zeros((self.window, 3))
        self._times = np.zeros(self.window)
        self._count = 0
        self._jumped = 0
        self._previous = -np.inf

    @property
    def started(self):
        return self.onset_time is not None

    def update(self, time, hand):
        """Feed one tracked hand position; returns the onset time once found (else None)."""
        if self.onset_time is not None:
            return self.onset_time
        hand = np.asarray(hand, dtype=float)
        if hand.shape != (3,) or not np.isfinite(hand).all():
            return None
        self._add(time, self._screened(hand))
        if self._count < 2:
            return None
        lags, weights, offset, gain = self._fits[self._count]
        displacement = weights @ self._positions[-self._count:]
        squared = np.einsum('ij,ij->i', displacement, displacement)
        log_factor = offset + gain * squared
        top = float(log_factor.max())
        posterior = np.exp(log_factor - top)
        score = top + float(np.log(posterior.mean()))
        previous, self._previous = self._previous, score
        if (score > self.threshold and previous > PREVIOUS_EVIDENCE
                and squared[int(np.argmax(log_factor))] > self.distance ** 2):
            lag = lags[np.searchsorted(np.cumsum(posterior), 0.5 * posterior.sum())]
            self.onset_time = float(self._times[-1 - lag])
        return self.onset_time

    def _screened(self, hand):
        """The frame, or the recent frames' median in place of a tracking glitch."""
        if not self._count:
            return hand
        recent = self._positions[-1].copy()
        if self._count >= 3:   # per-axis median of the last three frames
            a, b, c = self._positions[-3:]
            recent = np.maximum(np.minimum(a, b), np.minimum(np.maximum(a, b), c))
        if np.linalg.norm(hand - recent) <= self.gate:
            self._jumped = 0
            return hand
        self._jumped += 1
        if self._jumped < PERSISTENT_JUMP:
            return recent
        self._count = self._jumped = 0    # the hand rests elsewhere now
        self._previous = -np.inf
        return hand

    def _add(self, time, hand):
        self._positions[:-1] = self._positions[1:]
        self._positions[-1] = hand
        self._times[:-1] = self._times[1:]
        self._times[-1] = time
        self._count = min(self._count + 1, self.window)


class KnownOnset:
    """An onset "detector" told the onset beforehand: `handshake evaluate --known-onset`
    takes detection out of the loop, to show how late the robot would start with none."""

    def __init__(self, onset_time):
        self.known_time = float(onset_time)
        self.reset()

    def reset(self):
        self.onset_time = None

    @property
    def started(self):
        return self.onset_time is not None

    def update(self, time, hand):
        if self.onset_time is None and time >= self.known_time:
            self.onset_time = self.known_time
        return self.onset_time
