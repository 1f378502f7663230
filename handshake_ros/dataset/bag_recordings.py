"""rosbag2 recordings of a camera skeleton topic as training data, one episode per handshake.

A lab records its own handshakes with its robot's camera (`ros2 bag record`); this reads
such a bag into the recording an NTU file gives extraction (frames of bodies with 25
Kinect v2 joint slots and tracking states), so the same rules (`extract_episode`) decide
what is kept and why not. The message decoding is the graph's (wire/converters.py), and
bodies are followed as skeleton_ingest follows them: by the tracker's ids (K4ABT
MarkerArray) or by proximity (PoseArray carries none, core.partner_selection.ProximityIds).

What a bag lacks and an NTU file has:
- Tracking states: a joint is tracked (2) when the message reports it and untracked (0)
  when it is NaN or absent; its position is then the nearest reported one of that body,
  as Kinect reports a guess, so the filters see no NaN. Slots of a 15- or 32-joint layout
  that have no Kinect v2 counterpart (knees, feet, hand tips) are never reported.
- A fixed rate: frames are placed on the camera's time grid from the header stamps (the
  bag's receive time where a message has no header or the stamps do not increase); a
  stamp gap of n frame periods leaves n - 1 frames with nobody, so a person missing
  mid-reach is `missing_body` as in NTU.
- One handshake per file: a bag may hold several one after another. It is cut between
  handshakes where the two people's hands are farthest apart after parting.
Joints stay in the message's frame (header frame_id, e.g. a K4ABT `depth_camera_link`,
an optical frame): extraction and the body frame the learner uses do not depend on it.
"""
from dataclasses import dataclass, replace
import os
from pathlib import Path
import statistics

import numpy as np
from scipy.ndimage import median_filter

from handshake_ros.core.frame_validation import DEFAULT_MAX_JOINT_SPEED
from handshake_ros.core.k4abt_joints import to_upper_body
from handshake_ros.core.kinect_joints import KINECT, NUM_KINECT_JOINTS, UPPER_BODY_INDICES
from handshake_ros.core.partner_selection import ProximityIds
from handshake_ros.dataset.extraction import (_fill_gaps, extract_episode, RecordingName,
                                              Rejection, shifted)
from handshake_ros.nodes.skeleton_replay import is_bag
from handshake_ros.nodes.topics import camera_topic, MARKER_ARRAY, POSE_ARRAY
from handshake_ros.ntu.skeleton_file import NtuBody, NtuFrame, NtuRecording
from handshake_ros.wire.bags import bag_topics, KNOWN_TOPICS, read_bag
from handshake_ros.wire.errors import BagError

CAMERA_TYPES = (POSE_ARRAY, MARKER_ARRAY)
#: Performer ids of bags start above this: NTU names hold performers 1..999 only.
BAG_PERFORMER_BASE = 1000
#: Frame rates a body tracker runs at (Azure Kinect 5-30 Hz, Kinect v2 30 Hz, mocap more).
MIN_FPS, MAX_FPS = 5.0, 240.0
#: Bags of one episode file must agree on their rate this closely (the file has one fps).
RATE_TOLERANCE = 0.05
#: Hands that met have parted once farther apart than this times max_contact_distance.
RELEASE_FACTOR = 2.0
#: Between two handshakes the cut is the middle of the frames whose hand distance is
#: within this share of the largest: the idle stretch after retracting, before reaching.
FAR_SHARE = 0.9
_HANDS = (KINECT['HandRight'], KINECT['HandLeft'])


def find_bags(paths):
    """The bags of `paths` (bags, or folders searched for bags), in a stable order."""
    bags = []
    for path in map(Path, paths):
        if is_bag(path):
            if not path.exists():
                raise FileNotFoundError(f'bag {path} does not exist')
            bags.append(path)
        elif path.is_dir():
            found = _bags_under(path)
            if not found:
                raise FileNotFoundError(f'no rosbag2 bags (folders with metadata.yaml, '
                                        f'.mcap or .db3 files) under {path}')
            bags.extend(found)
        else:
            raise FileNotFoundError(f'bag {path} does not exist or is not a rosbag2 bag '
                                    f'(a folder with metadata.yaml, a .mcap or .db3 file, or '
                                    f'a folder of them)')
    return bags


