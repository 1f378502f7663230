"""Per-frame latency of the whole reaching step, skeleton in -> joint command out.

The frames are those of synthetic handshakes (`synthetic_recordings`) as the in-process
graph delivers them to the controller: /handshake/skeleton, in the robot base frame
(`skeleton_episodes`). They are cycled to the requested count, each recording a new
interaction (predictor and controller reset, the arm back at rest), so the IK and the
conditioning run in their reaching regime most of the time, not idle.

Three measurements on those frames, single-threaded:

- the bare pipeline (`ReachingPipeline`): what hand_predictor and promp_conditioner
  compute per frame, `LivePrediction.step` (onset, body frame, LSTM step, blending) then
  `ReachingController.step` (onset, blending, IK, conditioning, clamps), the arm
  following its commands exactly. One pass times the whole step per frame (`total`;
  `onset_frame` over the first frame of each reach, an interaction's slowest);
  a second, identical pass times the stages by wrapping the real functions (the LSTM
  step, `blend_target`, `TaskSpaceIk.solve`, `ProMP.conditioned_mean` and the
  evaluations of the mean it returns; the rest of the velocity-aware timing and of the
  reachable prior counts as `other`), so
  its wrappers do not inflate the total.
- the reference: the same pipeline with the two parts the earlier public code did
  differently swapped in, the LSTM re-run in torch over the whole history of the
  interaction every frame and the IK by scipy L-BFGS-B with finite differences
  (`reference_solve`, warm-started from its last solution).
- the in-process graph (`benchmark_graph`): one recording looped through
  skeleton_replay -> skeleton_ingest -> hand_predictor -> promp_conditioner ->
  fake_robot, timing every event the three pipeline nodes handle (CDR decoding,
  callback, encoding of what they publish) and summing them per frame. A timer between
  the camera's publication and the command would also count the fake robot's physics
  tick, which the in-process clock runs in between (both fire at the same instant).
"""
from collections import defaultdict
from contextlib import contextmanager
import ctypes
from dataclasses import replace
import itertools
from pathlib import Path
import time
from unittest import mock

import numpy as np

from handshake_ros.control import live_prediction, reaching_controller
from handshake_ros.control.live_prediction import LivePrediction
from handshake_ros.control.reaching_controller import ControllerSettings, ReachingController
from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.promp import PosteriorMean, ProMP
from handshake_ros.dataset.build import skeleton_files
from handshake_ros.learning.hand_predictor import OnlineHandPredictor
from handshake_ros.robots.task_space_ik import IkSolution, reference_solve, TaskSpaceIk
from handshake_ros.runtimes.simulation_graph import (camera_overrides, merge_overrides,
                                                     recording_truth, simulation_graph)
from handshake_ros.synth.corpus import SynthSettings, write_corpus

HAND = UPPER['HandRight']
#: Synth seed of the benchmark's recordings (clean handshakes, no tracking defects).
BENCH_SEED = 606
#: Frames the graph runs before timing starts (more than one play of a recording).
WARMUP_FRAMES = 300
#: Frames the reference runs before timing starts (its first onset and reach included).
REFERENCE_WARMUP = 60
#: Nodes whose work is the graph's per-frame step (skeleton in -> command out).
PIPELINE_NODES = ('skeleton_ingest', 'hand_predictor', 'promp_conditioner')
#: Pause between two plays of a looped recording: longer than partner_lost_s (0.5 s), so
#: each play is a new interaction, and short, so little time goes to idle robot ticks.
LOOP_GAP_S = 1.0
STAGES = ('lstm_step', 'blending', 'ik', 'conditioning')


#: Thread-count functions of the OpenBLAS builds numpy and scipy bundle (prefixed there).
_BLAS_THREADS = tuple((prefix + 'openblas_get_num_threads' + suffix,
                       prefix + 'openblas_set_num_threads' + suffix)
                      for prefix in ('', 'scipy_') for suffix in ('', '64_'))


def _loaded_openblas():
    """Paths of the OpenBLAS libraries this process has loaded (Linux; else none)."""
    try:
        with open('/proc/self/maps', encoding='utf-8') as maps:
            paths = {line.split()[-1] for line in maps if '/' in line}
    except OSError:
        return []
    return sorted(p for p in paths if 'openblas' in Path(p).name and '.so' in Path(p).name)


