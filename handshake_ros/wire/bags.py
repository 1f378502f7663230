"""rosbag2 recording and replay of the graph's topics, through rosbags (no ROS needed).

Bags are written as ROS 2 Jazzy writes them (rosbag2 metadata version 9, CDR payloads,
message definitions in the file), so `ros2 bag play/info` and Foxglove open them, and
bags recorded on a robot replay here through the same converters the nodes use.
"""
import os
from pathlib import Path
import shutil
import struct
from typing import NamedTuple

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.serde import SerdeError

from handshake_ros.core.messages import CameraBodies
from handshake_ros.nodes.topics import GRAPH_TOPICS, NAOQI_JOINT_ANGLES, POSE_ARRAY
from handshake_ros.runtimes.port import QOS_RELIABLE, QOS_SENSOR, QOS_STREAM, Topic
from handshake_ros.wire.backend import to_nanoseconds
from handshake_ros.wire.cdr import from_cdr, to_cdr
from handshake_ros.wire.converters import can_decode, DEFAULT_DOMAIN
from handshake_ros.wire.errors import BagError, WireError
from handshake_ros.wire.typestore import jazzy_typestore

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
#: rosbag2 metadata version of ROS 2 Jazzy (rosbag2 0.26: QoS stored as a list, names).
BAG_VERSION = 9

_ZERO = QosTime(0, 0)   # rmw's "default" duration for deadline, lifespan and lease
#: Offered QoS recorded per topic kind, so `ros2 bag play` republishes with the same QoS.
OFFERED_QOS = {
    kind: Qos(QosHistory.KEEP_LAST, depth, reliability, QosDurability.VOLATILE, _ZERO, _ZERO,
              QosLiveliness.AUTOMATIC, _ZERO, False)
    for kind, depth, reliability in ((QOS_SENSOR, 5, QosReliability.BEST_EFFORT),
                                     (QOS_RELIABLE, 10, QosReliability.RELIABLE),
                                     (QOS_STREAM, 5, QosReliability.RELIABLE))
}

#: Topics a bag without a topic list is read with: the graph's own, by name.
KNOWN_TOPICS = {topic.name: topic for topic in (*GRAPH_TOPICS, NAOQI_JOINT_ANGLES)}


