"""The partner's final hand, predicted frame by frame from a live skeleton stream.

Training sequences start at the partner's motion onset in the partner's own body frame
(DESIGN.md section 8), so live prediction does the same: frames are buffered until the
onset detector fires, the body frame is estimated from the frames up to the onset (the
partner still standing), the LSTM catches up on the buffered frames from the
(back-dated) onset and then takes one O(1) step per frame. Before the onset the
prediction is the tracked hand itself. When the reach was started by a hand held out
(control/held_out_hand.py) the partner's own reach is over and the LSTM, which learnt
reaches from their start, has nothing to predict: the hand is where it will be, so the
tracked hand is the prediction for the rest of that interaction. A frame with joints
missing (NaN) is neither buffered nor given to the LSTM, whose state it would poison;
the last prediction stands in for it, and the LSTM's next step is told how many frame
periods the hand's step spans.
"""
from collections import deque

import numpy as np

from handshake_ros.control.motion_onset import HELD_OUT, MotionOnsetDetector
from handshake_ros.control.target_blending import blend_target
from handshake_ros.core.body_frame import estimate_body_frame
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.learning.hand_predictor import OnlineHandPredictor

HAND = UPPER['HandRight']
#: Frames kept before the onset: enough to back-date it and estimate the body frame.
BUFFER_FRAMES = 60
#: The frame period of the recordings the LSTM learnt from (NTU's Kinect v2, 30 Hz).
TRAINING_FRAME_PERIOD_S = 1.0 / 30.0
MIN_ELAPSED_FRAMES = 0.25


class LivePrediction:
    """held_out_start: a hand held out starts the reach even without an onset."""

    def __init__(self, model, alpha, tau, onset_distance, held_out_start=True):
        self._lstm = OnlineHandPredictor(model)
        self.alpha, self.tau = float(alpha), float(tau)
        self.onset = MotionOnsetDetector(distance=onset_distance, held_out=held_out_start)
        self.reset()

    def reset(self):
        self.onset.reset()
        self._lstm.reset()
        self._buffer = deque(maxlen=BUFFER_FRAMES)
        self._frame = None
        self._predicted = None
        self._last_stamp = None

    @property
    def onset_time(self):
        return self.onset.onset_time

    def step(self, stamp, joints):
        """(15, 3) joints in the robot base frame -> (predicted final hand, target)."""
        joints = np.asarray(joints, dtype=float)
        tracked = joints[HAND]
        complete = bool(np.isfinite(joints).all())
        if not self.onset.started:
            if complete:
                self._buffer.append((stamp, joints))
            onset = self.onset.update(stamp, tracked, joints)
            if onset is None:
                return tracked.copy(), tracked.copy()
            if self.onset.cause == HELD_OUT:
                self._buffer.clear()
                self._predicted = tracked.copy()
            else:
                self._start_lstm(onset, joints)
        elif complete:
            self._predicted = (tracked.copy() if self._frame is None    # held out
                               else self._lstm_step(stamp, joints))
        predicted = self._predicted.copy()
        target = blend_target(predicted, tracked, stamp - self.onset.onset_time,
                              self.alpha, self.tau)
        return predicted, target

    def _start_lstm(self, onset, joints):
        """Body frame from the frames up to the onset; the LSTM catches up from it."""
        frames = list(self._buffer) or [(onset, joints)]
        standing = [j for t, j in frames if t <= onset] or [frames[0][1]]
        self._frame = estimate_body_frame(np.array(standing[-10:]))
        predicted = None
        for t, frame_joints in frames:
            if t >= onset:
                predicted = self._lstm_body_step(t, frame_joints)
        self._buffer.clear()
        # Only the newest prediction is used: back in the base frame once.
        self._predicted = (joints[HAND].copy() if predicted is None   # every frame since
                           else self._frame.from_body(predicted))     # had joints missing

    def _lstm_step(self, stamp, joints):
        return self._frame.from_body(self._lstm_body_step(stamp, joints))

    def _lstm_body_step(self, stamp, joints):
        """The LSTM's step on one frame: its prediction in the partner's body frame."""
        elapsed = (1.0 if self._last_stamp is None
                   else (stamp - self._last_stamp) / TRAINING_FRAME_PERIOD_S)
        if not elapsed > 0:     # a repeated stamp, or one that went back: say one period
            elapsed = 1.0
        # A camera faster than 4x the training rate is taken as 4x (a bounded step).
        elapsed = max(elapsed, MIN_ELAPSED_FRAMES)
        self._last_stamp = stamp
        return self._lstm.step(self._frame.to_body(joints), elapsed)
