"""The simulated handshake graph: replay -> ingest -> predictor -> conditioner -> fake robot,
all in the in-process runtime, as `handshake replay`, `handshake demo` and the
integration tests run it.

Where the robot stands: as in the closed-loop evaluation, the robot takes the place of
the recording's responder (the person who did not start the reach), shifted by the
profile's placement. For an NTU recording the camera extrinsic of skeleton_ingest is
computed from that; a bag carries no responder, so its extrinsic comes from the bag's
own /tf_static (which a recording of this graph holds), else from the parameters.

A recording of the graph (GraphRecording) is one mcap file as a robot would have
written it: wall-clock stamps and the camera pose on /tf_static.
"""
from collections import defaultdict, deque
from dataclasses import replace
import os
from pathlib import Path
import shutil
import tempfile
import time as wall_time

import numpy as np
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import Reader
from scipy.spatial.transform import Rotation

from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.messages import CameraBodies
from handshake_ros.evaluation.closed_loop import is_reachable, reach_metrics
from handshake_ros.nodes.promp_conditioner import PrompConditioner
from handshake_ros.nodes.responder_placement import recording_truth
from handshake_ros.nodes.skeleton_ingest import SkeletonIngest
from handshake_ros.nodes.skeleton_replay import is_bag, recorded_frames
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.inprocess import InProcessGraph
from handshake_ros.runtimes.parameters_file import load_parameters_file, parameters_for
from handshake_ros.wire.bags import bag_topics, BagRecorder
from handshake_ros.wire.cdr import backend, deserialize, serialize

HAND = UPPER['HandRight']
SIMULATION_NODES = ('skeleton_replay', 'skeleton_ingest', 'hand_predictor',
                    'promp_conditioner', 'fake_robot')


def simulation_graph(source, robot='pepper', parameters=None, overrides=None, wire=True,
                     timings=False):
    """An InProcessGraph with the simulation nodes; `overrides` maps node -> parameters
    (over the parameters file, like a launch file's overrides)."""
    overrides = {name: dict(values) for name, values in (overrides or {}).items()}
    overrides.setdefault('skeleton_replay', {}).setdefault('input', str(source))
    for name in ('skeleton_ingest', 'promp_conditioner', 'fake_robot'):
        overrides.setdefault(name, {}).setdefault('robot', robot)
    graph = InProcessGraph(parameters, wire=wire, timings=timings)
    try:
        for name in SIMULATION_NODES:
            graph.add_node(name, overrides.get(name))
    except BaseException:
        graph.close()
        raise
    return graph


def camera_overrides(truth):
    return {'skeleton_ingest': {'camera_xyz': truth.camera_xyz,
                                'camera_rpy': truth.camera_rpy},
            'skeleton_replay': {'exclude_body_ids': str(truth.responder_body_id)}}


def merge_overrides(*blocks):
    merged = {}
    for block in blocks:
        for node, values in (block or {}).items():
            merged.setdefault(node, {}).update(values)
    return merged


# --- the camera pose of a bag ----------------------------------------------------------

#: Where tf2 keeps transforms that never change, and what it sends on it.
TF_STATIC = '/tf_static'
TF_MESSAGE = 'tf2_msgs/msg/TFMessage'
_ZERO = QosTime(0, 0)
#: tf2_ros StaticTransformBroadcaster's QoS: reliable, transient local (latched), depth 1,
#: so `ros2 bag play` offers the transforms to late subscribers as tf2 does.
TF_STATIC_QOS = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE,
                    QosDurability.TRANSIENT_LOCAL, _ZERO, _ZERO, QosLiveliness.AUTOMATIC,
                    _ZERO, False)
#: The skeleton_ingest parameters that set its camera pose; an override of any wins.
CAMERA_POSE_PARAMETERS = ('camera_xyz', 'camera_rpy', 'responder_recording', 'use_tf')


