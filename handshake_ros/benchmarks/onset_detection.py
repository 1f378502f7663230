"""Motion onset detectors on Kinect-like hands: how late, how well dated, how many false starts.

Inputs are the synthetic generator's (handshake_ros/synth): a person idles with body
sway, then reaches; the hand goes through the Kinect noise model. Per detector setting:

* delay: frames from the true onset to the frame the detector fires, with the idle
  lead-in before the reach (as live) and from a cold start one frame after the onset
  (as `handshake evaluate`, whose episodes start at the extracted onset);
* dating: the back-dated onset minus the true onset (frames; the controller's phase
  counts from it, so early is worse than late);
* miss: reaches without a detection before contact, or with one during the idle lead-in;
* false starts: share of 3 s stretches of a resting hand that fire, with the modelled
  noise, with 1.5 times that noise, and with one glitch frame of 8 cm.

A bound puts the delays in proportion: a test that knew the rest position, the onset
and the whole noise-free path would still need the matched-filter signal-to-noise
ratio of the reach to reach BOUND_Z before firing at a comparable false-start rate;
the same bound is given for the whole skeleton. A human reference comes last: how long
after the initiator's onset the hands of the initiator and of the human responder have
moved as far as the evaluation asks of the robot's hand to count it as started.
`--episodes FILE` measures the reaches of held-out episodes (the split of `handshake
train`) instead, each after a synthetic resting stretch at its first hand position.

Real trackers: raw Nuitrack streams (`--nuitrack FILE`, by default NuiSI's Rocket_p1/p2
of the development copy, skipped with a note where it is absent), each person filmed
by their own camera, taken as the robot's. Idle stretches come from an offline rule
that does not use the detector (IDLE_SPEED); each stretch is fed to the default
detector as live, reset after each fire: a fire inside it is a false start, the first
after it is the start of the repetition that follows, whose onset is the extraction's
rule (rise_start on the filtered hand speed). Reported beside the synthetic figures:
delay (live, and cold from the frame after the onset), repetitions fired, false
starts per hour of idle. About 5 minutes of CPU: `python -m
handshake_ros.benchmarks.onset_detection`.
"""
import argparse
from collections import deque
import dataclasses
import json
from pathlib import Path

import numpy as np
from scipy.ndimage import median_filter

from handshake_ros.control.motion_onset import HELD_OUT, MotionOnsetDetector
from handshake_ros.core.kinect_joints import (KINECT, NUM_KINECT_JOINTS, UPPER,
                                              UPPER_BODY_INDICES)
from handshake_ros.dataset.extraction import _velocity, ExtractionSettings, rise_start
from handshake_ros.evaluation.closed_loop import (responder_onset_delays, START_RADIUS,
                                                  summarise)
from handshake_ros.synth.anthropometry import sample_person
from handshake_ros.synth.handshake_scene import FPS, sample_scene, simulate_person
from handshake_ros.synth.kinect_sensor import joint_noise_sigma, sense

REST_FRAMES = 90          # 3 s of a resting hand
#: Where the development copy of NuiSI's raw Nuitrack streams lives (not shipped).
DEV_NUITRACK = Path(__file__).resolve().parents[2].parent / 'shared' / 'dev_data' / 'nuisi'
DEV_STREAMS = ('Rocket_p1.txt', 'Rocket_p2.txt')
#: Kinect camera axes (x to the sensor's left, y up, z out) to a robot base frame at the
#: camera (x forward, y left, z up): each NuiSI person is filmed by their own camera.
CAMERA_TO_ROBOT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
#: Offline idle rule (it does not use the detector): the filtered hand speed below
#: IDLE_SPEED, the hand hanging (at least HANGING arm lengths below the shoulder) and,
#: after heavier smoothing, within IDLE_RADIUS of the stretch's median, for at least
#: --idle-min-s seconds.
IDLE_SPEED = 0.1          # m/s, a tenth of a reach's peak speed
HANGING = 0.6
IDLE_RADIUS = 0.05        # m
IDLE_SMOOTHING = 15       # frames of the running median for the radius check
#: One-sided z of a false start per test at 0.1 % per 3 s (about 90 tests).
BOUND_Z = 4.24
NOISE_CORRELATION = 0.6   # the sensor model's AR(1) coefficient
NOISE_SIGMA = 0.01        # the sensor model's hand noise (m per axis)


