"""Episodes at the models' frame rate.

The LSTM steps once per frame and reads the hand's motion per frame, the ProMP's
expected duration and the evaluation's control period are in 30 Hz frames: a
recording at another rate (a motion-capture system at 100 Hz, a camera at 15 Hz) has
to come to 30 Hz before it trains or is evaluated, or a reach looks three times slower
(or twice as fast) than it is.
"""
from dataclasses import replace

import numpy as np

#: The rate the models are trained and run at (Kinect v2, NTU RGB+D).
MODEL_FPS = 30.0
#: A recording this close to MODEL_FPS (relative) is taken as it is (29.97 Hz cameras).
RATE_TOLERANCE = 0.01


def needs_resampling(fps):
    return abs(float(fps) - MODEL_FPS) > RATE_TOLERANCE * MODEL_FPS


def resample_episode(episode, fps, to_fps=MODEL_FPS):
    """The episode at `to_fps`: joints linearly interpolated in time, tracking states
    from the nearest frame, the first and last frames (the onset and the contact) kept
    as they are, frame indices scaled."""
    ratio = float(to_fps) / float(fps)
    count = len(episode.joints)
    new_count = max(2, int(round((count - 1) * ratio)) + 1) if count > 1 else count
    times = np.linspace(0.0, count - 1, new_count)   # in source frames, ends exact
    low = np.floor(times).astype(int)
    high = np.minimum(low + 1, count - 1)
    weight = (times - low)[:, None, None, None]
    joints = episode.joints[low] * (1.0 - weight) + episode.joints[high] * weight
    # A time on a source frame is that frame: a missing joint next to it does not spread.
    exact = weight[:, 0, 0, 0] == 0.0
    joints[exact] = episode.joints[low[exact]]
    tracking = episode.tracking[np.rint(times).astype(int)]
    onset = int(round(episode.onset_frame * ratio))
    return replace(episode, joints=joints, tracking=tracking, onset_frame=onset,
                   contact_frame=onset + new_count - 1,
                   person_onset_frames=tuple(int(round(f * ratio))
                                             for f in episode.person_onset_frames))


def at_model_rate(episodes, fps):
    """(episodes, fps) at MODEL_FPS, resampled only where the rate differs."""
    if not needs_resampling(fps):
        return list(episodes), float(fps)
    return [resample_episode(e, fps) for e in episodes], MODEL_FPS


def episode_set_at_model_rate(data, path, say=print):
    """An EpisodeSet read from `path` at MODEL_FPS; `say` tells when it was resampled
    (a file that another tool, or an older `handshake dataset`, wrote at its own rate)."""
    if not needs_resampling(data.fps):
        return data
    say(f"{path}: episodes at {data.fps:g} fps, resampled to the models' {MODEL_FPS:g} fps")
    episodes, fps = at_model_rate(data.episodes, data.fps)
    return replace(data, episodes=episodes, fps=fps)