def static_transforms(path):
    """{(parent, child): (R, t)} of a bag's /tf_static, p_parent = R p_child + t (later
    messages win); empty without the topic."""
    if bag_topics(path).get(TF_STATIC) != TF_MESSAGE:
        return {}
    transforms = {}
    with Reader(path) as reader:
        connections = [c for c in reader.connections if c.topic == TF_STATIC]
        for _, _, data in reader.messages(connections=connections):
            for item in deserialize(data, TF_MESSAGE).transforms:
                q, v = item.transform.rotation, item.transform.translation
                transforms[(item.header.frame_id, item.child_frame_id)] = (
                    Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix(),
                    np.array([v.x, v.y, v.z]))
    return transforms


def chained_transform(transforms, target, source):
    """(R, t) with p_target = R p_source + t through the transforms, either way round, or
    None when no chain links the two frames."""
    links = defaultdict(list)
    for (parent, child), (rotation, translation) in transforms.items():
        links[parent].append((child, rotation, translation))
        links[child].append((parent, rotation.T, -rotation.T @ translation))
    poses, queue = {target: (np.eye(3), np.zeros(3))}, deque([target])
    while queue:
        frame = queue.popleft()
        rotation, translation = poses[frame]
        for other, r, t in links[frame]:
            if other not in poses:
                poses[other] = (rotation @ r, rotation @ t + translation)
                queue.append(other)
    return poses.get(source)


def _node_values(node, parameters, overrides):
    """The parameters node `node` gets from a file (path or loaded) and the overrides."""
    if parameters is not None and not isinstance(parameters, dict):
        parameters = load_parameters_file(parameters)
    values = parameters_for(node, parameters or {})
    values.update((overrides or {}).get(node, {}))
    return values


def bag_camera_pose(path, profile, parameters=None, overrides=None):
    """skeleton_ingest's camera_xyz / camera_rpy from the bag's /tf_static (the camera frame
    of its first skeleton frame to the base frame), or None."""
    replay = _node_values('skeleton_replay', parameters, overrides)
    first = next(recorded_frames(path, bag_topic=replay.get('bag_topic', '')), None)
    if first is None or not first[1].frame_id:
        return None
    base = _node_values(SkeletonIngest.NAME, parameters, overrides).get('base_frame') or \
        profile.base_frame
    pose = chained_transform(static_transforms(path), base, first[1].frame_id)
    if pose is None:
        return None
    rotation, translation = pose
    return {'camera_xyz': [float(v) for v in translation],
            'camera_rpy': [float(v) for v in Rotation.from_matrix(rotation).as_euler('xyz')]}


# --- recording ---------------------------------------------------------------------------