class RadiusDetector:
    """The previous detector, for comparison: the mean of the last `window` frames leaves
    a running-mean rest by `distance` for `confirm` frames; back-dated to the last frame
    within a third of `distance`."""

    def __init__(self, distance=0.03, window=3, rest_frames=5, confirm=2):
        self.distance, self.window = float(distance), int(window)
        self.rest_frames, self.confirm = int(rest_frames), int(confirm)
        self.reset()

    def reset(self):
        self.onset_time, self._rest, self._rest_count = None, None, 0
        self._recent = deque(maxlen=self.window)
        self._history = deque(maxlen=90)
        self._above = []

    def update(self, time, hand):
        if self.onset_time is not None:
            return self.onset_time
        hand = np.asarray(hand, dtype=float)
        self._recent.append(hand)
        if self._rest is None:
            self._rest, self._rest_count = hand.copy(), 1
            return None
        displacement = float(np.linalg.norm(np.mean(self._recent, axis=0) - self._rest))
        self._history.append((time, displacement))
        if displacement > self.distance:
            self._above.append(time)
            if len(self._above) >= self.confirm:
                onset = self._above[0]
                for past, value in reversed(self._history):
                    if past < self._above[0]:
                        onset = past
                        if value <= self.distance / 3.0:
                            break
                self.onset_time = onset
        else:
            self._above = []
            count = min(self._rest_count + 1, self.rest_frames)
            self._rest += (hand - self._rest) / count
            self._rest_count = count
        return self.onset_time


@dataclasses.dataclass
class HandTrack:
    noisy: np.ndarray           # (T, 3) what the detector sees
    clean: np.ndarray = None    # (T, 3) noise-free, where known
    onset: int = None           # first frame of the reach (None: the hand rests)
    body: np.ndarray = None     # (T, 25, 3) the whole noise-free body, where known


def _person_scene(rng):
    people = [sample_person(rng, rng.uniform(1.5, 1.95)) for _ in range(2)]
    return sample_scene(rng, *people)


def _sensed_hand(rng, scene, frames):
    """Noise-free and sensed right hand and the noise-free body of the initiator over the
    first `frames` frames (world frame: the sensor noise is isotropic, the camera does
    not matter)."""
    world, gripping = simulate_person(scene.initiator, scene)
    sensed = sense(rng, world[:frames], gripping[:frames], body_id=1)
    hand = KINECT['HandRight']
    return world[:frames, hand], sensed.xyz[:, hand], world[:frames]


def synthetic_reaches(count, seed):
    """Reaches after the generator's idle lead-in (0.4-1 s), up to hand contact."""
    tracks = []
    for i in range(count):
        rng = np.random.default_rng([seed, 1, i])
        scene = _person_scene(rng)
        clean, noisy, body = _sensed_hand(rng, scene, scene.contact + 1)
        tracks.append(HandTrack(noisy, clean, scene.initiator.onset, body))
    return tracks


def synthetic_rests(count, seed, frames=REST_FRAMES):
    """Resting hands with body sway: the generator's scenes with the reach moved later."""
    tracks = []
    for i in range(count):
        rng = np.random.default_rng([seed, 2, i])
        scene = _person_scene(rng)
        shift = frames + 5 - scene.initiator.onset

        def later(plan):
            return dataclasses.replace(plan, onset=plan.onset + shift,
                                       retract_start=plan.retract_start + shift)

        scene = dataclasses.replace(scene, initiator=later(scene.initiator),
                                    responder=later(scene.responder),
                                    contact=scene.contact + shift, frames=scene.frames + shift)
        clean, noisy, _ = _sensed_hand(rng, scene, frames)
        tracks.append(HandTrack(noisy, clean))
    return tracks


def held_out_reaches(path, seed=0, lead_in=30, test_fraction=0.2):
    """The initiators' reaches of the held-out episodes, each after `lead_in` frames of a
    resting hand with the sensor's noise at its first position (the extracted onset)."""
    from handshake_ros.dataset.episode_store import load_episodes
    from handshake_ros.dataset.subject_split import split_by_performer

    data = load_episodes(path)
    _, test = split_by_performer(data.performers, test_fraction, seed)
    rng = np.random.default_rng([seed, 3])
    tracks = []
    for i in test:
        hand = data.episodes[i].joints[:, 0, UPPER['HandRight']]
        still = np.broadcast_to(hand[0], (lead_in, NUM_KINECT_JOINTS, 3))
        rest = sense(rng, still, np.zeros(lead_in, dtype=bool), body_id=1)
        tracks.append(HandTrack(np.concatenate([rest.xyz[:, KINECT['HandRight']], hand]),
                                onset=lead_in))
    return tracks