class BagRecorder:
    """Writes domain values to a new rosbag2 bag; use as a context manager.

    The bag is finalised (index, metadata.yaml) also when the block raises, so what was
    recorded before a failure or Ctrl-C stays readable.
    """

    def __init__(self, path, topics, storage='mcap'):
        self.path = Path(path)
        if storage not in STORAGES:
            raise ValueError(f'{self.path}: storage must be one of {", ".join(STORAGES)}, '
                             f'got {storage!r}')
        if self.path.exists() or self.path.is_symlink():
            raise FileExistsError(f'{self.path}: already exists; a recording never '
                                  f'overwrites, choose a new path')
        self.storage = storage
        self.topics = {}
        for topic in topics:
            if not isinstance(topic, Topic):
                raise TypeError(f'{self.path}: topics must be Topic objects, got {topic!r}')
            known = self.topics.get(topic.name)
            if known is not None and known != topic:
                raise ValueError(f'{self.path}: topic {topic.name} given twice with '
                                 f'different types')
            self.topics[topic.name] = topic
        self._writer = None
        self._connections = {}

    def __enter__(self):
        self.open()
        return self

    def __exit__(self, exc_type, exc, traceback):
        self.close()
        return False

    def open(self):
        if self._writer is not None:
            raise BagError(f'{self.path}: recorder is already open')
        typestore = jazzy_typestore()
        try:
            writer = Writer(self.path, version=BAG_VERSION,
                            storage_plugin=STORAGES[self.storage])
            writer.open()
        except WriterError as error:
            raise FileExistsError(f'{self.path}: {error}') from None
        try:
            for topic in self.topics.values():
                if topic.ros_type not in typestore.types:
                    raise WireError(f'{self.path}: topic {topic.name}: unknown message type '
                                    f'{topic.ros_type}')
                self._connections[topic.name] = writer.add_connection(
                    topic.name, topic.ros_type, typestore=typestore,
                    offered_qos_profiles=[OFFERED_QOS[topic.qos]])
        except BaseException:
            # Nothing recorded yet: leave no half-made bag behind.
            writer.abort()
            shutil.rmtree(self.path, ignore_errors=True)
            raise
        self._writer = writer

    def add_raw_topic(self, topic_name, ros_type, offered_qos):
        """Declare, on the open bag, a topic that has no domain type (e.g. /tf_static):
        its messages are given already serialised (`write_raw`)."""
        if self._writer is None:
            raise BagError(f'{self.path}: recorder is not open (use it in a with block)')
        if topic_name in self.topics or topic_name in self._connections:
            raise BagError(f'{self.path}: topic {topic_name} is already declared')
        self._connections[topic_name] = self._writer.add_connection(
            topic_name, ros_type, typestore=jazzy_typestore(),
            offered_qos_profiles=[offered_qos])

    def write_raw(self, topic_name, stamp_s, data):
        """Record CDR `data` on a topic declared by `add_raw_topic`."""
        if self._writer is None or topic_name in self.topics \
                or topic_name not in self._connections:
            raise BagError(f'{self.path}: {topic_name!r} is not an open raw topic')
        self._writer.write(self._connections[topic_name],
                           to_nanoseconds(stamp_s, f'{topic_name}: bag time'), data)

    def write(self, topic_name, stamp_s, value):
        """Record `value` on a declared topic at bag time `stamp_s` (seconds, >= 0)."""
        if self._writer is None:
            raise BagError(f'{self.path}: recorder is not open (use it in a with block)')
        topic = self.topics.get(topic_name)
        if topic is None:
            raise BagError(f'{self.path}: topic {topic_name!r} was not declared; declared: '
                           f'{", ".join(sorted(self.topics)) or "none"}')
        if not isinstance(value, topic.domain_type):
            raise WireError(f'{topic_name}: expected {topic.domain_type.__name__}, '
                            f'got {type(value).__name__}')
        stamp_ns = to_nanoseconds(stamp_s, f'{topic_name}: bag time')
        if stamp_ns < 0:
            raise WireError(f'{topic_name}: bag time must be >= 0 s, got {stamp_s}')
        data = to_cdr(value, topic.ros_type)    # before writing: a bad value leaves no trace
        self._writer.write(self._connections[topic_name], stamp_ns, data)

    def close(self):
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()


class BagMessage(NamedTuple):
    """One decoded message of a bag: a (topic_name, ros_type, stamp_s, value) tuple."""

    topic_name: str
    ros_type: str
    stamp_s: float      # bag (receive) time; the value's own stamp is its header stamp
    value: object


def _resolve(topic, available, path):
    """The Topic to read for a name or Topic; errors name the topic and the bag."""
    name = topic.name if isinstance(topic, Topic) else topic
    if not isinstance(name, str):
        raise TypeError(f'{path}: topics must be Topic objects or names, got {topic!r}')
    if name not in available:
        raise BagError(f'{path}: topic {name} is not in the bag; it has '
                       f'{", ".join(sorted(available)) or "no topics"}')
    ros_type = available[name]
    if isinstance(topic, Topic):
        if topic.ros_type != ros_type:
            raise BagError(f'{path}: topic {name} holds {ros_type}, not {topic.ros_type}')
    else:
        topic = _default_topic(name, ros_type)
    if topic is None or not can_decode(topic.domain_type, ros_type):
        raise BagError(f'{path}: topic {name}: {ros_type} cannot be decoded '
                       f'(supported: {", ".join(sorted(DEFAULT_DOMAIN))})')
    return topic


def _default_topic(name, ros_type):
    """How a topic is read without a topic list: by graph name, else by its ROS type."""
    known = KNOWN_TOPICS.get(name)
    if known is not None and known.ros_type == ros_type:
        return known
    domain_type = DEFAULT_DOMAIN.get(ros_type)
    return None if domain_type is None else Topic(name, domain_type, ros_type)