@contextmanager
def single_threaded(torch_threads=1):
    """torch (when installed: the reference runs it) and every loaded OpenBLAS on one
    thread while measuring, restored after.

    numpy and scipy each bundle an OpenBLAS with a thread per core; with other work on
    the cores, its workers stretched the slowest 1 % of scipy's L-BFGS-B solves from
    about 9 ms to 60-200 ms here. Yields the number of BLAS libraries limited."""
    try:
        import torch
    except ImportError:
        torch = None
    previous_torch = torch.get_num_threads() if torch is not None else None
    restore = []
    for path in _loaded_openblas():
        library = ctypes.CDLL(path)
        for get_name, set_name in _BLAS_THREADS:
            getter, setter = (getattr(library, get_name, None),
                              getattr(library, set_name, None))
            if getter is not None and setter is not None:
                restore.append((setter, getter()))
                setter(1)
                break
    if torch is not None:
        torch.set_num_threads(torch_threads)
    try:
        yield len(restore)
    finally:
        if torch is not None:
            torch.set_num_threads(previous_torch)
        for setter, count in restore:
            setter(count)


def synthetic_recordings(folder, count=2, seed=BENCH_SEED):
    """`count` clean synthetic handshake recordings (.skeleton) written into `folder`."""
    write_corpus(folder, SynthSettings(count=count, seed=seed, clean=True))
    return skeleton_files(folder)


def graph_overrides(path, profile, model_dir=None, loop=False):
    """Node overrides that put the robot at the recording's responder (as `handshake
    replay` does), optionally looping the recording and taking models from `model_dir`."""
    blocks = [camera_overrides(recording_truth(path, profile)),
              {'skeleton_replay': {'loop': bool(loop), 'gap_s': LOOP_GAP_S}}]
    if model_dir is not None:
        blocks.append({name: {'model_dir': str(model_dir)}
                       for name in ('hand_predictor', 'promp_conditioner')})
    return merge_overrides(*blocks)


def skeleton_episodes(paths, profile, model_dir=None):
    """Per recording (stamps (T,), joints (T, 15, 3)): the /handshake/skeleton frames the
    graph's controller received, in the robot base frame."""
    episodes = []
    for path in paths:
        stamps, joints = [], []

        def tap(topic, now, value):
            if topic.name == '/handshake/skeleton':
                stamps.append(value.stamp)
                joints.append(np.asarray(value.joints, dtype=float))
        graph = simulation_graph(path, profile.name, None,
                                 graph_overrides(path, profile, model_dir))
        try:
            graph.add_tap(tap, ('/handshake/skeleton',))
            replay = graph.nodes['skeleton_replay']
            period = replay.port.parameter('tick_s')
            while not replay.finished:
                graph.run_for(period)
        finally:
            graph.close()
        if not stamps:
            raise ValueError(f'{path}: no skeleton reached the controller')
        episodes.append((np.array(stamps), np.array(joints)))
    return episodes


def frame_stream(episodes, frames):
    """`frames` (new interaction?, stamp, joints) cycling through the episodes, stamps
    kept increasing across interactions (1 s apart)."""
    stream, offset = [], 0.0
    for stamps, joints in itertools.cycle(episodes):
        times = stamps - stamps[0] + offset
        for index in range(len(stamps)):
            stream.append((index == 0, float(times[index]), joints[index]))
            if len(stream) == frames:
                return stream
        offset = times[-1] + 1.0


class HistoryRerunPredictor:
    """The earlier public approach: the torch LSTM re-run over the whole history of the
    interaction at every frame (the interface of `OnlineHandPredictor`), with the
    model's weights; torch is imported here, not at run time."""

    def __init__(self, model):
        import torch

        from handshake_ros.learning.predictor_network import HandPredictor

        self._torch = torch
        self.network = HandPredictor.from_model(model)
        self.reset()

    def reset(self):
        self._history = []
        self.steps = 0

    def step(self, joints, elapsed_frames=1.0):
        """`elapsed_frames` is not used: the history is re-run as it came, as then."""
        self._history.append(np.asarray(joints, dtype=np.float32).reshape(-1))
        with self._torch.no_grad():
            out = self.network(self._torch.from_numpy(np.stack(self._history))[None])
        self.steps += 1
        return out[0, -1].double().numpy()