def human_start_delays(count, seed):
    """Seconds from the initiator's onset until a hand has moved START_RADIUS (the
    evaluation's rule for the robot's start), for the initiator's own hand and for the
    human responder's, on noise-free synthetic scenes: (initiator (N,), responder (N,))."""
    delays = []
    for i in range(count):
        rng = np.random.default_rng([seed, 1, i])
        scene = _person_scene(rng)
        onset, row = scene.initiator.onset, []
        for plan in scene.people:
            hand = simulate_person(plan, scene)[0][onset:, KINECT['HandRight']]
            moved = np.flatnonzero(np.linalg.norm(hand - hand[0], axis=1) > START_RADIUS)
            row.append((moved[0] if len(moved) else len(hand)) / FPS)
        delays.append(row)
    return tuple(np.array(delays).T)


def fire(detector, hand, start=0):
    """(frame it fires, back-dated onset frame) from feeding hand[start:], or (None, None)."""
    detector.reset()
    for k in range(start, len(hand)):
        onset = detector.update(k / FPS, hand[k])
        if onset is not None:
            return k, onset * FPS
    return None, None


def with_noise(track, factor):
    return track.clean + factor * (track.noisy - track.clean)


def with_glitch(track, rng, size=0.08):
    noisy = track.noisy.copy()
    direction = rng.standard_normal(3)
    noisy[int(rng.integers(20, len(noisy)))] += size * direction / np.linalg.norm(direction)
    return noisy


def measure(make, reaches, rests, robustness):
    """Delays, dating errors and false-start shares of one detector setting."""
    detector = make()
    delay, cold, error, missed = [], [], [], 0
    for track in reaches:
        frame, onset = fire(detector, track.noisy)
        if frame is None or frame < track.onset:
            missed += 1   # never fired during the reach, or fired while still idle
        else:
            delay.append(frame - track.onset)
            error.append(onset - track.onset)
        frame, _ = fire(detector, track.noisy, track.onset + 1)
        if frame is not None:
            cold.append(frame - track.onset)
    rng = np.random.default_rng(0)
    shares = [np.mean([fire(detector, t.noisy)[0] is not None for t in rests]),
              np.mean([fire(detector, with_noise(t, 1.5))[0] is not None for t in robustness]),
              np.mean([fire(detector, with_glitch(t, rng))[0] is not None for t in robustness])]
    return {'delay': np.array(delay), 'cold': np.array(cold), 'error': np.rint(error),
            'missed': missed, 'false_starts': shares}


def clairvoyant_frames(track, joints=None, z=BOUND_Z):
    """Frames after the onset until the noise-free displacement's matched-filter SNR
    under the AR(1) sensor noise reaches z (a lower bound on any detector's delay).

    joints: Kinect joint indices whose motion the test may use, each with the sensor
    model's own noise (independent between joints, as modelled: on a real Kinect the
    joints of one hand share much of their error, so the bound is then optimistic);
    None is the right hand alone."""
    if joints is None:
        paths, sigmas = track.clean[:, None], np.array([NOISE_SIGMA])
    elif track.body is None:
        raise ValueError('clairvoyant_frames: this track has no noise-free body')
    else:
        paths, sigmas = track.body[:, list(joints)], joint_noise_sigma()[list(joints)]
    path = (paths[track.onset:] - paths[track.onset]) / sigmas[None, :, None]
    index = np.arange(len(path))
    precision = np.linalg.inv(NOISE_CORRELATION ** np.abs(index[:, None] - index[None, :]))
    for k in range(1, len(path)):
        segment = path[:k + 1]
        snr2 = np.einsum('iwa,ij,jwa->', segment, precision[:k + 1, :k + 1], segment)
        if snr2 >= z ** 2:
            return k
    return len(path)