def _storage_path(path):
    """The path rosbags opens: the bag itself, or the one storage file of a bare directory."""
    if not path.exists():
        raise FileNotFoundError(f'{path}: no such rosbag2 bag (a directory with metadata.yaml, '
                                f'or a .mcap/.db3 file)')
    if path.is_dir() and not (path / 'metadata.yaml').exists():
        files = sorted(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
        if len(files) != 1:
            raise BagError(f'{path}: no metadata.yaml and {len(files)} .mcap/.db3 files; '
                           f'cannot tell which is the bag')
        return files[0]
    return path


def _open_reader(path):
    try:
        reader = Reader(_storage_path(path))
        reader.open()
    except (FileNotFoundError, BagError):
        raise
    except (ReaderError, OSError, KeyError, ValueError, TypeError, AssertionError,
            struct.error, SerdeError) as error:
        raise BagError(f'{path}: not a readable rosbag2 bag: {error}') from error
    return reader


def bag_topics(path):
    """{topic name: ROS type} of a bag; BagError if a topic holds several types."""
    path = Path(os.fspath(path))
    reader = _open_reader(path)
    try:
        available = {}
        for connection in reader.connections:
            if available.setdefault(connection.topic, connection.msgtype) != \
                    connection.msgtype:
                raise BagError(f'{path}: topic {connection.topic} holds several types')
        return available
    finally:
        reader.close()


def read_bag(path, topics=None, on_bad_message=None):
    """Stream (topic_name, ros_type, stamp_s, value) of a bag in time order.

    `path` is a bag directory (metadata.yaml) or its .mcap/.db3 file. `topics` (Topic
    objects or names) selects topics and fixes their domain types; a listed topic that is
    missing or cannot be decoded is an error. With topics=None every decodable topic is
    read (graph topics by name, others by ROS type, see converters.DEFAULT_DOMAIN) and the
    rest skipped. stamp_s is the bag's receive time; the value carries its header stamp.
    The bag and the topic list are checked here; messages are read lazily, one at a time.
    A message that does not decode ends the stream with a BagError naming its topic and
    index on that topic, unless `on_bad_message(BagError)` is given: then it is told and
    the message skipped, so one bad message does not cost a long recording.
    """
    path = Path(os.fspath(path))
    available = bag_topics(path)
    chosen = {}
    if topics is None:
        for name, ros_type in available.items():
            topic = _default_topic(name, ros_type)
            if topic is not None and can_decode(topic.domain_type, ros_type):
                chosen[name] = topic
    else:
        for topic in [topics] if isinstance(topics, (str, Topic)) else topics:
            resolved = _resolve(topic, available, path)
            chosen[resolved.name] = resolved
    return _messages(path, chosen, on_bad_message)


def _messages(path, chosen, on_bad_message=None):
    if not chosen:
        return
    reader = _open_reader(path)
    indices = dict.fromkeys(chosen, -1)
    try:
        connections = [c for c in reader.connections if c.topic in chosen]
        stream = reader.messages(connections=connections)
        while True:
            try:
                connection, stamp_ns, data = next(stream)
            except StopIteration:
                return
            except (ReaderError, SerdeError, OSError, ValueError, KeyError, struct.error,
                    AssertionError) as error:
                raise BagError(f'{path}: corrupt bag: {error}') from error
            topic = chosen[connection.topic]
            indices[topic.name] += 1
            try:
                value = from_cdr(data, topic.ros_type, topic.domain_type)
            except WireError as error:
                bad = BagError(f'{path}: topic {topic.name} message {indices[topic.name]} '
                               f'at {stamp_ns / 1e9:.9f} s: {error}')
                if on_bad_message is None:
                    raise bad from error
                on_bad_message(bad)
                continue
            yield BagMessage(topic.name, topic.ros_type, stamp_ns / 1e9, value)
    finally:
        reader.close()


def write_camera_bag(path, frames, topic='/skeleton/bodies', ros_type=POSE_ARRAY,
                     storage='mcap'):
    """Record camera frames (CameraBodies) at their own stamps; returns the frame count.

    Tests and demos use it to turn a recording (e.g. a synthetic NTU file) into the
    tracker input a robot would have recorded.
    """
    camera = Topic(topic, CameraBodies, ros_type, QOS_SENSOR)
    count = 0
    with BagRecorder(path, [camera], storage=storage) as recorder:
        for frame in frames:
            recorder.write(topic, frame.stamp, frame)
            count += 1
    return count
