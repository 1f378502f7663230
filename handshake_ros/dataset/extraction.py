"""Handshake episodes from NTU recordings: the reach of both people, onset to contact.

What the paper did, made precise (DESIGN.md section 5): follow the two people by
bodyID, find the hand pair that meets (reject left-hand and cross-hand shakes), cut
the idle start before motion onset and everything after the hands meet, and reject
episodes with missing bodies, untracked joints or jumps no human makes in 1/30 s.
Short-lived extra bodies (false detections, passers-by) are ignored.

Onset and contact are found on filtered signals (a running median against
single-frame glitches, then a Savitzky-Golay derivative); the rejection checks look
at the raw data.
"""
from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import median_filter
from scipy.signal import savgol_filter

from handshake_ros.core.kinect_joints import KINECT, NUM_KINECT_JOINTS, UPPER_BODY_INDICES
from handshake_ros.dataset.extraction_settings import ExtractionSettings


@dataclass
class Episode:
    """Both people's reach: person 0 moved first (the initiator)."""

    source: str
    performer: int
    setup: int
    camera: int
    replication: int
    joints: np.ndarray          # (T, 2, 15, 3) camera frame, upper-body joint order
    tracking: np.ndarray        # (T, 2, 15) int8
    body_ids: tuple             # (initiator, responder) Kinect body ids
    onset_frame: int            # first frame of the episode in the recording
    contact_frame: int          # last frame (hands meet)
    person_onset_frames: tuple  # each person's own onset in the recording


class Rejection(Exception):
    """An episode that cannot be used; `reason` is one of REJECTION_REASONS."""

    def __init__(self, reason, detail=''):
        if reason not in REJECTION_REASONS:
            raise ValueError(f'unknown rejection reason {reason!r}')
        super().__init__(f'{reason}: {detail}' if detail else reason)
        self.reason = reason
        self.detail = detail


REJECTION_REASONS = ('malformed_file', 'unreadable_file', 'missing_skeleton', 'not_two_bodies',
                     'no_contact',
                     'left_hand', 'cross_hand', 'no_motion', 'too_short', 'missing_body',
                     'untracked_joints', 'discontinuity')
HAND_PAIRS = {('right', 'right'): ('HandRight', 'HandRight'),
              ('left', 'left'): ('HandLeft', 'HandLeft'),
              ('right', 'left'): ('HandRight', 'HandLeft'),
              ('left', 'right'): ('HandLeft', 'HandRight')}


@dataclass
class BodyTrack:
    body_id: int
    xyz: np.ndarray        # (T, 25, 3), NaN where absent
    tracking: np.ndarray   # (T, 25) int8, -1 where absent
    present: np.ndarray    # (T,) bool


def upper_body_track(body_id, upper, tracking, present):
    """A BodyTrack from 15 upper-body joints (T, 15, 3) and states (T, 15), for sources
    that have no other joints; the other Kinect slots stay NaN and untracked."""
    upper = np.asarray(upper, dtype=float)
    xyz = np.full((len(upper), NUM_KINECT_JOINTS, 3), np.nan)
    states = np.full((len(upper), NUM_KINECT_JOINTS), -1, np.int8)
    present = np.asarray(present, dtype=bool)
    xyz[:, list(UPPER_BODY_INDICES)] = upper
    states[present] = 0
    states[:, list(UPPER_BODY_INDICES)] = np.where(present[:, None], tracking, -1)
    xyz[~present] = np.nan
    return BodyTrack(body_id, xyz, states, present)


@dataclass(frozen=True)
class RecordingName:
    """What an Episode takes from a recording without an NTU file name.

    `performer` should not collide with NTU's 1..999 (each importer documents its
    offset), so a split by performer never mixes sources.
    """

    stem: str
    performer: int
    setup: int = 0
    camera: int = 0
    replication: int = 0