DEFAULT = 'bayes default (9)'
SETTINGS = (
    ('radius 2 cm', lambda: RadiusDetector(distance=0.02)),
    ('radius 3 cm (previous)', lambda: RadiusDetector(distance=0.03)),
    ('radius 4 cm', lambda: RadiusDetector(distance=0.04)),
    ('bayes threshold 6', lambda: MotionOnsetDetector(threshold=6.0)),
    ('bayes fixed noise', lambda: MotionOnsetDetector(adaptive_noise=False, held_out=False)),
    (DEFAULT, MotionOnsetDetector),
    ('bayes threshold 12', lambda: MotionOnsetDetector(threshold=12.0)),
    ('bayes growth 5e-5', lambda: MotionOnsetDetector(reach_growth=5e-5)),
    ('bayes growth 2e-4', lambda: MotionOnsetDetector(reach_growth=2e-4)),
    ('bayes window 30', lambda: MotionOnsetDetector(window=30, max_lag=20)),
)


def _pct(values, q):
    return float(np.percentile(values, q)) if len(values) else float('nan')


def table(reaches, rests, robustness, settings=SETTINGS, measures=None):
    """The printed table, a row per setting; `measures` (a dict) collects each row's
    measurements by name."""
    lines = [f'{"detector":23s} {"delay frames":>16s} {"delay s":>10s} {"cold frames":>11s} '
             f'{"onset err":>11s} {"early":>5s} {"miss":>4s} {"false starts %":>18s}',
             f'{"":23s} {"mean  med  p95":>16s} {"med  p95":>10s} {"med  p95":>11s} '
             f'{"med p5..p95":>11s} {"<-1 %":>5s} {"":>4s} {"rest  x1.5 glitch":>18s}']
    for name, make in settings:
        m = measure(make, reaches, rests, robustness)
        if measures is not None:
            measures[name] = m
        d, c, e = m['delay'], m['cold'], m['error']
        early = 100.0 * float(np.mean(e < -1)) if len(e) else float('nan')
        rest, noisier, glitch = (100.0 * s for s in m['false_starts'])
        lines.append(
            f'{name:23s} {np.mean(d):5.2f} {_pct(d, 50):4.0f} {_pct(d, 95):5.1f} '
            f'{_pct(d, 50) / FPS:4.2f} {_pct(d, 95) / FPS:5.2f} '
            f'{_pct(c, 50):5.0f} {_pct(c, 95):5.1f} '
            f'{_pct(e, 50):4.0f} {_pct(e, 5):3.0f}..{_pct(e, 95):<2.0f} {early:5.1f} '
            f'{m["missed"]:4d} {rest:5.2f} {noisier:5.1f} {glitch:5.1f}')
    return lines


def per_hour(count, seconds):
    return float(count) / (seconds / 3600.0) if seconds > 0 else float('nan')


def _stats(values, fps=None):
    values = np.asarray(values, dtype=float)
    if not len(values):
        return {'count': 0}
    out = {'count': int(len(values)), 'median': float(np.median(values)),
           'mean': float(np.mean(values)), 'p95': float(np.percentile(values, 95)),
           'max': float(np.max(values))}
    return out


def synthetic_summary(m, reaches, rests, robustness):
    """A detector's `measure` on the synthetic reaches and resting stretches, for JSON."""
    idle_s = len(rests) * REST_FRAMES / FPS
    robust_s = len(robustness) * REST_FRAMES / FPS
    rest, noisier, glitch = m['false_starts']
    return {'reaches': len(reaches), 'delay_frames': _stats(m['delay']),
            'delay_s': _stats(m['delay'] / FPS), 'cold_delay_frames': _stats(m['cold']),
            'missed': int(m['missed']), 'fired': len(reaches) - int(m['missed']),
            'idle_s': idle_s, 'false_starts': int(round(rest * len(rests))),
            'false_starts_per_hour': per_hour(rest * len(rests), idle_s),
            'noisier_false_starts_per_hour': per_hour(noisier * len(robustness), robust_s),
            'glitch_false_starts_per_hour': per_hour(glitch * len(robustness), robust_s)}


@dataclasses.dataclass
class RealStream:
    """One person of a recording, as the nodes would see them: the 15 joints in a robot
    base frame at the camera, NaN while untracked."""

    source: str
    times: np.ndarray    # (T,) s from the first frame
    joints: np.ndarray   # (T, 15, 3)

    @property
    def hand(self):
        return self.joints[:, UPPER['HandRight']]