class GraphRecording:
    """Every topic of a graph in one mcap file, as a robot would have recorded it.

    What `ros2 bag play FILE` and Foxglove open: bag and header stamps on the wall clock
    (`start_s`, default now, plus the graph's time, which starts at 0 s: a viewer would
    show 1970), and on /tf_static, before a camera frame's first message, the camera's
    pose in the robot base frame as the ingest uses it, so a viewer relates the camera
    and base frames and a replay of the file finds its camera pose again. The bag is
    written in a hidden folder beside `path` and only its mcap file moved to `path` at the
    end (after a failure too: what was recorded stays), so `path` never holds half a bag
    and an existing file is never replaced. Use as a context manager; write() is a tap.
    """

    def __init__(self, path, topics, base_frame, camera_pose, start_s=None):
        """`camera_pose(frame_id, stamp)` -> (R, t) (p_base = R p_camera + t) or None."""
        self.path = Path(path)
        if self.path.suffix != '.mcap':
            raise ValueError(f'{self.path}: a recording is one mcap file; name it *.mcap')
        if self.path.exists() or self.path.is_symlink():
            raise FileExistsError(f'{self.path}: already exists; a recording never '
                                  f'overwrites, choose a new path')
        if not self.path.parent.is_dir():
            raise FileNotFoundError(f'{self.path}: folder {self.path.parent} does not exist')
        self.start_s = float(round(wall_time.time() if start_s is None else start_s, 6))
        self.base_frame = base_frame
        self.camera_pose = camera_pose
        self.counts = defaultdict(int)
        self._framed = set()
        self._topics = list(topics)
        self._folder = self._recorder = None

    def __enter__(self):
        self._folder = Path(tempfile.mkdtemp(prefix=f'.{self.path.name}.',
                                             dir=self.path.parent))
        self._recorder = BagRecorder(self._folder / 'bag', self._topics)
        try:
            self._recorder.open()
            # A raw topic: no graph node publishes TFMessage, so it has no domain type.
            self._recorder.add_raw_topic(TF_STATIC, TF_MESSAGE, TF_STATIC_QOS)
        except BaseException:
            self._recorder.close()
            shutil.rmtree(self._folder, ignore_errors=True)
            raise
        return self

    def write(self, topic, time, value):
        """Record one publication of the graph (graph time `time`)."""
        stamp = self.start_s + time
        if isinstance(value, CameraBodies) and value.frame_id not in self._framed:
            self._framed.add(value.frame_id)
            pose = self.camera_pose(value.frame_id, value.stamp)
            if pose is not None:
                self._write_static(stamp, value.frame_id, *pose)
        self._recorder.write(topic.name, stamp, replace(value,
                                                        stamp=self.start_s + value.stamp))
        self.counts[topic.name] += 1

    def _write_static(self, stamp, frame_id, rotation, translation):
        make = backend().make
        x, y, z, w = Rotation.from_matrix(np.asarray(rotation, float)).as_quat()
        transform = make('geometry_msgs/msg/TransformStamped',
                         header=backend().header(stamp, self.base_frame),
                         child_frame_id=frame_id, transform=make(
                             'geometry_msgs/msg/Transform',
                             translation=make('geometry_msgs/msg/Vector3',
                                              **dict(zip('xyz', map(float, translation)))),
                             rotation=make('geometry_msgs/msg/Quaternion', x=float(x),
                                           y=float(y), z=float(z), w=float(w))))
        data = serialize(make(TF_MESSAGE, transforms=[transform]), TF_MESSAGE)
        self._recorder.write_raw(TF_STATIC, stamp, data)
        self.counts[TF_STATIC] += 1

    def __exit__(self, *exc):
        self._recorder.close()
        stored = self._folder / 'bag' / 'bag.mcap'
        if self.path.exists():
            raise FileExistsError(f'{self.path}: appeared while recording; the recording '
                                  f'stays at {stored}')
        os.rename(stored, self.path)
        shutil.rmtree(self._folder, ignore_errors=True)
        return False


def _key(stamp):
    """Stamps pass through CDR as integer nanoseconds: compare them at microseconds."""
    return int(round(stamp * 1e6))


#: What ReachProbe hears (not the display topics: they are then not encoded at all).
PROBED_TOPICS = ('/joint_states', '/handshake/skeleton', '/handshake/prediction',
                 '/handshake/target', '/handshake/arm_command')


class ReachProbe:
    """Taps a graph: per skeleton frame the partner (skeleton, tracked hand) and the robot
    (measured joints and their FK, the hand at that time), all in the robot base frame,
    with the prediction, target and command stamped the same."""

    def __init__(self, graph, kinematics, joints):
        self.kinematics = kinematics
        self.joints = tuple(joints)
        self.stamps, self.skeletons, self.robot_joints = [], [], []
        self.predicted, self.target, self.command = {}, {}, {}
        self._state = None
        graph.add_tap(self._on_publish, PROBED_TOPICS)

    def _on_publish(self, topic, time, value):
        if topic.name == '/joint_states':
            index = {n: i for i, n in enumerate(value.names)}
            self._state = np.asarray(value.positions)[[index[n] for n in self.joints]]
        elif topic.name == '/handshake/skeleton' and self._state is not None:
            self.stamps.append(value.stamp)
            self.skeletons.append(np.asarray(value.joints, dtype=float))
            self.robot_joints.append(self._state.copy())
        elif topic.name == '/handshake/prediction':
            self.predicted[_key(value.stamp)] = np.asarray(value.point, dtype=float)
        elif topic.name == '/handshake/target':
            self.target[_key(value.stamp)] = np.asarray(value.point, dtype=float)
        elif topic.name == '/handshake/arm_command':
            self.command[_key(time)] = np.asarray(value.positions[0], dtype=float)

    def series(self):
        """Everything per skeleton frame; NaN where a prediction or command is missing."""
        stamps, n = np.array(self.stamps), len(self.joints)
        skeletons = np.array(self.skeletons).reshape(-1, 15, 3)
        robot_hand = np.array([self.kinematics.forward(q) for q in self.robot_joints])

        def lookup(table, width):
            return np.array([table.get(_key(t), np.full(width, np.nan)) for t in stamps]
                            ).reshape(-1, width)
        return {'stamps': stamps, 'skeletons': skeletons, 'partner_hand': skeletons[:, HAND],
                'robot_hand': robot_hand.reshape(-1, 3),
                'joints': np.array(self.robot_joints).reshape(-1, n),
                'predicted': lookup(self.predicted, 3), 'target': lookup(self.target, 3),
                'commands': lookup(self.command, n)}