def body_tracks(frames):
    """Tracks by bodyID over a recording's frames, longest first; also whether the
    listing order of bodies changed along the way."""
    n = len(frames)
    tracks, first_order, order_changed = {}, None, False
    for k, frame in enumerate(frames):
        ids = [body.body_id for body in frame.bodies]
        if len(ids) >= 2:
            if first_order is None:
                first_order = ids
            elif [i for i in ids if i in first_order] != [i for i in first_order if i in ids]:
                order_changed = True
        for body in frame.bodies:
            track = tracks.get(body.body_id)
            if track is None:
                track = tracks[body.body_id] = BodyTrack(
                    body.body_id, np.full((n, NUM_KINECT_JOINTS, 3), np.nan),
                    np.full((n, NUM_KINECT_JOINTS), -1, np.int8),
                    np.zeros(n, dtype=bool))
            track.xyz[k] = body.xyz
            track.tracking[k] = body.joint_tracking
            track.present[k] = True
    ordered = sorted(tracks.values(), key=lambda t: (-int(t.present.sum()), t.body_id))
    return ordered, order_changed


def _velocity(positions, settings):
    """Velocity (T, 3) of median-filtered positions by a Savitzky-Golay derivative."""
    med = median_filter(positions, size=(settings.median_window, 1), mode='nearest')
    window = min(settings.savgol_window, len(med) - (1 - len(med) % 2))
    if window < 5:
        # Too few frames to filter: no usable motion estimate.
        return np.zeros_like(med)
    return savgol_filter(med, window, 2, deriv=1, axis=0, mode='interp') * settings.fps


def _fill_gaps(xyz, present):
    """Absent frames take the nearest present frame, so filters see no NaN."""
    idx = np.flatnonzero(present)
    nearest = idx[np.clip(np.searchsorted(idx, np.arange(len(present))), 0, len(idx) - 1)]
    return np.where(present[:, None], xyz, xyz[nearest])


def rise_start(signal, peak, low=0.2, high=0.6):
    """Where the rising edge of `signal` before index `peak` starts.

    A line fitted to the edge between `low` and `high` of the peak value, extended
    to zero: unlike a plain threshold this stays well above the noise floor. For a
    minimum-jerk bell it lands about 5 % of the movement time late.
    """
    level = signal[peak]
    start = peak
    while start > 0 and signal[start] >= low * level:
        start -= 1
    stop = start + 1
    while stop < peak and signal[stop] < high * level:
        stop += 1
    t = np.arange(start, stop + 1)
    slope, intercept = np.polyfit(t, signal[start:stop + 1], 1)
    if slope <= 0:
        return float(start)
    return float(np.clip(-intercept / slope, max(0, start - (stop - start) - 2), stop))


def _hand_offset(a, b, pair, both):
    """Vector between the two hands of a pair (T, 3), gaps filled."""
    joint_a, joint_b = HAND_PAIRS[pair]
    return (_fill_gaps(a.xyz[:, KINECT[joint_a]], both)
            - _fill_gaps(b.xyz[:, KINECT[joint_b]], both))


def find_contact(a, b, both, settings):
    """Which hands meet, the frame they meet and their closest distance.

    The closest hand pair meets, except that the right hands win when they come within
    `cross_hand_tolerance` of it. Contact is the end of the approach: the falling edge
    of the hands' relative speed extended to zero (the mirror image of the onset rule);
    once they hold each other the hands move together.
    """
    candidates = {}
    for pair in HAND_PAIRS:
        offset = _hand_offset(a, b, pair, both)
        dist = median_filter(np.linalg.norm(offset, axis=1), size=settings.median_window,
                             mode='nearest')
        candidates[pair] = (offset, np.where(both, dist, np.inf))
    pair = min(candidates, key=lambda p: candidates[p][1].min())
    right = ('right', 'right')
    if candidates[right][1].min() <= candidates[pair][1].min() + settings.cross_hand_tolerance:
        pair = right
    offset, dist = candidates[pair]
    closest = float(dist.min())
    if closest > settings.max_contact_distance:
        raise Rejection('no_contact', f'hands never closer than {closest:.3f} m')
    near = int(np.flatnonzero(dist <= closest + settings.contact_margin)[0])
    horizon = min(len(offset), near + settings.savgol_window)
    velocity = _velocity(offset[:horizon], settings)
    speed = np.linalg.norm(velocity, axis=1)
    peak = int(np.argmax(speed[:near + 1]))
    if speed[peak] < settings.min_peak_speed:
        return pair, near, closest
    end = len(speed) - 1 - rise_start(speed[::-1], len(speed) - 1 - peak)
    return pair, int(np.clip(round(end), peak, horizon - 1)), closest