def nuitrack_stream(path):
    """A raw Nuitrack text stream (dataset/nuitrack_text.py) as a RealStream."""
    from handshake_ros.dataset.nuitrack_text import nuitrack_upper_body, read_nuitrack_text

    stream = read_nuitrack_text(path)
    joints = nuitrack_upper_body(stream.joints) @ CAMERA_TO_ROBOT.T
    return RealStream(str(path), stream.times - stream.times[0], joints)


def _filled(points):
    """NaN frames take the nearest tracked frame, so that filters see none."""
    tracked = np.flatnonzero(np.isfinite(points).all(axis=1))
    if not len(tracked):
        raise ValueError('no tracked frame')
    nearest = tracked[np.clip(np.searchsorted(tracked, np.arange(len(points))), 0,
                              len(tracked) - 1)]
    return points[nearest]


def hand_speed(stream, fps):
    """The extraction's filtered hand speed (m/s), the signal its onset rule reads."""
    settings = ExtractionSettings().at_rate(fps)
    return np.linalg.norm(_velocity(_filled(stream.hand), settings), axis=1)


def idle_stretches(stream, fps, min_seconds):
    """[(start, stop)) frame ranges of the offline idle rule (see IDLE_SPEED)."""
    hand = stream.hand
    tracked = np.isfinite(stream.joints).all(axis=(1, 2))
    speed = hand_speed(stream, fps)
    u = UPPER
    arm = (np.linalg.norm(stream.joints[:, u['ElbowRight']] - stream.joints[:, u['ShoulderRight']],
                          axis=1)
           + np.linalg.norm(stream.joints[:, u['WristRight']] - stream.joints[:, u['ElbowRight']],
                            axis=1)
           + np.linalg.norm(hand - stream.joints[:, u['WristRight']], axis=1))
    with np.errstate(invalid='ignore'):
        hanging = stream.joints[:, u['ShoulderRight'], 2] - hand[:, 2] >= HANGING * arm
        quiet = tracked & hanging & (speed < IDLE_SPEED)
    smooth = median_filter(_filled(hand), size=(IDLE_SMOOTHING, 1), mode='nearest')
    stretches, k = [], 0
    while k < len(quiet):
        if not quiet[k]:
            k += 1
            continue
        stop = k
        while stop < len(quiet) and quiet[stop]:
            stop += 1
        centre = np.median(smooth[k:stop], axis=0)
        if (stream.times[stop - 1] - stream.times[k] >= min_seconds
                and np.linalg.norm(smooth[k:stop] - centre, axis=1).max() <= IDLE_RADIUS):
            stretches.append((k, stop))
        k = stop
    return stretches


def repetition_onsets(stream, fps, stretches, min_peak_speed=0.3):
    """The onset (extraction's rise_start rule) of the first motion after each idle
    stretch whose speed peaks above min_peak_speed before the next stretch: {stretch
    index: onset frame}."""
    speed = hand_speed(stream, fps)
    onsets = {}
    for i, (_, stop) in enumerate(stretches):
        end = stretches[i + 1][0] if i + 1 < len(stretches) else len(speed)
        peaks = [k for k in range(stop, end - 1)
                 if speed[k] >= min_peak_speed and speed[k] >= speed[k - 1]
                 and speed[k] >= speed[k + 1]]
        if peaks:
            onsets[i] = int(round(rise_start(speed, peaks[0])))
    return onsets


def run_detector(detector, stream, start, stop):
    """Feed frames [start, stop) (resetting after each fire); [(frame, cause)] of fires."""
    detector.reset()
    fires = []
    for k in range(start, stop):
        if detector.update(stream.times[k], stream.hand[k], stream.joints[k]) is not None:
            fires.append((k, detector.cause))
            detector.reset()
    return fires


