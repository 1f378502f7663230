"""When did the partner's hand start to move? The robot starts its reach then.

Tracked hands are noisy (the synthetic Kinect about 1 cm per frame and axis, correlated
from frame to frame, see handshake_ros/synth/kinect_sensor.py; real trackers anything
from a smoothed fraction of a millimetre to centimetres, with glitches and dropouts)
and a reach starts slowly: a minimum-jerk hand has moved about 1 cm 0.15 s after its
onset. A radius around the rest position must be wide to stay clear of the noise and
fires late; a frame-to-frame speed fires on noise. This detector asks every frame how
much better the recent frames are explained by "the hand rested, then a reach began L
frames ago" than by "the hand rests", for all recent L at once:

* a reach's start is a displacement growing with the cube of the time since its onset
  (the start of a minimum-jerk profile), in one direction, whatever it is; the rest is
  an unknown constant. The fit is generalised least squares under AR(1) noise, so
  every frame counts for what it adds, and the rest is estimated with it;
* the noise is the tracker's own, estimated online per axis from the partner's resting
  frames (control/tracker_noise.py: robust, with a floor and a ceiling; `noise` is the
  prior until enough frames are seen), so the same test works on any tracker;
* the evidence is the Bayes factor of that model with a Gaussian prior on how far a
  reach gets in L frames (`reach_growth` * L^3), averaged over L. The prior is what
  keeps a one-frame glitch (a reach cannot get far in a frame) and body sway (a reach
  of many frames gets farther than a few millimetres) from looking like a reach;
* the reach counts as started once the log Bayes factor passes `threshold` and already
  favoured a reach one frame earlier: evidence of a real reach builds up over frames;
* the onset is the median of the posterior over L: dated from all frames of the reach
  rather than from one noisy threshold crossing (about a frame late on average).

Glitches and dropouts (NaN hands, missing frames) go through control/glitch_screen.py
first: a jump that comes back within three frames is dropped, gaps are filled in, so
neither starts a reach nor blocks one. `distance` is an absolute floor on the fitted
displacement (the test itself is relative to the noise). Given the partner's joints,
a hand held out and still starts the reach even without an onset
(control/held_out_hand.py; `cause` tells which fired). The onset is then the frame
the rule held: the reach the test missed is over, the robot's starts now.
handshake_ros/benchmarks/onset_detection.py measures delay, dating and false starts.
"""
from functools import lru_cache

import numpy as np

from handshake_ros.control.glitch_screen import GlitchScreen
from handshake_ros.control.held_out_hand import HeldOutHand
from handshake_ros.control.tracker_noise import TrackerNoise