def find_onset(track, both, contact, settings):
    """First frame of a person's right-hand reach that ends at `contact`."""
    hand = _fill_gaps(track.xyz[:, KINECT['HandRight']], both)
    vel = _velocity(hand[:contact + 1], settings)
    speed = np.linalg.norm(vel, axis=1)
    peak = int(np.argmax(speed))
    if speed[peak] < settings.min_peak_speed:
        raise Rejection('no_motion', f'body {track.body_id} peak hand speed '
                                     f'{speed[peak]:.2f} m/s before contact')
    return int(round(rise_start(speed, peak)))


def extract_episode(recording, name, settings=ExtractionSettings()):
    """One Episode from an NtuRecording, or raise Rejection; also returns notes."""
    notes = {}
    if not any(frame.bodies for frame in recording.frames):
        raise Rejection('missing_skeleton', 'no body in any frame')
    tracks, notes['body_order_changed'] = body_tracks(recording.frames)
    n = len(recording.frames)
    main = [t for t in tracks if t.present.sum() >= settings.min_body_share * n]
    notes['ignored_bodies'] = len(tracks) - min(len(main), 2)
    if len(main) < 2:
        raise Rejection('not_two_bodies', f'{len(main)} body tracked in at least '
                                          f'{settings.min_body_share:.0%} of {n} frames')
    if len(main) > 2:
        raise Rejection('not_two_bodies', f'{len(main)} bodies tracked in most frames')
    a, b = main
    return episode_from_tracks(a, b, name, settings), notes


def episode_from_tracks(a, b, name, settings=ExtractionSettings()):
    """The Episode of two people followed over one recording, or raise Rejection.

    `a` and `b` are BodyTracks of the same frames, in one frame of reference; `name`
    gives `stem`, `performer`, `setup`, `camera` and `replication` (an NtuName or a
    RecordingName). Every importer ends here, so the rules are the same for all.
    """
    both = a.present & b.present
    if not both.any():
        raise Rejection('not_two_bodies', 'the two people are never seen together')
    pair, contact, closest = find_contact(a, b, both, settings)
    if pair == ('left', 'left'):
        raise Rejection('left_hand', f'left hands meet ({closest:.3f} m)')
    if pair != ('right', 'right'):
        raise Rejection('cross_hand', f'{pair[0]} and {pair[1]} hands meet ({closest:.3f} m)')
    onsets = [find_onset(t, both, contact, settings) for t in (a, b)]
    if onsets[1] < onsets[0]:
        a, b, onsets = b, a, onsets[::-1]
    start = onsets[0]
    if contact - start + 1 < settings.min_frames:
        raise Rejection('too_short', f'{contact - start + 1} frames from onset to contact')
    window = slice(start, contact + 1)
    if not both[window].all():
        missing = int((~both[window]).sum())
        raise Rejection('missing_body', f'a person is missing in {missing} frames of the reach')
    upper = list(UPPER_BODY_INDICES)
    joints = np.stack([a.xyz[window][:, upper], b.xyz[window][:, upper]], axis=1)
    tracking = np.stack([a.tracking[window][:, upper], b.tracking[window][:, upper]], axis=1)
    untracked = np.argwhere(tracking == 0)
    if len(untracked):
        k, who, j = untracked[0]
        raise Rejection('untracked_joints', f'{len(untracked)} untracked joints, first at frame '
                                            f'{start + k} (person {who}, joint {j})')
    step = np.linalg.norm(np.diff(joints, axis=0), axis=-1)
    if step.size and step.max() > settings.max_joint_step:
        k, who, j = np.unravel_index(np.argmax(step), step.shape)
        raise Rejection('discontinuity', f'joint {j} of person {who} moves {step.max():.2f} m '
                                         f'between frames {start + k} and {start + k + 1}')
    return Episode(
        source=name.stem, performer=name.performer, setup=name.setup, camera=name.camera,
        replication=name.replication, joints=joints, tracking=tracking.astype(np.int8),
        body_ids=(a.body_id, b.body_id), onset_frame=start, contact_frame=contact,
        person_onset_frames=tuple(onsets))


def shifted(episode, start):
    """The episode of a cut that began `start` frames into a longer stream, with its
    frame indices counted from the start of the stream."""
    return replace(episode, onset_frame=episode.onset_frame + start,
                   contact_frame=episode.contact_frame + start,
                   person_onset_frames=tuple(f + start for f in episode.person_onset_frames))