def _precision(cov, size):
    cov = np.asarray(cov, dtype=float)
    if cov.ndim == 0:
        return np.eye(size) / float(cov)
    return np.diag(1.0 / cov) if cov.ndim == 1 else np.linalg.inv(cov)


class ReferenceIk:
    """L-BFGS-B with finite differences (`reference_solve`, warm-started from its last
    solution) behind the interface of `TaskSpaceIk`. The conditioning needs a
    covariance, which that approach got wrong; the Laplace one at its optimum is given,
    from the analytic Jacobian (a few microseconds, next to milliseconds)."""

    def __init__(self, kinematics):
        self.kinematics = kinematics
        self.reset()

    def reset(self):
        self._last = None

    def solve(self, target, target_cov, prior_mean, prior_cov, start=None, bounds=None):
        joints = reference_solve(self.kinematics, target, target_cov, prior_mean, prior_cov,
                                 start=self._last if start is None else start,
                                 bounds=bounds)
        self._last = joints
        position, jacobian = self.kinematics.position_and_jacobian(joints)
        information = _precision(prior_cov, len(joints)) \
            + jacobian.T @ _precision(target_cov, 3) @ jacobian
        residual = float(np.linalg.norm(position - np.asarray(target, float)))
        return IkSolution(joints=joints, precision=information,
                          position=position, residual=residual, reachable=residual <= 0.01,
                          iterations=0)


class ReachingPipeline:
    """One skeleton frame in, one joint command out, without the graph: what
    hand_predictor and promp_conditioner compute. `reference` swaps in the earlier
    approach's LSTM re-run and IK; everything else is the same code."""

    def __init__(self, model, promp, profile, settings, reference=False):
        self.live = LivePrediction(model, settings.alpha, settings.tau,
                                   settings.onset_distance)
        self.controller = ReachingController(profile, promp, profile.kinematics(), settings)
        if reference:
            self.live._lstm = HistoryRerunPredictor(model)   # LivePrediction's LSTM slot
            self.controller.ik = ReferenceIk(self.controller.ik.kinematics)

    def reset(self):
        self.live.reset()
        self.controller.reset()

    def step(self, stamp, joints, state):
        predicted, _ = self.live.step(stamp, joints)
        return self.controller.step(stamp, predicted, joints[HAND], state)


def controller_settings(profile):
    """The settings promp_conditioner uses with default parameters for this robot."""
    return replace(ControllerSettings(), frame_period=1.0 / profile.control_rate)


class _StageClock:
    """Wall time per stage within the current frame, summed over its calls."""

    def __init__(self):
        self.spent = dict.fromkeys(STAGES, 0)
        self.calls = dict.fromkeys(STAGES, 0)

    def wrap(self, stage, call):
        spent, calls, clock = self.spent, self.calls, time.perf_counter_ns

        def timed(*args, **kwargs):
            start = clock()
            try:
                return call(*args, **kwargs)
            finally:
                spent[stage] += clock() - start
                calls[stage] += 1
        return timed

    def take(self):
        """(ns per stage, whether it ran) of the frame just done; starts the next."""
        frame = (dict(self.spent), {stage: n > 0 for stage, n in self.calls.items()})
        for stage in STAGES:
            self.spent[stage] = self.calls[stage] = 0
        return frame


def _stage_patches(clock, reference):
    """Wrap the real functions of each stage (class attributes: every instance's calls,
    the ProMP posteriors the conditioning creates too) for the duration of a pass."""
    lstm_class = HistoryRerunPredictor if reference else OnlineHandPredictor
    ik_class = ReferenceIk if reference else TaskSpaceIk
    targets = (('lstm_step', lstm_class, 'step'),
               ('blending', live_prediction, 'blend_target'),
               ('blending', reaching_controller, 'blend_target'),
               ('ik', ik_class, 'solve'),
               ('conditioning', ProMP, 'conditioned_mean'),
               ('conditioning', PosteriorMean, '__call__'))
    return [mock.patch.object(owner, name, clock.wrap(stage, getattr(owner, name)))
            for stage, owner, name in targets]


