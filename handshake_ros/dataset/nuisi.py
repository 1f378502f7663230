"""NuiSI's processed arm sequences (souljaboy764/phd_utils) as handshake episodes.

The npz holds `seq_000`, `seq_001`, ...: float64 (T, 18) at about 30 Hz, person 1's
right shoulder, elbow and wrist xyz, then person 2's, in metres, each in their own
body frame (origin near the collar, x forward, y left, z up); and `labels` (0 waving,
1 handshake, 2 rocket, 3 parachute). There is no hand point, no other joint and no
common frame. So each person gets the project's 15 upper-body joints:
- ShoulderRight, ElbowRight, WristRight as recorded (tracking state 2);
- HandRight on the forearm line beyond the wrist, at the centre of the palm
  (`HAND_CENTRE`), inferred (state 1);
- the rest from a fixed torso template (`TORSO_TEMPLATE`, state 1), scaled by a
  stature estimated from the recorded arm: SpineShoulder at the origin, ShoulderLeft
  the right shoulder mirrored in every frame (the right shoulder moves as the arm
  reaches: a left shoulder fixed at its median would turn the shoulder line, and with
  it the body frame, by up to 17 degrees), the left arm hanging straight down, so that
  `core.body_frame.estimate_body_frame` recovers the recording's own axes.
Proportions are the stature ratios of Drillis & Contini (1966), as tabulated in
Winter, "Biomechanics and Motor Control of Human Movement" (4th ed., 2009), Fig. 4.1:
upper arm 0.186 H, forearm 0.146 H, hand (wrist to fingertip) 0.108 H, shoulder height
0.818 H, chin 0.870 H, hip joint (greater trochanter) 0.530 H, shoulder width 0.259 H,
hip width 0.191 H.

The two people are placed facing each other with their right hands together at contact
(`pair_placement`: the sequences show the hands meeting, NuiSI has no common frame),
seen by a virtual NTU-convention camera beside them, and cut from onset to contact by
the same rules as NTU recordings (`extraction.episode_from_tracks`); the initiator is
whoever moved first.

NuiSI does not name its people: each sequence gets its own performer id,
NUISI_PERFORMER_BASE + its index, and the source `nuisi:seq_009`, so a split by
performer never mixes it with NTU (1..999) or bag (1000 + k) performers.
"""
from dataclasses import dataclass
from pathlib import Path
import re
import statistics
import zipfile

import numpy as np

from handshake_ros.core.kinect_joints import UPPER, UPPER_BODY_JOINTS
from handshake_ros.dataset.extraction import ExtractionSettings, RecordingName, Rejection
from handshake_ros.dataset.nuisi_labels import HANDSHAKE_LABEL, NUISI_LABELS
from handshake_ros.dataset.pair_placement import pair_episode

NUISI_PERFORMER_BASE = 10000
#: Upper arm plus forearm as a share of stature (Drillis & Contini).
ARM_SHARE = 0.186 + 0.146
#: Wrist to the centre of the palm, where Kinect and Nuitrack put the hand joint, as a
#: share of stature: 0.3 of the hand length 0.108 H (the palm, wrist crease to the
#: finger roots, is a little over half of the hand length). About 5.3 cm for the NuiSI
#: arms; Nuitrack's own hand joint on the raw NuiSI streams is 5.2-5.5 cm from its wrist.
HAND_CENTRE = 0.3 * 0.108
#: Joints of the template in units of stature, body frame with SpineShoulder (at
#: shoulder height, 0.818 H) at the origin. SpineBase is the middle of the hip joints.
TORSO_TEMPLATE = {
    'SpineBase': (0.0, 0.0, 0.530 - 0.818),
    'SpineMid': (0.0, 0.0, 0.5 * (0.530 - 0.818)),
    'Neck': (0.0, 0.0, 0.870 - 0.818),
    'Head': (0.0, 0.0, 0.5 * (0.870 + 1.0) - 0.818),   # middle of chin and crown
    'HipLeft': (0.0, 0.191 / 2, 0.530 - 0.818),
    'HipRight': (0.0, -0.191 / 2, 0.530 - 0.818),
}
_SEQUENCE_KEY = re.compile(r'seq_(\d+)$')
_ARM = ('ShoulderRight', 'ElbowRight', 'WristRight')


class NuisiFormatError(ValueError):
    """An npz that is not NuiSI's processed sequences; names the file and the key."""


@dataclass(frozen=True)
class NuisiSequence:
    index: int
    label: int
    arms: np.ndarray   # (T, 2, 3, 3): person, (shoulder, elbow, wrist), xyz

    @property
    def name(self):
        return f'seq_{self.index:03d}'


def read_nuisi_sequences(path):
    """All sequences of a NuiSI npz, checked; errors name the file and the key."""
    path = Path(path)
    if path.is_file() and not zipfile.is_zipfile(path):
        raise NuisiFormatError(f'{path}: not an npz file (no zip archive)')
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        raise NuisiFormatError(f'{path}: not a readable npz file ({error})') from None
    if not hasattr(data, 'files'):
        raise NuisiFormatError(f'{path}: a single array, not an npz of sequences and labels')
    with data:
        def array(key):
            try:
                return data[key]
            except ValueError as error:   # object arrays need pickle, which we refuse
                raise NuisiFormatError(f'{path}: key {key!r}: {error}') from None

        if 'labels' not in data.files:
            raise NuisiFormatError(f"{path}: missing key 'labels'")
        keys = sorted((int(m.group(1)), key) for key in data.files
                      if (m := _SEQUENCE_KEY.match(key)))
        labels = array('labels')
        if labels.ndim != 1 or not np.issubdtype(labels.dtype, np.integer):
            raise NuisiFormatError(f"{path}: key 'labels': expected integers (N,), got "
                                   f'{labels.dtype} {labels.shape}')
        if [index for index, _ in keys] != list(range(len(labels))):
            raise NuisiFormatError(f'{path}: {len(labels)} labels need keys seq_000 .. '
                                   f'seq_{len(labels) - 1:03d}, found {len(keys)} seq_ keys')
        sequences = []
        for index, key in keys:
            values = array(key)
            if values.ndim != 2 or values.shape[1] != 18 or len(values) < 2 or \
                    not np.issubdtype(values.dtype, np.floating):
                raise NuisiFormatError(f'{path}: key {key!r}: expected float (T, 18), got '
                                       f'{values.dtype} {values.shape}')
            bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
            if len(bad):
                raise NuisiFormatError(f'{path}: key {key!r}: non-finite value in row '
                                       f'{bad[0]}')
            sequences.append(NuisiSequence(index=index, label=int(labels[index]),
                                           arms=values.reshape(len(values), 2, 3, 3)))
    return sequences