#: The replay's tick in the metrics: one recorded frame per tick.
REPLAY_TICK_S = 1.0 / 30.0
#: Frames after the partner's arrival that still count for the robot's arrival.
HOLD_FRAMES = 20


def recording_frames(stamps):
    """The recording's frame index of each skeleton stamp: frame k goes out at tick k + 1."""
    return np.rint(np.asarray(stamps) / REPLAY_TICK_S).astype(int) - 1


def configured_robot(parameters, overrides=None):
    """The robot promp_conditioner would load from these parameters."""
    if parameters is not None and not isinstance(parameters, dict):
        parameters = load_parameters_file(parameters)
    values = parameters_for(PrompConditioner.NAME, parameters or {})
    values.update((overrides or {}).get(PrompConditioner.NAME, {}))
    return values.get('robot', 'pepper')


#: The nodes between a camera frame in and an arm command out.
PIPELINE_NODES = ('skeleton_ingest', 'hand_predictor', 'promp_conditioner')


def pipeline_latencies(timings):
    """Wall seconds the pipeline nodes spent on each frame (graph time), decoding included."""
    per_frame, frames = {}, set()
    for time, node, seconds in timings:
        if node in PIPELINE_NODES:
            per_frame[time] = per_frame.get(time, 0.0) + seconds
        if node == PIPELINE_NODES[0]:
            frames.add(time)
    return np.array([per_frame[t] for t in sorted(frames)])


def latency_summary_ms(seconds):
    """p50 and p99 (ms) of per-frame latencies in seconds, and their count."""
    ms = np.asarray(seconds, dtype=float) * 1e3
    if len(ms) == 0:
        return {'p50': None, 'p99': None, 'frames': 0}
    return {'p50': round(float(np.percentile(ms, 50)), 3),
            'p99': round(float(np.percentile(ms, 99)), 3), 'frames': int(len(ms))}


