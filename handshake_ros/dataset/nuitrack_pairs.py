"""Two raw Nuitrack streams (one camera per person, NuiSI's recordings) as episodes.

Each camera sees its own person, and the two cameras' relative pose is not recorded.
So:
1. The streams are aligned by their Unix timestamps: each frame of the first is
   paired with the nearest frame of the second within half a frame period; a frame
   with no partner frame has the second person missing.
2. A session holds several interactions with idle stretches between them. A person is
   reaching out while the right hand is more than half an arm length
   (`EXTENDED_SHARE`) in front of the right shoulder, in that person's body frame;
   stretches where both are reaching out are interactions, and the session is cut
   between two of them where both hands have first come back to rest, so that each
   interaction begins with the idle stretch before its reach.
3. Per interaction, each person is put in their own body frame, estimated from their
   trunk joints over the first frames of the interaction (idle), and the two are
   placed facing each other with their right hands together at contact
   (`pair_placement.pair_episode`), which also cuts onset to contact by the rules
   every importer shares.
A joint Nuitrack reports with zero confidence, in a frame where the person is tracked,
takes the position Nuitrack guessed for it, or else is interpolated in time from that
joint's neighbouring frames over gaps of at most `MAX_INFERRED_GAP_S`; either way it is
marked inferred (tracking state 1, as Kinect marks its guesses). Longer gaps stay
untracked (0), which extraction rejects.
Frame times jitter (16-55 ms between frames on NuiSI's streams); frames are taken as
consecutive at the median rate.
"""
from pathlib import Path

import numpy as np
from scipy.ndimage import median_filter

from handshake_ros.core.body_frame import estimate_body_frame
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.dataset.extraction import (ExtractionSettings, RecordingName, Rejection,
                                              shifted)
from handshake_ros.dataset.nuisi import episode_decision, summary_report
from handshake_ros.dataset.nuitrack_text import nuitrack_upper_body, read_nuitrack_text
from handshake_ros.dataset.pair_placement import pair_episode

#: Performer id of a raw stream pair: above NTU's 1..999, bags' 1000 + k and NuiSI's
#: processed sequences (10000 + index).
NUITRACK_PERFORMER_BASE = 20000
#: A right hand this share of the arm's length in front of its shoulder is reaching out.
EXTENDED_SHARE = 0.5
#: A hand within this many arm lengths of its lowest between two interactions is back at
#: rest; the session is cut where both first are.
REST_MARGIN = 0.1
#: Reaching-out stretches less than this apart (s) are one interaction.
MIN_IDLE_S = 0.5
#: Longest gap of a joint that is filled in and marked inferred (s).
MAX_INFERRED_GAP_S = 0.5


def align_streams(first, second):
    """Index into `second` for each frame of `first` (-1: none within half a period)."""
    period = 1.0 / first.fps
    later = np.clip(np.searchsorted(second.times, first.times), 0, len(second.times) - 1)
    earlier = np.clip(later - 1, 0, len(second.times) - 1)
    pick = np.where(np.abs(second.times[earlier] - first.times)
                    <= np.abs(second.times[later] - first.times), earlier, later)
    close = np.abs(second.times[pick] - first.times) <= 0.5 * period
    return np.where(close, pick, -1)


def infer_gaps(joints, guessed, tracked, max_gap):
    """Fill NaN joints (T, 15, 3) of tracked frames with the tracker's guess or by linear
    interpolation in time; states (T, 15): 2 reported, 1 guessed or filled, 0 gap
    longer than `max_gap` frames or never reported."""
    joints = np.array(joints, dtype=float)
    states = np.zeros(joints.shape[:2], np.int8)
    frames = np.arange(len(joints))
    reported = tracked[:, None] & np.isfinite(joints).all(axis=2)
    states[reported] = 2
    guess = tracked[:, None] & ~reported & np.isfinite(guessed).all(axis=2)
    joints[guess] = guessed[guess]
    states[guess] = 1
    for j in range(joints.shape[1]):
        good = reported[:, j] | guess[:, j]
        if not good.any():
            continue
        known = frames[good]
        for axis in range(3):
            joints[~good, j, axis] = np.interp(frames[~good], known, joints[good, j, axis])
        before = known[np.clip(np.searchsorted(known, frames) - 1, 0, len(known) - 1)]
        after = known[np.clip(np.searchsorted(known, frames), 0, len(known) - 1)]
        gap = np.where((before < frames) & (frames < after), after - before - 1, np.inf)
        states[~good & tracked & (gap <= max_gap), j] = 1
    return joints, states