def _bags_under(folder):
    found = []
    for entry in sorted(folder.iterdir()):
        if is_bag(entry):
            found.append(entry)
        elif entry.is_dir():
            found.extend(_bags_under(entry))
    return found


def camera_topic_in(path, name=None):
    """The camera Topic to read: `name`, or the bag's one skeleton-typed topic."""
    available = bag_topics(path)
    listed = ', '.join(f'{n} ({t})' for n, t in sorted(available.items())) or 'no topics'
    if name:
        if name not in available:
            raise BagError(f'{path}: topic {name} is not in the bag; it has {listed}')
        if available[name] not in CAMERA_TYPES:
            raise BagError(f'{path}: topic {name} holds {available[name]}, not camera '
                           f'skeletons ({" or ".join(CAMERA_TYPES)})')
        if name in KNOWN_TOPICS:
            raise BagError(f'{path}: topic {name} is an output of the handshake nodes, not '
                           f'a camera topic')
        return camera_topic(name, available[name])
    candidates = sorted(n for n, t in available.items()
                        if t in CAMERA_TYPES and n not in KNOWN_TOPICS)
    if len(candidates) != 1:
        what = ('no skeleton topic' if not candidates
                else f'{len(candidates)} skeleton topics ({", ".join(candidates)})')
        raise BagError(f'{path}: {what} ({" or ".join(CAMERA_TYPES)}); it has {listed}; '
                       f'name the camera topic with --topic')
    return camera_topic(candidates[0], available[candidates[0]])


@dataclass
class CameraStream:
    """One bag's camera topic on the camera's time grid (frames of NtuBody)."""

    path: Path
    topic: str
    ros_type: str
    frame_id: str
    layout: str
    fps: float
    clock: str                # 'header' stamps, or 'bag' receive time
    recording: NtuRecording
    messages: int             # on the topic, decodable or not
    bad_messages: list        # one line per message left out
    gap_frames: int           # frames with no message (stamp gaps)

    def summary(self):
        return {'bag': str(self.path), 'topic': self.topic, 'type': self.ros_type,
                'frame_id': self.frame_id, 'layout': self.layout,
                'fps': round(self.fps, 3), 'clock': self.clock, 'messages': self.messages,
                'frames': len(self.recording.frames), 'gap_frames': self.gap_frames,
                'bad_messages': len(self.bad_messages),
                'first_bad_message': self.bad_messages[0] if self.bad_messages else None}


def read_camera_stream(path, topic=None):
    """The camera topic of a bag (name or None for its only one) as a CameraStream.

    BagError (naming bag, topic and message) when the bag cannot be read, the topic is
    not there or not a camera type, or no message of it decodes; single messages that do
    not decode, or change layout or frame, are left out and listed in `bad_messages`.
    """
    path = Path(os.fspath(path))
    topic = camera_topic_in(path, topic)
    bad = []
    good = []                 # (index on the topic, bag time, CameraBodies)
    layout = frame_id = None
    for message in read_bag(path, [topic], on_bad_message=lambda error: bad.append(str(error))):
        index = len(good) + len(bad)
        value = message.value
        where = f'{path}: topic {topic.name} message {index} at {message.stamp_s:.9f} s'
        if len(value.body_ids):
            if layout is None:
                layout = value.layout
            elif value.layout != layout:
                bad.append(f'{where}: {value.layout} bodies in a {layout} stream')
                continue
        if _has_header(value):
            if frame_id is None:
                frame_id = value.frame_id
            elif value.frame_id != frame_id:
                bad.append(f'{where}: frame {value.frame_id!r}, the stream is in '
                           f'{frame_id!r}')
                continue
        good.append((index, message.stamp_s, value))
    total = len(good) + len(bad)
    if not good:
        raise BagError(bad[0] if bad else f'{path}: topic {topic.name} has no messages')
    if len(good) < 2:
        raise BagError(f'{path}: topic {topic.name}: only one of {total} messages decodes; '
                       f'the frame rate needs two')
    times, clock = _frame_times(good)
    fps = _frame_rate(times, path, topic.name)
    slots = _grid_slots(times, fps)
    frames = _frames(good, times, slots, layout or 'kinect_v2')
    return CameraStream(path=path, topic=topic.name, ros_type=topic.ros_type,
                        frame_id=frame_id or '', layout=layout or '', fps=fps, clock=clock,
                        recording=NtuRecording(frames, str(path)), messages=total,
                        bad_messages=bad, gap_frames=len(frames) - len(good))