def real_summary(streams, min_seconds, make=MotionOnsetDetector, fps=FPS):
    """The default detector on real streams: false starts in the idle stretches, and on
    the repetitions after them whether and how soon it fires, as live (fed from the
    start of the idle stretch) and cold (from the frame after the onset)."""
    idle_s, false_starts, stretches_seen = 0.0, 0, 0
    delays, delays_s, cold, held_out, early, missed = [], [], [], 0, 0, 0
    per_stream = []
    detector = make()
    for stream in streams:
        stretches = idle_stretches(stream, fps, min_seconds)
        onsets = repetition_onsets(stream, fps, stretches)
        stretches_seen += len(stretches)
        stream_false = 0
        for i, (start, stop) in enumerate(stretches):
            idle_s += stream.times[stop - 1] - stream.times[start]
            end = stretches[i + 1][0] if i + 1 < len(stretches) else len(stream.times)
            fires = run_detector(detector, stream, start, end if i in onsets else stop)
            stream_false += sum(frame < stop for frame, _ in fires)
            if i not in onsets:
                continue
            onset = onsets[i]
            fires = [(frame, cause) for frame, cause in fires if frame >= stop][:1]
            if not fires:
                missed += 1
                continue
            frame, cause = fires[0]
            held_out += cause == HELD_OUT
            early += frame < onset
            delays.append(frame - onset)
            delays_s.append(stream.times[frame] - stream.times[onset])
            later = run_detector(detector, stream, onset + 1, end)[:1]
            if later:
                cold.append(later[0][0] - onset)
        false_starts += stream_false
        per_stream.append({'source': stream.source, 'idle_stretches': len(stretches),
                           'repetitions': len(onsets), 'false_starts': stream_false})
    return {'streams': per_stream, 'repetitions': len(delays) + missed, 'fired': len(delays),
            'missed': missed, 'held_out_starts': int(held_out), 'fired_before_onset': int(early),
            'delay_frames': _stats(delays), 'delay_s': _stats(delays_s),
            'cold_delay_frames': _stats(cold), 'idle_stretches': stretches_seen,
            'idle_s': float(idle_s), 'idle_min_s': float(min_seconds),
            'false_starts': int(false_starts),
            'false_starts_per_hour': per_hour(false_starts, idle_s)}


def side_by_side(synthetic, real):
    """The default detector's figures, synthetic and real, one line each."""
    lines = [f'{"default detector":18s} {"delay frames":>15s} {"delay s":>8s} '
             f'{"cold frames":>11s} {"fired":>9s} {"idle":>8s} {"false starts":>14s}',
             f'{"":18s} {"median p95":>15s} {"median":>8s} {"median":>11s} {"":>9s} '
             f'{"":>8s} {"count  per h":>14s}']
    rows = [('synthetic', synthetic)]
    if 'skipped' not in real:
        rows.append(('real (Nuitrack)', real))
    for name, m in rows:
        total = m.get('repetitions', m.get('reaches'))
        d, c = m['delay_frames'], m['cold_delay_frames']
        lines.append(f'{name:18s} {d.get("median", np.nan):8.0f} {d.get("p95", np.nan):6.1f} '
                     f'{m["delay_s"].get("median", np.nan):8.3f} '
                     f'{c.get("median", np.nan):11.0f} {m["fired"]:4d} / {total:<3d} '
                     f'{m["idle_s"] / 60:6.1f} m {m["false_starts"]:5d} '
                     f'{m["false_starts_per_hour"]:7.1f}')
    if 'skipped' in real:
        lines.append(f'real: skipped ({real["skipped"]})')
    return lines


