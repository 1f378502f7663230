"""A hand held out is answered: the partner's extended, still right hand starts the reach.

The onset test looks for the start of a motion. A partner whose reach it missed (a
tracker too noisy, a reach made before the robot looked, a dropout at the wrong
moment) would be left standing with a hand out, the worst thing this package can do.
This rule looks at the posture instead, in terms of the partner's own body so that it
holds for any height and any camera. Joints are the 15 upper-body joints in the robot
base frame (z up, the robot at the origin); A is the arm's length, shoulder to elbow to
wrist to hand, measured on the partner. On the per-axis median of the last
`block` frames (one glitch frame does not move it):
* ahead: the hand is at least `ahead` * A in front of the right shoulder, along the
  horizontal direction from the partner's SpineShoulder towards the robot. A hanging
  arm, even relaxed with the elbow a little bent, keeps the hand within about a third
  of A of the shoulder's vertical (shoulder flexed 5-15 degrees, elbow 10-25: 0.2-0.3
  A); a hand offered to shake is half its arm or more out front, the elbow opened and
  the upper arm raised (a forearm held level from a shoulder flexed 20-30 degrees puts
  it 0.6-0.8 A ahead). 0.5 lies between; the synthetic generator's resting hands
  (0.14-0.38 A) and those of the NuiSI recordings stay below it (checked, not tuned);
* raised: the hand is at most `lowest` * A below the shoulder, so above the height of
  a hanging arm's hand (0.9-1.0 A below), and at most `highest` * A above it: hands
  meet for a handshake below the shoulder; one raised higher waves or high-fives;
* still: the median of the last `block` frames is within `still_distance` (0.03 m in
  0.2 s: 0.15 m/s, a tenth of a reach's peak speed) of that of the `block` frames
  before, plus STILL_NOISE times the tracker's noise (the hand's per-axis noise, norm):
  what two medians of a still hand differ by at most, at the noise the onset test
  estimated.
"""
from collections import deque

import numpy as np

from handshake_ros.core.column_median import column_median
from handshake_ros.core.kinect_joints import UPPER

_JOINTS = [UPPER[n] for n in ('ShoulderRight', 'ElbowRight', 'WristRight', 'HandRight',
                              'SpineShoulder')]
#: The per-axis medians of two blocks of 6 frames of a still hand under AR(1) noise
#: (rho 0.6) differ by less than 2.2 times the norm of the per-axis sigma in 999 of 1000
#: pairs (simulated); 2.5 leaves room for noise a little above the estimate.
STILL_NOISE = 2.5
#: A frame further than this (s) after the previous one starts the blocks again.
MAX_GAP_S = 0.2
#: Arms shorter than this (m) are taken for a tracking failure, not for a person.
MIN_ARM_M = 0.3
#: The pre-check passes a frame whose hand is out by the rule's distance less this (m):
#: the block medians are never that far from one frame of a hand that is still.
NEAR_M = 0.1


class HeldOutHand:
    """The held-out-hand rule (module docstring); `update` says when it holds."""

    def __init__(self, ahead=0.5, lowest=-0.8, highest=0.25, still_distance=0.03, block=6):
        if not (ahead > 0 and lowest < highest and still_distance > 0 and block >= 1):
            raise ValueError(f'held-out hand: ahead > 0, lowest < highest, still_distance > 0 '
                             f'and block >= 1 are required, got ahead {ahead}, lowest '
                             f'{lowest}, highest {highest}, still_distance {still_distance}, '
                             f'block {block}')
        self.ahead, self.lowest, self.highest = float(ahead), float(lowest), float(highest)
        self.still_distance, self.block = float(still_distance), int(block)
        self.reset()

    def reset(self):
        self._frames = deque(maxlen=2 * self.block)
        self._last_time = None

    def _near(self, used):
        """Cheap pre-check on the newest frame: is the hand anywhere near held out? (The
        rule itself, on block medians, costs more; arms hanging never get to it.)"""
        shoulder, elbow, wrist, hand, spine = used
        arm = (np.linalg.norm(elbow - shoulder) + np.linalg.norm(wrist - elbow)
               + np.linalg.norm(hand - wrist))
        towards = -spine[:2]
        norm = np.hypot(*towards)
        return bool(norm > 0 and (hand - shoulder)[:2] @ towards / norm
                    >= self.ahead * arm - NEAR_M)

    def update(self, time, joints, noise=0.01):
        """One frame of (15, 3) joints; True once the hand is held out (module docstring).

        noise: the hand's per-axis noise (m), scalar or (3,)."""
        joints = np.asarray(joints, dtype=float)
        if joints.shape != (len(UPPER), 3):
            raise ValueError(f'held-out hand: expected ({len(UPPER)}, 3) joints, got '
                             f'{joints.shape}')
        used = joints[_JOINTS]
        if not np.isfinite(used).all():
            return False
        if self._last_time is not None and not 0 < time - self._last_time <= MAX_GAP_S:
            self._frames.clear()
        self._last_time = time
        self._frames.append(used)
        if len(self._frames) < 2 * self.block or not self._near(used):
            return False
        frames = np.array(self._frames)
        before = column_median(frames[:self.block])
        shoulder, elbow, wrist, hand, spine = column_median(frames[self.block:])
        arm = (np.linalg.norm(elbow - shoulder) + np.linalg.norm(wrist - elbow)
               + np.linalg.norm(hand - wrist))
        towards = -spine[:2]
        if arm < MIN_ARM_M or np.linalg.norm(towards) < 1e-6:
            return False
        towards = towards / np.linalg.norm(towards)
        ahead = (hand - shoulder)[:2] @ towards
        height = hand[2] - shoulder[2]
        noise = np.linalg.norm(np.broadcast_to(np.asarray(noise, dtype=float), (3,)))
        still = np.linalg.norm(hand - before[3]) <= self.still_distance + STILL_NOISE * noise
        return bool(ahead >= self.ahead * arm and self.lowest * arm <= height <= self.highest * arm
                    and still)