def stature_from_arm(shoulder, elbow, wrist):
    """Stature (m) from the median upper arm and forearm of (T, 3) joint tracks."""
    upper = np.median(np.linalg.norm(elbow - shoulder, axis=-1))
    forearm = np.median(np.linalg.norm(wrist - elbow, axis=-1))
    return float((upper + forearm) / ARM_SHARE)


def body_from_right_arm(shoulder, elbow, wrist):
    """The 15 upper-body joints (T, 15, 3) and tracking states (T, 15) of one person
    from the right arm (T, 3 each) in its body frame (see the module docstring)."""
    height = stature_from_arm(shoulder, elbow, wrist)
    steps = len(shoulder)
    joints = np.zeros((steps, len(UPPER_BODY_JOINTS), 3))
    tracking = np.ones((steps, len(UPPER_BODY_JOINTS)), np.int8)
    for name, xyz in TORSO_TEMPLATE.items():
        joints[:, UPPER[name]] = np.asarray(xyz) * height
    left_shoulder = shoulder * np.array([1.0, -1.0, 1.0])
    down = np.array([0.0, 0.0, -1.0]) * height
    hanging = {'ShoulderLeft': 0.0, 'ElbowLeft': 0.186, 'WristLeft': 0.186 + 0.146,
               'HandLeft': 0.186 + 0.146 + HAND_CENTRE}
    for name, share in hanging.items():
        joints[:, UPPER[name]] = left_shoulder + share * down
    for name, track in zip(_ARM, (shoulder, elbow, wrist)):
        joints[:, UPPER[name]] = track
        tracking[:, UPPER[name]] = 2
    forearm = wrist - elbow
    forearm = forearm / np.maximum(np.linalg.norm(forearm, axis=-1, keepdims=True), 1e-9)
    joints[:, UPPER['HandRight']] = wrist + HAND_CENTRE * height * forearm
    return joints, tracking


def sequence_episode(sequence, settings=ExtractionSettings()):
    """The Episode of one sequence (camera frame of `pair_placement`), or Rejection."""
    people = [body_from_right_arm(*(sequence.arms[:, who, j] for j in range(3)))
              for who in (0, 1)]
    name = RecordingName(stem=f'nuisi:{sequence.name}',
                         performer=NUISI_PERFORMER_BASE + sequence.index)
    return pair_episode(people, np.ones(len(sequence.arms), dtype=bool), name, settings)


def episode_decision(episode, fps):
    """What the report says about a kept episode."""
    final = episode.joints[-1, 0]
    return {'status': 'episode', 'onset_frame': episode.onset_frame,
            'contact_frame': episode.contact_frame, 'frames': len(episode.joints),
            'reach_s': round((len(episode.joints) - 1) / fps, 3),
            'body_ids': list(episode.body_ids),
            'initiator_final_hand_below_shoulder_m': round(float(
                final[UPPER['ShoulderRight'], 1] - final[UPPER['HandRight'], 1]), 3)}


def summary_report(episodes, decisions, settings, **counts):
    """The report dict shared by the NuiSI importers (keys as `handshake dataset`'s)."""
    rejected = {}
    for decision in decisions:
        if decision['status'] == 'rejected':
            rejected[decision['reason']] = rejected.get(decision['reason'], 0) + 1
    lengths = [len(e.joints) for e in episodes]
    return {**counts, 'episodes': len(episodes), 'rejected': dict(sorted(rejected.items())),
            'performers': sorted({e.performer for e in episodes}),
            'frames_per_episode': {
                'median': statistics.median(lengths) if lengths else None,
                'min': min(lengths, default=None), 'max': max(lengths, default=None)},
            'settings': settings.as_dict(), 'files': decisions}


def build_nuisi_dataset(path, labels=(HANDSHAKE_LABEL,), settings=ExtractionSettings()):
    """Episodes and the report of the sequences of `path` with one of `labels`."""
    sequences = read_nuisi_sequences(path)
    episodes, decisions, skipped = [], [], 0
    for sequence in sequences:
        if sequence.label not in labels:
            skipped += 1
            continue
        decision = {'file': f'nuisi:{sequence.name}', 'label': NUISI_LABELS.get(
            sequence.label, str(sequence.label))}
        try:
            episode = sequence_episode(sequence, settings)
        except Rejection as rejection:
            decisions.append({**decision, 'status': 'rejected', 'reason': rejection.reason,
                              'detail': rejection.detail})
            continue
        episodes.append(episode)
        decisions.append({**decision, **episode_decision(episode, settings.fps)})
    report = summary_report(episodes, decisions, settings, files_seen=1,
                            sequences_seen=len(sequences), selected=len(decisions),
                            skipped={'other_label': skipped} if skipped else {})
    return episodes, report