def dev_streams():
    """The development copy's Nuitrack streams, where there is one."""
    paths = [DEV_NUITRACK / name for name in DEV_STREAMS]
    return paths if all(p.is_file() for p in paths) else []


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--reaches', type=int, default=200, help='synthetic reaches')
    parser.add_argument('--rests', type=int, default=1000, help='3 s resting stretches')
    parser.add_argument('--robustness', type=int, default=300,
                        help='resting stretches with more noise / a glitch')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--episodes', metavar='FILE',
                        help='held-out episodes of this file instead of synthetic reaches')
    parser.add_argument('--nuitrack', metavar='FILE', action='append',
                        help='a raw Nuitrack text stream (NuiSI format) of one person, for the '
                             'real part (repeatable); default: the development copy of NuiSI '
                             f'in {DEV_NUITRACK} if it is there, else the real part is skipped')
    parser.add_argument('--idle-min-s', type=float, default=0.5,
                        help='shortest idle stretch of the real streams that counts (s)')
    parser.add_argument('--json', metavar='FILE',
                        help='also write the bounds, the human reference and the default '
                             "detector's synthetic and real figures to FILE")
    args = parser.parse_args(argv)
    rests = synthetic_rests(max(args.rests, args.robustness), args.seed)
    if args.episodes:
        reaches = held_out_reaches(args.episodes, args.seed)
        source = (f'{len(reaches)} held-out reaches of {args.episodes} (onset: the extracted '
                  f'one, about a frame after the true one)')
    else:
        reaches = synthetic_reaches(args.reaches, args.seed)
        source = f'{len(reaches)} synthetic reaches (onset: the true one)'
    print(f'{source}; {args.rests} resting hands of {REST_FRAMES / FPS:.0f} s, '
          f'{args.robustness} of them also with 1.5x noise / one 8 cm glitch frame; '
          f'{FPS:.0f} fps, delays and onset errors in frames from the onset')
    measures = {}
    for line in table(reaches, rests[:args.rests], rests[:args.robustness],
                      measures=measures):
        print(line)
    synthetic = synthetic_summary(measures[DEFAULT], reaches, rests[:args.rests],
                                  rests[:args.robustness])
    paths = args.nuitrack or dev_streams()
    if paths:
        try:
            streams = [nuitrack_stream(p) for p in paths]
        except (OSError, ValueError) as error:   # NuitrackFormatError names file and line
            parser.error(str(error))
        real = real_summary(streams, args.idle_min_s)
    else:
        real = {'skipped': f'no Nuitrack streams: {DEV_NUITRACK} is absent; pass --nuitrack '
                           f'FILE'}
    print(f'the default detector, synthetic (idle: the {args.rests} resting stretches) and '
          f'real (idle: stretches of at least {args.idle_min_s:g} s by the offline rule; '
          "repetitions: the first motion after each, onset by the extraction's rule):")
    for line in side_by_side(synthetic, real):
        print(line)
    report = {'reaches': len(reaches), 'source': source, 'bound_frames': {},
              'detector': {'synthetic': synthetic, 'real': real}}
    known = [t for t in reaches if t.clean is not None]
    if known:
        bound = [clairvoyant_frames(t) for t in known]
        report['bound_frames']['hand'] = float(np.median(bound))
        moved = [[np.linalg.norm(t.clean[t.onset + k] - t.clean[t.onset]) for t in known]
                 for k in (4, 5)]
        print(f'bound: a test that knew the rest, the onset and the noise-free path would need '
              f'mean {np.mean(bound):.1f}, median {np.median(bound):.0f}, p95 '
              f'{np.percentile(bound, 95):.0f} frames (SNR {BOUND_Z}); 4 / 5 frames after '
              f'the onset the hand has moved median {1000 * np.median(moved[0]):.0f} / '
              f'{1000 * np.median(moved[1]):.0f} mm, the noise is {1000 * NOISE_SIGMA:.0f} mm '
              f'per frame and axis')
        for key, label, joints in (
                ('skeleton_15', 'the 15 skeleton joints the nodes receive', UPPER_BODY_INDICES),
                ('kinect_25', 'all 25 Kinect joints', range(NUM_KINECT_JOINTS))):
            frames = [clairvoyant_frames(t, joints) for t in known]
            report['bound_frames'][key] = float(np.median(frames))
            print(f'bound with {label} (noise independent between joints, as modelled): '
                  f'mean {np.mean(frames):.1f}, median {np.median(frames):.0f} '
                  f'({np.median(frames) / FPS:.3f} s), p95 {np.percentile(frames, 95):.0f} frames')
    initiator, responder = human_start_delays(args.reaches, args.seed)
    print(f'by the rule of the evaluation for the robot (its hand {100 * START_RADIUS:.0f} cm '
          f'from where it was at the onset), noise-free: the hand of the initiator itself takes '
          f'median {np.median(initiator):.3f} s, that of the human responder median '
          f'{np.median(responder):.3f} s (mean {np.mean(responder):.3f}, p5 '
          f'{np.percentile(responder, 5):.3f}) over {len(responder)} synthetic handshakes')
    report['start_rule_m'] = START_RADIUS
    report['human_start_s'] = {'initiator': summarise(initiator),
                               'responder': summarise(responder)}
    if args.episodes:
        from handshake_ros.dataset.episode_store import load_episodes
        data = load_episodes(args.episodes)
        lags = responder_onset_delays(data.episodes, data.fps)
        print(f'human responders of {args.episodes} start their reach median '
              f'{np.median(lags):.3f} s, mean {np.mean(lags):.3f} s after the initiator '
              f'(both onsets by the rule of the dataset)')
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + '\n', encoding='utf-8')
        print(f'wrote {args.json}')


if __name__ == '__main__':
    main()