def _has_header(value):
    # The wire gives a MarkerArray without joint markers stamp 0 and no frame.
    return value.layout != 'k4abt' or len(value.body_ids) > 0


def _frame_times(good):
    """Seconds of each message: header stamps if they increase, else bag receive time.

    Messages without a header take their bag time plus the median header-minus-bag offset.
    """
    bag = np.array([t for _, t, _ in good])
    header = np.array([v.stamp if _has_header(v) else np.nan for _, _, v in good])
    known = np.isfinite(header)
    if known.sum() >= 2 and np.all(np.diff(header[known]) > 0):
        offset = np.median(header[known] - bag[known])
        return np.where(known, header, bag + offset), 'header'
    return bag, 'bag'


def _frame_rate(times, path, topic):
    steps = np.diff(times)
    steps = steps[steps > 0]
    if not len(steps):
        raise BagError(f'{path}: topic {topic}: every message has the same stamp; no frame '
                       f'rate')
    fps = round(1.0 / float(np.median(steps)), 3)   # further digits are stamp jitter
    if not MIN_FPS <= fps <= MAX_FPS:
        raise BagError(f'{path}: topic {topic}: {fps:.2f} frames per second from the stamps, '
                       f'outside what a body tracker gives ({MIN_FPS:g}-{MAX_FPS:g})')
    return fps


def _grid_slots(times, fps):
    """Frame index of each message: one period on from the last, more across a gap."""
    steps = np.maximum(1, np.rint(np.diff(times) * fps)).astype(np.int64)
    return np.concatenate([[0], np.cumsum(steps)])


class JumpTolerantIds:
    """Ids for PoseArray bodies: ProximityIds, except that a body which moved farther than
    a human can in one frame keeps its id when it is the only new body and one person of
    the last message is missing. That is a tracking jump: extraction rejects it as a
    discontinuity, as it does in an NTU file, where Kinect keeps the id; a new id would
    make it a missing person."""

    def __init__(self):
        self._proximity = ProximityIds(DEFAULT_MAX_JOINT_SPEED)
        self._alias = {}          # proximity id -> the id it continues
        self._known = set()
        self._last = ()

    def assign(self, stamp, upper_body):
        raw = self._proximity.assign(stamp, upper_body)
        fresh = [i for i, r in enumerate(raw) if r not in self._known]
        self._known.update(raw)
        ids = [self._alias.get(r, r) for r in raw]
        gone = [i for i in self._last if i not in ids]
        if len(fresh) == 1 and len(gone) == 1 and len(raw) == len(self._last):
            self._alias[raw[fresh[0]]] = ids[fresh[0]] = gone[0]
        for k, r in enumerate(raw):
            if ids.count(ids[k]) > 1 and ids[k] != r:   # the person it stood for is back
                del self._alias[r]
                ids[k] = r
        self._last = tuple(ids)
        return self._last


def _frames(good, times, slots, layout):
    """NtuFrames on the grid, bodies by the tracker's ids or by proximity (PoseArray)."""
    by_proximity = JumpTolerantIds() if layout != 'k4abt' else None
    tracks = {}               # body id -> ([slot], [(25, 3)])
    for (_, _, value), time, slot in zip(good, times, slots):
        joints = np.asarray(value.joints, dtype=float)
        joints = np.where(np.isfinite(joints).all(axis=-1, keepdims=True), joints, np.nan)
        seen = np.isfinite(joints).all(axis=-1).any(axis=-1)    # reported at all
        joints, ids = joints[seen], [i for i, s in zip(value.body_ids, seen) if s]
        upper = to_upper_body(value.layout, joints)
        if by_proximity is not None:
            ids = by_proximity.assign(time, upper)
        if value.layout == 'kinect_v2':
            kinect = joints
        else:
            kinect = np.full((len(joints), NUM_KINECT_JOINTS, 3), np.nan)
            kinect[:, UPPER_BODY_INDICES] = upper
        for body_id, body in zip(ids, kinect):
            frames, bodies = tracks.setdefault(int(body_id), ([], []))
            frames.append(int(slot))
            bodies.append(body)
    frames = [NtuFrame([]) for _ in range(int(slots[-1]) + 1)]
    for body_id, (slot_list, bodies) in sorted(tracks.items()):
        xyz = np.stack(bodies)
        tracked = np.isfinite(xyz).all(axis=-1)
        xyz = _filled(xyz, tracked)
        for slot, position, states in zip(slot_list, xyz, tracked):
            frames[slot].bodies.append(_body(body_id, position, states))
    return frames


