"""`skeleton_replay`: recorded skeleton streams published as the camera would publish them.

Input: an NTU `.skeleton` file, a folder of them (played one after another with a gap,
so each is a new interaction), or a rosbag2 bag (mcap or sqlite3; its PoseArray or
MarkerArray camera topic). Frames go out at the recorded rate (`rate` 1.0), faster or
slower, or one per timer tick (`rate` 0), stamped on the graph's clock with the time
each was due.
"""
from pathlib import Path

from handshake_ros.core.messages import CameraBodies
from handshake_ros.core.throttled_log import DropCounter
from handshake_ros.nodes import topics
from handshake_ros.ntu.camera_frames import NTU_CAMERA_FRAME, ntu_camera_frames
from handshake_ros.ntu.file_names import SKELETON_SUFFIX
from handshake_ros.runtimes.port import ParameterSpec
from handshake_ros.wire.bags import read_bag
from handshake_ros.wire.errors import WireError

ROS_TYPES = {'pose_array': topics.POSE_ARRAY, 'marker_array': topics.MARKER_ARRAY}


def is_bag(path):
    path = Path(path)
    return (path.is_dir() and (path / 'metadata.yaml').is_file()) or \
        path.suffix in ('.mcap', '.db3')


def recorded_frames(path, gap_s=2.0, bag_topic='', frame_id=NTU_CAMERA_FRAME,
                    without_responder=False):
    """(seconds from the start, CameraBodies) of a file, folder of files or bag;
    `without_responder` leaves each NTU file's responder out (responder_placement)."""
    path = Path(path)
    if is_bag(path):
        start = None
        for name, ros_type, stamp, value in read_bag(path):
            if not isinstance(value, CameraBodies) or (bag_topic and name != bag_topic):
                continue
            start = stamp if start is None else start
            yield stamp - start, value
        return
    if path.suffix == SKELETON_SUFFIX:
        files = [path]
    else:       # the dataset builder imports scipy (a second of the node's start)
        from handshake_ros.dataset.build import skeleton_files
        files = skeleton_files(path)
    offset = 0.0
    for file in files:
        last = 0.0
        responder = responder_body_id(file) if without_responder else None
        for time, frame in ntu_camera_frames(file, frame_id):
            last = time
            yield offset + time, without_body(frame, responder)
        offset += last + gap_s


def responder_body_id(path):
    """The body id of the file's responder (ValueError naming the file without one)."""
    # Imported here: episode extraction loads scipy.signal, seconds of start-up.
    from handshake_ros.nodes.responder_placement import handshake_episode
    return int(handshake_episode(path).body_ids[1])


def without_body(frame, body_id):
    if body_id not in frame.body_ids:
        return frame
    keep = [i for i, body in enumerate(frame.body_ids) if body != body_id]
    return CameraBodies(frame.stamp, frame.frame_id, frame.layout,
                        tuple(frame.body_ids[i] for i in keep), frame.joints[keep])


#: exclude_body_ids value that leaves out each NTU file's responder.
RESPONDER = 'responder'


def _body_ids(text):
    if text.strip() == RESPONDER:
        return set()
    try:
        return {int(part) for part in text.split(',') if part.strip()}
    except ValueError:
        raise ValueError(f'skeleton_replay: exclude_body_ids must be comma-separated '
                         f'integers or {RESPONDER!r}, got {text!r}') from None