#: Log Bayes factor that must already hold one frame before the onset is accepted.
PREVIOUS_EVIDENCE = 2.0
#: A jump beyond this many times the noise (norm of the per-axis sigma) per frame is a
#: possible glitch, where that is more than `gate`: 3 is beyond 99.99 % of the
#: frame-to-frame steps of the AR(1) noise the test assumes.
GATE_SIGMAS = 3.0
#: Each axis of a frame-to-frame step counts at most this many standard deviations of
#: the steps of the AR(1) noise (beyond 99.99 % of them): a noise burst that persists
#: for a few frames cannot pass for a reach, and a reach's first frames, slow by
#: nature, are not touched.
STEP_CLIP = 4.0
#: What started the reach (`MotionOnsetDetector.cause`).
MOTION, HELD_OUT, KNOWN = 'motion', 'held_out', 'known'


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
    """Sequential test for the start of a reach on a noisy tracked hand (see the module).

    distance: the fitted displacement must also exceed this (m).
    noise, correlation: per-axis standard deviation (m) of the tracked hand at rest
        assumed until it has been estimated, and the frame-to-frame correlation of the
        noise model.
    reach_growth: a typical reach has moved reach_growth * L^3 (m) L frames after its
        onset; 1e-4 is a 0.5 m minimum-jerk reach over 1.2 s.
    threshold: log Bayes factor at which the reach counts as started.
    window: frames in the fit; max_lag: the oldest onset considered, in frames back.
    gate: a frame this far (m) per frame from the last one is held back as a possible
        glitch (or GATE_SIGMAS times the noise, if more); 0.1 m in 1/30 s is 3 m/s,
        faster than a hand moves in a reach.
    adaptive_noise: estimate the noise from the resting hand (False keeps `noise`).
    held_out: start on a hand held out (given joints); True for the default rule, or a
        HeldOutHand, or False.
    period: the frame period (s) of the tracker.
    """

    def __init__(self, distance=0.03, noise=0.01, correlation=0.6, reach_growth=1e-4,
                 threshold=9.0, window=20, max_lag=15, gate=0.1, adaptive_noise=True,
                 held_out=True, period=1 / 30.0):
        if not (distance >= 0 and noise > 0 and 0 <= correlation < 1 and reach_growth > 0
                and gate > 0 and period > 0 and np.isfinite([distance, threshold]).all()):
            raise ValueError('onset detector: distance >= 0, noise > 0, 0 <= correlation < 1, '
                             'reach_growth > 0, gate > 0, period > 0 and a finite threshold '
                             'are required')
        if not 1 <= max_lag < window:
            raise ValueError(f'onset detector: 1 <= max_lag < window is required, got '
                             f'max_lag {max_lag}, window {window}')
        self.distance = float(distance)
        self.threshold = float(threshold)
        self.gate = float(gate)
        self.window = int(window)
        self.adaptive_noise = bool(adaptive_noise)
        self._noise = TrackerNoise(noise, correlation)
        self._step_sigma = np.sqrt(2 * (1 - correlation))   # of a step, in noise units
        self._screen = GlitchScreen(gate, period)
        self.held_out = HeldOutHand() if held_out is True else (held_out or None)
        # Per window length (the first frames after a restart count too): the lags, the
        # filters giving each lag's displacement, its variance in units of the noise
        # variance, and the prior variance of a reach's displacement.
        self._fits = {}
        for frames in range(2, self.window + 1):
            lags, weights, variances = onset_fits(frames, int(max_lag), float(correlation))
            prior = (reach_growth * lags.astype(float) ** 3) ** 2
            self._fits[frames] = (lags, weights, variances[:, None], prior[:, None])
        self.reset()

    def reset(self):
        self.onset_time = None
        self.cause = None
        self._positions = np.zeros((self.window, 3))
        self._times = np.zeros(self.window)
        self._count = 0
        self._previous = -np.inf
        self._evidence_key = None
        self._noise.reset()
        self._screen.reset()
        if self.held_out is not None:
            self.held_out.reset()

    @property
    def started(self):
        return self.onset_time is not None

    @property
    def noise(self):
        """The per-axis noise (m) the test assumes now."""
        return self._noise.sigma if self.adaptive_noise else self._noise.prior.copy()

    def update(self, time, hand, joints=None):
        """Feed one tracked hand position (NaN while lost) and, for the held-out rule, the
        partner's (15, 3) joints in the robot base frame; returns the onset time once
        found (else None)."""
        if self.onset_time is not None:
            return self.onset_time
        hand = np.asarray(hand, dtype=float)
        if hand.shape != (3,):
            return None
        noise = self.noise
        frames, restart = self._screen.feed(time, hand, GATE_SIGMAS * np.linalg.norm(noise))
        if restart:    # the hand is somewhere else now: a new rest
            self._count, self._previous = 0, -np.inf
            self._noise.gap()
        for frame_time, position, measured in frames:
            if self._count:    # a step beyond what noise makes counts only that far
                step = STEP_CLIP * self._step_sigma * self.noise
                position = self._positions[-1] + np.clip(position - self._positions[-1],
                                                         -step, step)
            self._add(frame_time, position)
            onset = self._test(self.noise)
            self._noise.add(position, measured)
            if onset is not None:
                self.onset_time, self.cause = onset, MOTION
                return self.onset_time
        if joints is not None and self.held_out is not None and \
                self.held_out.update(time, joints, noise):
            self.onset_time, self.cause = float(time), HELD_OUT
        return self.onset_time

    def _test(self, noise):
        """The back-dated onset if the newest frames show a reach's start, else None."""
        if self._count < 2:
            return None
        lags, weights, offset, gain = self._evidence(noise)
        displacement = weights @ self._positions[-self._count:]
        log_factor = offset + (gain * displacement ** 2).sum(axis=1)
        top = float(log_factor.max())
        posterior = np.exp(log_factor - top)
        score = top + float(np.log(posterior.mean()))
        previous, self._previous = self._previous, score
        best = int(np.argmax(log_factor))
        if (score > self.threshold and previous > PREVIOUS_EVIDENCE
                and displacement[best] @ displacement[best] > self.distance ** 2):
            lag = lags[np.searchsorted(np.cumsum(posterior), 0.5 * posterior.sum())]
            return float(self._times[-1 - lag])
        return None

    def _evidence(self, noise):
        """Lags, filters and the log Bayes factor of each lag as offset + gain * d^2 (per
        axis), for the current window length and noise (cached: both rarely change)."""
        key = (self._count, self._noise.version if self.adaptive_noise else 0)
        if self._evidence_key != key:
            lags, weights, variances, prior = self._fits[self._count]
            variance = variances * noise ** 2                      # (L, 3)
            offset = -0.5 * np.log1p(prior / variance).sum(axis=1)
            gain = 0.5 * prior / (variance * (prior + variance))
            self._evidence_key, self._evidence_value = key, (lags, weights, offset, gain)
        return self._evidence_value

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
        self.cause = None

    @property
    def started(self):
        return self.onset_time is not None

    def update(self, time, hand, joints=None):
        if self.onset_time is None and time >= self.known_time:
            self.onset_time, self.cause = self.known_time, KNOWN
        return self.onset_time