def _filled(xyz, tracked):
    """Joints a body's message left out take its nearest reported position of that joint;
    a joint never reported takes the centroid of the frame's reported joints."""
    filled = xyz.copy()
    for joint in range(xyz.shape[1]):
        if tracked[:, joint].any():
            filled[:, joint] = _fill_gaps(xyz[:, joint], tracked[:, joint])
    centroid = np.nanmean(np.where(tracked[..., None], xyz, np.nan), axis=1)
    return np.where(np.isfinite(filled), filled, centroid[:, None])


def _body(body_id, xyz, tracked):
    return NtuBody(body_id=body_id, clipped_edges=0, hand_left_confidence=0,
                   hand_left_state=0, hand_right_confidence=0, hand_right_state=0,
                   is_restricted=0, lean=np.zeros(2), tracking_state=2, xyz=xyz,
                   depth_xy=np.zeros((NUM_KINECT_JOINTS, 2)),
                   color_xy=np.zeros((NUM_KINECT_JOINTS, 2)),
                   orientation_wxyz=np.tile([1.0, 0.0, 0.0, 0.0], (NUM_KINECT_JOINTS, 1)),
                   joint_tracking=np.where(tracked, 2, 0).astype(np.int8))


def closest_hands(frames):
    """Per frame, the distance (m) of the closest hands of two different people; NaN in
    frames with fewer than two people. Frame by frame: a long bag has many short tracks."""
    closest = np.full(len(frames), np.nan)
    for k, frame in enumerate(frames):
        count = len(frame.bodies)
        if count >= 2:
            hands = np.stack([body.xyz[list(_HANDS)] for body in frame.bodies])  # (B, 2, 3)
            gaps = np.linalg.norm(hands[:, None, :, None] - hands[None, :, None], axis=-1)
            gaps[np.arange(count), np.arange(count)] = np.inf      # a person's own hands
            closest[k] = gaps.min()
    return closest


def interaction_bounds(frames, settings):
    """(start, stop) frame ranges that each hold one meeting of hands (all frames if none).

    Hands meet when the closest hands of two people (median-filtered as extraction does)
    come within max_contact_distance, and part when they are RELEASE_FACTOR times that
    apart again; frames with fewer than two people neither start nor end a meeting.
    """
    raw = closest_hands(frames)
    missing = np.isnan(raw)
    distance = median_filter(np.where(missing, np.inf, raw), size=settings.median_window,
                             mode='nearest')
    distance[missing] = np.nan
    release = RELEASE_FACTOR * settings.max_contact_distance
    meetings, start = [], None
    for k, value in enumerate(distance):
        if np.isnan(value):
            continue
        if start is None and value <= settings.max_contact_distance:
            start = k
        elif start is not None and value > release:
            meetings.append((start, k))
            start = None
    if start is not None:
        meetings.append((start, len(frames)))
    cuts = [_cut(distance, parted, next_start)
            for (_, parted), (next_start, _) in zip(meetings, meetings[1:])]
    edges = [0, *cuts, len(frames)]
    return list(zip(edges[:-1], edges[1:]))


def _cut(distance, parted, next_meeting):
    """Where to cut between a parting and the next meeting: the middle of the far stretch."""
    gap = distance[parted:next_meeting]
    if np.isnan(gap).all():
        return (parted + next_meeting) // 2
    far = np.flatnonzero(gap >= FAR_SHARE * np.nanmax(gap))
    return parted + (int(far[0]) + int(far[-1])) // 2