def hand_ahead(joints, window=5):
    """Per frame, how far the right hand is in front of the right shoulder, in arm
    lengths, in the person's body frame (median over all frames); running median."""
    frame = estimate_body_frame(joints, window=len(joints))
    local = frame.to_body(joints)
    shoulder, elbow = local[:, UPPER['ShoulderRight']], local[:, UPPER['ElbowRight']]
    wrist = local[:, UPPER['WristRight']]
    arm = np.median(np.linalg.norm(elbow - shoulder, axis=1)
                    + np.linalg.norm(wrist - elbow, axis=1))
    ahead = (local[:, UPPER['HandRight'], 0] - shoulder[:, 0]) / arm
    return median_filter(ahead, size=window, mode='nearest')


def interaction_bounds(ahead, min_idle):
    """(start, stop) frame ranges, one per stretch where both hands (ahead: (2, T) arm
    lengths) are held out, cut where both have first come back to rest after it."""
    ahead = np.asarray(ahead, dtype=float)
    out = np.flatnonzero(np.all(ahead > EXTENDED_SHARE, axis=0))
    if not len(out):
        return [(0, ahead.shape[1])]
    breaks = np.flatnonzero(np.diff(out) > min_idle)
    runs = list(zip(out[np.r_[0, breaks + 1]], out[np.r_[breaks, len(out) - 1]]))
    cuts = []
    for (_, end), (start, _) in zip(runs, runs[1:]):
        gap = ahead[:, end + 1:start]
        rested = np.all(gap <= gap.min(axis=1, keepdims=True) + REST_MARGIN, axis=0)
        cuts.append(end + 1 + int(np.argmax(rested)))
    edges = [0, *cuts, ahead.shape[1]]
    return list(zip(edges[:-1], edges[1:]))


def build_nuitrack_dataset(first_path, second_path, settings=ExtractionSettings(),
                           performer=NUITRACK_PERFORMER_BASE + 1):
    """Episodes, report and frame rate of one session (two stream files)."""
    first, second = read_nuitrack_text(first_path), read_nuitrack_text(second_path)
    fps = first.fps
    settings = settings.at_rate(fps)
    match = align_streams(first, second)
    present = first.tracked & (match >= 0) & second.tracked[np.maximum(match, 0)]
    label = f'{Path(first_path).name}+{Path(second_path).name}'
    max_gap = MAX_INFERRED_GAP_S * fps
    filled = []
    for stream, index in ((first, np.arange(len(first.times))), (second, match)):
        frames = np.maximum(index, 0)
        upper = nuitrack_upper_body(stream.joints[frames])
        upper[~present] = np.nan
        filled.append(infer_gaps(upper, nuitrack_upper_body(stream.guessed[frames]), present,
                                 max_gap))
    if not present.any():
        raise ValueError(f'{label}: the two streams never track both people at the same time')
    ahead = np.zeros((2, len(present)))
    for who, (joints, _) in enumerate(filled):
        ahead[who, present] = hand_ahead(joints[present])
    bounds = [(int(a), int(b)) for a, b in interaction_bounds(ahead, MIN_IDLE_S * fps)]
    episodes, decisions = [], []
    for number, (start, stop) in enumerate(bounds, start=1):
        decision = {'file': label, 'interaction': number,
                    'stream_frames': [int(start), int(stop - 1)]}
        window = slice(start, stop)
        try:
            episode = _interaction_episode(filled, present[window], window, label, number,
                                           performer, settings)
        except Rejection as rejection:
            decisions.append({**decision, 'status': 'rejected', 'reason': rejection.reason,
                              'detail': rejection.detail})
            continue
        episode = shifted(episode, start)
        episodes.append(episode)
        decisions.append({**decision, **episode_decision(episode, fps),
                          'onset_s': round(episode.onset_frame / fps, 3),
                          'contact_s': round(episode.contact_frame / fps, 3)})
    report = summary_report(episodes, decisions, settings, files_seen=2,
                            frames=len(first.times), interactions=len(bounds))
    return episodes, report, fps


def _interaction_episode(filled, present, window, label, number, performer, settings):
    if not present.any():
        raise Rejection('missing_body', 'nobody tracked in the interaction')
    people = []
    for joints, states in filled:
        joints = joints[window]
        idle = joints[present][:settings.savgol_window]
        frame = estimate_body_frame(idle, window=len(idle))
        local = np.where(present[:, None, None], frame.to_body(joints), np.nan)
        people.append((local, states[window]))
    name = RecordingName(stem=f'nuitrack:{label}#{number}', performer=performer,
                         replication=number)
    return pair_episode(people, present, name, settings)