class SkeletonReplay:
    NAME = 'skeleton_replay'
    PARAMETERS = (
        ParameterSpec('input', '', 'An NTU .skeleton file, a folder of them, or a rosbag2 '
                      'bag (folder with metadata.yaml, or the .mcap/.db3 file).'),
        ParameterSpec('topic', '/skeleton/bodies', 'Topic to publish the camera bodies on.'),
        ParameterSpec('output_type', 'pose_array', 'pose_array (Kinect v2 / 15-joint '
                      'layouts) or marker_array (Azure Kinect K4ABT layout).',
                      choices=tuple(ROS_TYPES)),
        ParameterSpec('bag_topic', '', 'Camera topic to read from a bag; empty takes every '
                      'skeleton topic in it.'),
        ParameterSpec('rate', 1.0, 'Playback speed: 1 the recorded rate, 0 one frame per '
                      'tick (as fast as possible).', minimum=0.0, maximum=1000.0),
        ParameterSpec('tick_s', 1.0 / 30.0, 'Timer period of the player.',
                      minimum=1e-4, maximum=1.0),
        ParameterSpec('loop', False, 'Start again at the end (read at each end, so it '
                      'can be changed while playing).', dynamic=True),
        ParameterSpec('gap_s', 2.0, 'Pause between the files of a folder.',
                      minimum=0.0, maximum=600.0),
        ParameterSpec('frame_id', NTU_CAMERA_FRAME, 'Camera frame of NTU recordings (bags '
                      'keep their own).'),
        ParameterSpec('exclude_body_ids', '', 'Comma-separated body ids left out of the '
                      'stream (the recorded person the robot stands in for); a string, '
                      "as NTU ids exceed what a double holds exactly. 'responder': each NTU "
                      "file's responder (the person who did not start the reach)."),
        ParameterSpec('warn_period_s', 2.0, 'At most one warning per reason this often.',
                      minimum=0.0, maximum=3600.0),
        ParameterSpec('wait_for_subscribers', 1, 'Hold the first frame until the output '
                      'topic has this many subscribers (and wait_for_topics theirs), so no '
                      'frame is lost while DDS discovery completes; 0 plays at once.',
                      minimum=0, maximum=1000),
        ParameterSpec('wait_for_topics', '', 'Comma-separated topics that must also have '
                      'subscribers before playing, each NAME (one) or NAME:COUNT; the launch '
                      'files name the nodes downstream: /handshake/skeleton:2,'
                      '/handshake/prediction:1.'),
        ParameterSpec('wait_timeout_s', 30.0, 'Play anyway (with a warning) after waiting '
                      'this long for subscribers.', minimum=0.0, maximum=3600.0),
    )

    def __init__(self, port):
        self.port = port
        source = port.parameter('input')
        if not source or not Path(source).exists():
            raise FileNotFoundError(f'skeleton_replay: input {source!r} does not exist')
        self.source = Path(source)
        self.rate = port.parameter('rate')
        self.excluded = _body_ids(port.parameter('exclude_body_ids'))
        if port.parameter('exclude_body_ids').strip() == RESPONDER:
            if is_bag(self.source):
                raise ValueError(f"skeleton_replay: exclude_body_ids '{RESPONDER}' needs NTU "
                                 f'recordings; the bag {self.source} has no responder')
            if self.source.is_file():
                responder_body_id(self.source)      # no handshake in it: stop now, say why
        self.frames_published = 0
        self.finished = False
        self.drops = DropCounter(port.log, port.now, port.parameter('warn_period_s'))
        self._topic = topics.camera_topic(port.parameter('topic'),
                                          ROS_TYPES[port.parameter('output_type')])
        self._publish = port.publisher(self._topic)
        tick = port.parameter('tick_s')
        self._start(port.now() + tick)   # the first frame goes out at the first tick
        self._waiting = self._awaited_topics()
        self._wait_until = port.now() + port.parameter('wait_timeout_s')
        layout = self._pending[1].layout
        wanted = 'k4abt' if port.parameter('output_type') == 'marker_array' else None
        if (wanted and layout != wanted) or (not wanted and layout == 'k4abt'):
            raise ValueError(f'skeleton_replay: {self.source} holds {layout} skeletons, '
                             f'which cannot go out as {port.parameter("output_type")}; '
                             f'use output_type '
                             f'{"marker_array" if layout == "k4abt" else "pose_array"}')
        port.timer(tick, self._tick)

    def _start(self, first_frame_time):
        self._frames = recorded_frames(
            self.source, self.port.parameter('gap_s'), self.port.parameter('bag_topic'),
            self.port.parameter('frame_id'),
            self.port.parameter('exclude_body_ids').strip() == RESPONDER)
        self._started = first_frame_time
        self._pending = self._next()
        if self._pending is None:
            raise ValueError(f'skeleton_replay: {self.source} holds no skeleton frames')

    def _awaited_topics(self):
        """{topic name: subscribers to wait for} (empty: play at once)."""
        own = self.port.parameter('wait_for_subscribers')
        if own == 0:
            return {}
        awaited = {self._topic.name: own}
        for entry in self.port.parameter('wait_for_topics').split(','):
            name, _, count = entry.strip().partition(':')
            try:
                count = int(count) if count else 1
            except ValueError:
                count = -1
            if not name or count < 1:
                if entry.strip():
                    raise ValueError(f'skeleton_replay: wait_for_topics: {entry.strip()!r} '
                                     f'is not NAME or NAME:COUNT (COUNT >= 1)')
                continue
            awaited[name] = count
        return awaited

    def _ready(self):
        """Whether every awaited topic has its subscribers (or the wait timed out)."""
        missing = [f'{name} ({self.port.subscriber_count(name)} of {count})'
                   for name, count in self._waiting.items()
                   if self.port.subscriber_count(name) < count]
        if missing and self.port.now() < self._wait_until:
            return False
        if missing:
            waited = self.port.parameter('wait_timeout_s')
            self.port.log('warn', f'skeleton_replay: playing although after {waited:g} s '
                          f'these topics still lack subscribers: {", ".join(missing)}')
        self._waiting = {}
        self._started = self.port.now()    # the first frame goes out now
        return True

    def _tick(self):
        if self.finished or (self._waiting and not self._ready()):
            return
        elapsed = (self.port.now() - self._started) * self.rate
        sent = 0
        while self._pending is not None and (
                (self.rate > 0 and self._pending[0] <= elapsed + 1e-9) or
                (self.rate == 0 and sent == 0)):
            scheduled = self._started + self._pending[0] / self.rate if self.rate > 0 \
                else self.port.now()
            self._send(scheduled, self._pending[1])
            sent += 1
            self._pending = self._next()
        if self._pending is None:
            if self.port.parameter('loop'):
                self._start(self.port.now() + self.port.parameter('gap_s'))
            else:
                self.finished = True
                self.port.log('info', f'skeleton_replay: finished {self.source}: '
                              f'{self.frames_published} frames published')

    def _next(self):
        try:
            return next(self._frames, None)
        except ValueError as error:   # NtuFormatError, WireError: a broken recording
            self.port.log('error', f'skeleton_replay: stopped reading {self.source}: {error}')
            return None

    def _send(self, stamp, frame):
        """Publish one frame stamped with its scheduled time (frames sent in one tick at
        a high rate keep their own stamps)."""
        keep = [i for i, body in enumerate(frame.body_ids) if body not in self.excluded]
        try:
            self._publish(CameraBodies(stamp, frame.frame_id, frame.layout,
                                       tuple(frame.body_ids[i] for i in keep),
                                       frame.joints[keep]))
        except WireError as error:    # e.g. an NTU body id beyond what a marker id holds
            self.drops.drop('unencodable', f'{self._topic.name}: {error}')
            return
        self.frames_published += 1