def extract_interactions(stream, performer, settings):
    """Episodes and per-interaction decisions of one CameraStream (frames of the bag)."""
    settings = settings.at_rate(stream.fps)
    episodes, decisions = [], []
    notes = {'ignored_bodies': 0, 'body_order_changed': 0}
    frames = stream.recording.frames
    for number, (start, stop) in enumerate(interaction_bounds(frames, settings), start=1):
        # A bag names no setup or camera (0); replication is the handshake's number.
        name = RecordingName(f'{stream.path.name}#{number}', performer,
                             replication=number)
        decision = {'file': str(stream.path), 'interaction': number,
                    'frames': [start, stop - 1]}
        try:
            episode, found = extract_episode(
                NtuRecording(frames[start:stop], f'{stream.path}#{number}'), name, settings)
        except Rejection as rejection:
            decisions.append({**decision, 'status': 'rejected', 'reason': rejection.reason,
                              'detail': rejection.detail})
            continue
        episode = shifted(episode, start)
        notes['ignored_bodies'] += found['ignored_bodies']
        notes['body_order_changed'] += int(found['body_order_changed'])
        episodes.append(episode)
        decisions.append({**decision, 'status': 'episode', 'onset_frame': episode.onset_frame,
                          'contact_frame': episode.contact_frame,
                          'onset_s': round(episode.onset_frame / stream.fps, 3),
                          'contact_s': round(episode.contact_frame / stream.fps, 3),
                          'episode_frames': len(episode.joints),
                          'body_ids': list(episode.body_ids),
                          'ignored_bodies': found['ignored_bodies']})
    return episodes, decisions, notes


def bag_performers(count, given=()):
    """Performer id per bag: one new id each (above NTU's), or the one given for all, or
    one given per bag."""
    given = list(given or ())
    if not given:
        return [BAG_PERFORMER_BASE + k for k in range(1, count + 1)]
    for value in given:
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f'--performer must be a positive integer, got {value!r}')
    if len(given) == 1:
        return given * count
    if len(given) != count:
        raise ValueError(f'{len(given)} --performer values for {count} bags; give one for '
                         f'all bags or one per bag, in the order of --bag')
    return given


def build_bag_dataset(bags, settings, topic=None, performers=(), progress=None):
    """Episodes, the report dict and the frame rate of the bags' handshakes.

    The bags' rates must agree within RATE_TOLERANCE: an episode file has one fps.
    """
    ids = bag_performers(len(bags), performers)
    episodes, decisions, summaries = [], [], []
    notes = {'ignored_bodies': 0, 'body_order_changed': 0, 'bad_messages': 0,
             'gap_frames': 0}
    for path, performer in zip(bags, ids):
        if progress is not None:
            progress(Path(path).name)
        stream = read_camera_stream(path, topic)
        found, bag_decisions, bag_notes = extract_interactions(stream, performer, settings)
        episodes.extend(found)
        decisions.extend(bag_decisions)
        summaries.append({**stream.summary(), 'performer': performer,
                          'interactions': len(bag_decisions), 'episodes': len(found)})
        for key, value in bag_notes.items():
            notes[key] += value
        notes['bad_messages'] += len(stream.bad_messages)
        notes['gap_frames'] += stream.gap_frames
    rates = [s['fps'] for s in summaries]
    fps = statistics.median(rates)
    if any(abs(rate - fps) > RATE_TOLERANCE * fps for rate in rates):
        listed = ', '.join(f'{s["bag"]} {s["fps"]:.2f} Hz' for s in summaries)
        raise ValueError(f'the bags were recorded at different frame rates ({listed}); an '
                         f'episode file has one, so make one per rate')
    rejected = {}
    for decision in decisions:
        if decision['status'] == 'rejected':
            rejected[decision['reason']] = rejected.get(decision['reason'], 0) + 1
    lengths = [len(e.joints) for e in episodes]
    report = {
        'bags_seen': len(bags),
        'interactions': len(decisions),
        'episodes': len(episodes),
        'rejected': dict(sorted(rejected.items())),
        'notes': notes,
        'performers': sorted({e.performer for e in episodes}),
        'frames_per_episode': {
            'median': statistics.median(lengths) if lengths else None,
            'min': min(lengths, default=None), 'max': max(lengths, default=None)},
        'settings': replace(settings, fps=fps).as_dict(),
        'bags': summaries,
        'files': decisions,
    }
    return episodes, report, fps


def describe(report):
    """The one-line summary `handshake dataset --bag` prints."""
    rejected = ', '.join(f'{k} {v}' for k, v in report['rejected'].items()) or 'none'
    frames = {s['frame_id'] or '(none)' for s in report['bags']}
    return (f'{report["bags_seen"]} bags, {report["interactions"]} handshakes seen, '
            f'{report["episodes"]} episodes (camera frame {", ".join(sorted(frames))}, '
            f'{report["settings"]["fps"]:.4g} fps); rejected: {rejected}; bad messages left '
            f'out: {report["notes"]["bad_messages"]}')
