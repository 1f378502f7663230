"""When did the partner's hand start to move? The robot starts its reach then.

Kinect hands are noisy (about 1 cm per frame), so a raw frame-to-frame speed would
trigger on noise. The detector compares the mean of the last few frames with the
mean of the resting hand before them and fires when the hand has left its rest by
more than `distance` for `confirm` frames in a row. The onset time is then set back to
the last frame whose displacement was still within the noise (a third of `distance`):
the phase of the reach counts from when the hand really started to move.
"""
from collections import deque

import numpy as np


class MotionOnsetDetector:
    def __init__(self, distance=0.03, window=3, rest_frames=5, confirm=2):
        if distance <= 0 or window < 1 or rest_frames < 1 or confirm < 1:
            raise ValueError('onset detector: distance > 0 and window, rest_frames, '
                             'confirm >= 1 are required')
        self.distance = float(distance)
        self.window = int(window)
        self.rest_frames = int(rest_frames)
        self.confirm = int(confirm)
        self.reset()

    def reset(self):
        self.onset_time = None
        self._rest = None
        self._rest_count = 0
        self._recent = deque(maxlen=self.window)
        self._history = deque(maxlen=90)   # (time, displacement) of recent frames
        self._above = []

    @property
    def started(self):
        return self.onset_time is not None

    def update(self, time, hand):
        """Feed one tracked hand position; returns the onset time once found (else None)."""
        if self.onset_time is not None:
            return self.onset_time
        hand = np.asarray(hand, dtype=float)
        self._recent.append(hand)
        if self._rest is None:
            self._rest = hand.copy()
            self._rest_count = 1
            return None
        current = np.mean(self._recent, axis=0)
        displacement = float(np.linalg.norm(current - self._rest))
        self._history.append((time, displacement))
        if displacement > self.distance:
            self._above.append(time)
            if len(self._above) >= self.confirm:
                self.onset_time = self._back_dated(self._above[0])
        else:
            self._above = []
            # Still at rest: refine the rest estimate (a running mean, capped).
            count = min(self._rest_count + 1, self.rest_frames)
            self._rest += (hand - self._rest) / count
            self._rest_count = count
        return self.onset_time

    def _back_dated(self, first_above):
        """Time of the last frame before `first_above` still within the noise."""
        quiet = self.distance / 3.0
        onset = first_above
        for time, displacement in reversed(self._history):
            if time < first_above:
                onset = time
                if displacement <= quiet:
                    break
        return onset