def run_pipeline(pipeline, stream, profile, stages=False, reference=False):
    """Run `pipeline` over `stream`, the arm at rest at each new interaction and then
    where its last command put it. Returns per-frame wall ns (F,), reaching flags (F,),
    commanded positions (F, n) and, with `stages`, per-stage ns (F, 4) and whether each
    stage ran (F, 4) (else None)."""
    frames = len(stream)
    totals = np.empty(frames)
    reaching = np.zeros(frames, dtype=bool)
    commands = np.empty((frames, len(profile.joints)))
    stage_ns = np.zeros((frames, len(STAGES))) if stages else None
    stage_ran = np.zeros((frames, len(STAGES)), dtype=bool) if stages else None
    rest = np.clip(profile.rest, profile.lower, profile.upper)
    clock = _StageClock()
    patches = _stage_patches(clock, reference) if stages else []
    for patch in patches:
        patch.start()
    try:
        state = rest
        step, now = pipeline.step, time.perf_counter_ns
        for index, (new, stamp, joints) in enumerate(stream):
            if new:
                pipeline.reset()
                state = rest
            start = now()
            command = step(stamp, joints, state)
            totals[index] = now() - start
            state = command.positions
            reaching[index] = command.reaching
            commands[index] = state
            if stages:
                spent, ran = clock.take()
                stage_ns[index] = [spent[s] for s in STAGES]
                stage_ran[index] = [ran[s] for s in STAGES]
    finally:
        for patch in reversed(patches):
            patch.stop()
    return totals, reaching, commands, stage_ns, stage_ran


def percentiles(samples_ns):
    """{'p50_us', 'p99_us', 'frames'} of per-frame nanoseconds (the `time_call` rounding)."""
    samples = np.asarray(samples_ns, dtype=float)
    if samples.size == 0:
        return {'p50_us': None, 'p99_us': None, 'frames': 0}
    return {'p50_us': round(float(np.median(samples)) / 1e3, 2),
            'p99_us': round(float(np.percentile(samples, 99)) / 1e3, 2),
            'frames': int(samples.size)}