def replay_recording(path, robot=None, parameters=None, overrides=None, record=None,
                     pace=None, keep_series=False, camera_from_parameters=True):
    """Run the simulation graph on one recording; returns its result dict.

    NTU files give the evaluation's metrics against the recording's own onset and
    arrival; bags (no ground truth) give the closest and the last hand distance.
    `robot` None takes the robot of the parameters. A bag's camera pose: the overrides',
    else the bag's /tf_static, else the parameters' (`camera_from_parameters` False: a
    ValueError saying what to pass instead; the shipped file's pose is a placeholder).
    `record`: an .mcap path for every topic of the graph (GraphRecording). `pace(graph_time)`
    is called every frame (e.g. to sleep to real time). The result holds `step_latency_s`,
    the pipeline's wall time per frame, `camera_pose` (where the pose came from), and with
    `keep_series` the per-frame series of the ReachProbe (for figures).
    """
    robot = robot or configured_robot(parameters, overrides)
    profile = load_profile(robot)
    truth = None if is_bag(path) else recording_truth(path, profile)
    # The metrics count one recorded frame per tick of 1/30 s.
    blocks = [overrides, {'skeleton_replay': {'rate': 1.0, 'tick_s': REPLAY_TICK_S}}]
    if any(name in (overrides or {}).get(SkeletonIngest.NAME, {})
           for name in CAMERA_POSE_PARAMETERS):
        source = 'overrides'
    elif truth is not None:
        blocks.insert(0, camera_overrides(truth))
        source = 'responder'
    else:
        pose = bag_camera_pose(path, profile, parameters, overrides)
        if pose is not None:
            blocks.insert(0, {SkeletonIngest.NAME: pose})
            source = TF_STATIC
        elif camera_from_parameters:
            source = 'parameters'
        else:
            raise ValueError(f'{path}: no camera pose: the bag has no {TF_STATIC} from its '
                             f'camera frame to the robot base frame; pass --params FILE '
                             f'with skeleton_ingest camera_xyz and camera_rpy (the camera '
                             f'in the base frame)')
    graph = simulation_graph(path, robot, parameters, merge_overrides(*blocks), timings=True)
    recording = None
    try:
        probe = ReachProbe(graph, profile.kinematics(), profile.joints)
        if record is not None:
            ingest = graph.nodes[SkeletonIngest.NAME]
            recording = GraphRecording(
                record, graph.topics.values(), ingest.base_frame,
                lambda frame, stamp: ingest.extrinsic_provider(frame, ingest.base_frame,
                                                               stamp))
            recording.__enter__()
            graph.add_tap(recording.write)
        replay = graph.nodes['skeleton_replay']
        period = replay.port.parameter('tick_s')
        while not replay.finished:
            graph.run_for(period)
            if pace is not None:
                pace(graph.now)
        graph.run_for(0.5)     # the last commands reach the robot
        conditioner = graph.nodes['promp_conditioner']
        result = {'input': str(path), 'robot': profile.name,
                  'method': conditioner.port.parameter('method'),
                  'frames': replay.frames_published, 'camera_pose': source,
                  'dropped': {name: dict(graph.nodes[name].drops.counts)
                              for name in SIMULATION_NODES
                              if getattr(graph.nodes[name], 'drops', None) is not None
                              and graph.nodes[name].drops.counts},
                  'step_latency_s': pipeline_latencies(graph.timings)}
    finally:
        try:
            if recording is not None:
                recording.__exit__(None, None, None)
        finally:
            graph.close()
    if recording is not None:
        result['recording'] = {'path': str(recording.path),
                               'messages': sum(recording.counts.values()),
                               'topics': len(recording.counts)}
    series = probe.series()
    if keep_series:
        result['series'] = series
    stamps, partner, robot_hand = series['stamps'], series['partner_hand'], \
        series['robot_hand']
    if len(stamps) == 0:
        raise ValueError(f'{path}: no partner skeleton reached the controller')
    if truth is None:
        distance = np.linalg.norm(robot_hand - partner, axis=1)
        result.update(closest_m=round(float(distance.min()), 4),
                      final_distance_m=round(float(distance[-1]), 4))
        return result
    # On the recording's frame grid (frame k goes out at (k + 1) ticks), NaN where a frame
    # did not reach the controller, so dropped frames cannot shift the delays.
    frames = recording_frames(stamps)
    end = truth.contact_frame + HOLD_FRAMES
    grid_partner, grid_robot = np.full((end + 1, 3), np.nan), np.full((end + 1, 3), np.nan)
    inside = (frames >= 0) & (frames <= end)
    grid_partner[frames[inside]], grid_robot[frames[inside]] = partner[inside], \
        robot_hand[inside]
    contact = truth.contact_frame
    if not np.isfinite(grid_partner[contact]).all() or \
            not np.isfinite(grid_robot[contact]).all():
        raise ValueError(f'{path}: the partner was not tracked at its arrival frame {contact}')
    metrics = reach_metrics(grid_robot, grid_partner, truth.onset_frame, contact, period)
    result.update({key: round(value, 4) for key, value in metrics.items()})
    result['reachable'] = bool(is_reachable(probe.kinematics, profile, grid_partner[contact]))
    result['onset_frame'], result['contact_frame'] = truth.onset_frame, truth.contact_frame
    return result