def benchmark_pipeline(model, promp, profile, episodes, frames=10000,
                       reference_frames=None):
    """Bare pipeline and reference on the same frames (see the module docstring).

    Both warm up first (ours on one pass through every recording, the reference on the
    first REFERENCE_WARMUP frames of it); the timed frames then start at a new
    interaction. Percentiles are over the `frames` timed frames; the reference runs on
    the first `reference_frames` of them (default: all) and ours is also given on that
    subset, for the ratio (default: a fifth of the frames, at least every recording
    once). A stage's percentiles are over the frames where it ran."""
    warmup = sum(len(stamps) for stamps, _ in episodes)
    if reference_frames is None:
        reference_frames = max(frames // 5, warmup)
    reference_frames = max(1, min(int(reference_frames), frames))
    settings = controller_settings(profile)
    stream = frame_stream(episodes, warmup + frames)
    totals, reaching, ours, _, _ = run_pipeline(
        ReachingPipeline(model, promp, profile, settings), stream, profile)
    _, _, _, stage_ns, stage_ran = run_pipeline(
        ReachingPipeline(model, promp, profile, settings), stream, profile, stages=True)
    reference_stream = stream[:REFERENCE_WARMUP] + stream[warmup:warmup + reference_frames]
    ref_totals, ref_reaching, theirs, ref_ns, ref_ran = run_pipeline(
        ReachingPipeline(model, promp, profile, settings, reference=True), reference_stream,
        profile, stages=True, reference=True)
    totals, reaching, ours = totals[warmup:], reaching[warmup:], ours[warmup:]
    stage_ns, stage_ran = stage_ns[warmup:], stage_ran[warmup:]
    ref_totals, ref_reaching, theirs = (ref_totals[REFERENCE_WARMUP:],
                                        ref_reaching[REFERENCE_WARMUP:],
                                        theirs[REFERENCE_WARMUP:])
    ref_ns, ref_ran = ref_ns[REFERENCE_WARMUP:], ref_ran[REFERENCE_WARMUP:]
    stages = {name: percentiles(stage_ns[stage_ran[:, k], k])
              for k, name in enumerate(STAGES)}
    stages['other'] = percentiles(np.maximum(totals - stage_ns.sum(axis=1), 0.0))
    stages['total_reaching'] = percentiles(totals[reaching])
    # The first reaching frame of each interaction: the onset, its slowest frame.
    new_interaction = np.array([new for new, _, _ in stream[warmup:]], dtype=bool)
    before = np.concatenate([[False], reaching[:-1]]) & ~new_interaction
    stages['onset_frame'] = percentiles(totals[reaching & ~before])
    stages.update({f'reference_{name}': percentiles(ref_ns[ref_ran[:, k], k])
                   for k, name in enumerate(STAGES)})
    stages['reference_total_reaching'] = percentiles(ref_totals[ref_reaching])
    same = percentiles(totals[:reference_frames])
    reference = percentiles(ref_totals)
    return {
        'stages': stages, 'total': percentiles(totals), 'total_on_reference_frames': same,
        'reference_total': reference, 'reference_frames': reference_frames,
        'warmup_frames': warmup,
        'reaching_share': round(float(reaching.mean()), 3),
        'interactions': int(sum(new for new, _, _ in stream[warmup:])),
        'reference_max_command_difference_rad': round(float(np.abs(
            ours[:reference_frames] - theirs).max()), 5),
        'speedup_p50': round(reference['p50_us'] / same['p50_us'], 1),
        'speedup_p99': round(reference['p99_us'] / same['p99_us'], 1),
    }


def looped_graph(path, profile, model_dir=None, wire=True):
    """The simulation graph on one recording, looped (each play a new interaction)."""
    return simulation_graph(path, profile.name, None,
                            graph_overrides(path, profile, model_dir, loop=True), wire=wire)


def benchmark_graph(path, profile, frames=10000, warmup=WARMUP_FRAMES, model_dir=None,
                    wire=True):
    """Per-frame wall time of the pipeline nodes in the in-process graph (see the module
    docstring): the step (the three nodes' events at the frame's instant, the
    conditioner's /joint_states of that control tick included) and each node's share,
    over the frames after `warmup` that produced a command. `wire=False`: without the
    CDR round trip, i.e. the nodes' own work (the CDR is wire.cdr's in both runtimes: on
    ROS the nodes send and take bytes)."""
    graph = looped_graph(path, profile, model_dir, wire)
    spent = defaultdict(lambda: [0] * len(PIPELINE_NODES))   # graph time -> ns per node
    column = {name: k for k, name in enumerate(PIPELINE_NODES)}
    framed, commanded, samples = [], set(), []
    run_event, clock = graph._run, time.perf_counter_ns

    def timed_run(event):
        node = event[1] if event[0] == 'timer' else event[1].node
        if node not in column:
            run_event(event)
            return
        start = clock()
        run_event(event)
        spent[graph.now][column[node]] += clock() - start

    def tap(topic, now, value):
        if topic.name == '/skeleton/bodies':
            framed.append(now)
        elif topic.name == '/handshake/arm_command':
            commanded.add(now)

    graph._run = timed_run   # the runtime's one event handler, on this instance only
    # On these two topics only: a probe of every topic would make the display topics
    # heard, and so encoded, where in the real graph nobody shows them.
    graph.add_tap(tap, ('/skeleton/bodies', '/handshake/arm_command'))
    try:
        replay = graph.nodes['skeleton_replay']
        period = replay.port.parameter('tick_s')
        seen = 0
        while replay.frames_published < warmup + frames:
            graph.run_for(period)
            # Every event up to graph.now has run: close those frames.
            for instant in framed[seen:]:
                if seen >= warmup and instant in commanded:
                    samples.append(spent[instant])
                seen += 1
            spent.clear()
            commanded.clear()
        dropped = {name: dict(node.drops.counts) for name, node in graph.nodes.items()
                   if getattr(node, 'drops', None) is not None and node.drops.counts}
        published = dict(graph.published)
    finally:
        graph.close()
    per_node = np.array(samples[:frames], dtype=float).reshape(-1, len(PIPELINE_NODES))
    suffix = '' if wire else '_no_cdr'
    stages = {f'graph_step{suffix}': percentiles(per_node.sum(axis=1))}
    stages.update({f'graph_{n}{suffix}': percentiles(per_node[:, k])
                   for k, n in enumerate(PIPELINE_NODES)})
    return {'stages': stages,
            'frames': {'camera_frames': published.get('/skeleton/bodies', 0),
                       'skeletons': published.get('/handshake/skeleton', 0),
                       'commands': published.get('/handshake/arm_command', 0),
                       'timed_frames': len(per_node), 'dropped': dropped}}
