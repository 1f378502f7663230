"""`handshake bench`: per-frame latency of the reaching step and of its learnt parts,
the earlier public approach beside it, memory of a long replay; measured on this machine.

The benchmarks (handshake_ros/benchmarks/) are imported when the command runs
(cli/main.py).
"""
import argparse
import contextlib
import io
import itertools
import json
import logging
from pathlib import Path
import tempfile
import time

from handshake_ros.core.progress import progress_bar
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE, PROMP_FILE

ROBOT = 'pepper'
#: Goals of the issue, printed beside what was measured (nothing is asserted).
GOAL_TOTAL_P99_US = 1000.0
GOAL_SPEEDUP = 10.0
#: (goal text, stage, statistic, bound): a stage's p50 or p99 at most `bound` us.
STAGE_GOALS = (
    ('whole step (bare controller, every frame) p99 <= 1 ms', 'total', 'p99_us', 1000.0),
    ('in-process graph step, CDR included, p99 <= 2 ms', 'graph_step', 'p99_us', 2000.0),
    ('skeleton_ingest p50 <= 150 us (CDR included)', 'graph_skeleton_ingest', 'p50_us', 150.0),
    ("skeleton_ingest p50 <= 150 us (the node's own work)", 'graph_skeleton_ingest_no_cdr',
     'p50_us', 150.0),
    ('IK solve p99 <= 150 us (Pepper)', 'ik_solve_pepper', 'p99_us', 150.0))
#: The README quick start's corpus, synthesised for `--training` without --training-data.
QUICK_START_CORPUS = {'count': 200, 'seed': 1}
GROUP_TITLES = {
    'pipeline': 'bare controller, per frame (LivePrediction.step + ReachingController.step)',
    'reference': 'reference on the same frames (LSTM re-run over the history, L-BFGS-B IK)',
    'graph': 'in-process graph, per frame (ingest + predictor + conditioner, CDR included)',
    'graph_no_cdr': "the same without the CDR round trip: the nodes' own work (the CDR "
                    'is the same code on ROS: the ros runtime sends and takes bytes)',
    'per_call': 'per call, synthetic inputs (the parts alone)'}


def add_parser(sub):
    parser = sub.add_parser(
        'bench', help='measure per-frame latency (p50/p99, microseconds) and replay memory',
        description='Single-threaded (torch and BLAS) latency per frame, skeleton in -> '
                    'joint command out, on Pepper: the bare controller (LSTM step, '
                    'blending, IK, conditioning, the rest, the total) and the in-process '
                    'node graph (CDR included) on synthetic handshakes, against the earlier '
                    'public approach on the same frames (the LSTM re-run over the whole '
                    'history, L-BFGS-B IK with finite differences); per call, the LSTM '
                    'variants, the ProMP (fit of 200 demos x 4 DoF, conditioning, mean '
                    'trajectory) and the IK alone; the memory of a long looped replay; '
                    'with --training, the training time. Reports what it measured; '
                    'nothing is asserted.')
    parser.add_argument('--frames', type=int, default=10000,
                        help='timed frames per stage after warm-up (default: %(default)s)')
    parser.add_argument('--reference-frames', type=int, default=None, metavar='N',
                        help='frames the reference approach runs on: the first N of the '
                             'timed frames, every frame of them (default: a fifth of '
                             '--frames, at least both recordings once; it costs '
                             'milliseconds per frame)')
    parser.add_argument('--replay-frames', type=int, default=None, metavar='N',
                        help='camera frames of the looped replay whose memory is measured; '
                             '0 skips it (default: a fifth of --frames)')
    parser.add_argument('--replay-untraced', action='store_true',
                        help='no tracemalloc in the replay (about 4x faster, e.g. for '
                             '100000 frames; RSS only)')
    parser.add_argument('--training', action='store_true',
                        help='also time `handshake train` (half a minute to a minute): on '
                             '--training-data, else on the README quick-start corpus '
                             f'({QUICK_START_CORPUS["count"]} recordings, seed '
                             f'{QUICK_START_CORPUS["seed"]}) synthesised first')
    parser.add_argument('--training-data', metavar='FILE.npz', default=None,
                        help='episode file for --training (e.g. data/train_episodes.npz, '
                             "the shipped models' corpus)")
    parser.add_argument('--models', metavar='DIR', default=None,
                        help='folder with hand_predictor.npz and reach_promp.npz (default: '
                             'the shipped models)')
    parser.add_argument('--json', metavar='FILE', help='also write the numbers as JSON')
    parser.set_defaults(run=run)


def _condition_cost(promp, repeats):
    """One joint-space conditioning of the shipped ProMP at a changing phase."""
    import numpy as np

    from handshake_ros.core.latency import time_call
    phases = itertools.cycle(np.linspace(0.05, 0.95, 37))
    value = promp.marginal(0.5)[0]
    variances = np.full(promp.dof, 1e-4)
    return time_call(lambda: promp.condition(next(phases), value, variances), repeats)


def _checked(args):
    if args.frames < 100:
        raise ValueError(f'--frames must be at least 100, got {args.frames}')
    if args.reference_frames is not None and args.reference_frames < 10:
        raise ValueError(f'--reference-frames must be at least 10, got '
                         f'{args.reference_frames}')
    if args.replay_frames is None:
        args.replay_frames = max(10, args.frames // 5)
    if args.replay_frames != 0 and args.replay_frames < 10:
        raise ValueError(f'--replay-frames must be 0 or at least 10, got {args.replay_frames}')
    if args.training_data and not args.training:
        raise ValueError('--training-data needs --training')
    if args.training_data and not Path(args.training_data).is_file():
        raise FileNotFoundError(f'--training-data {args.training_data} does not exist')
    folder = Path(args.models) if args.models else default_model_dir()
    for name in (PREDICTOR_FILE, PROMP_FILE):   # the graph's nodes load both
        if not (folder / name).is_file():
            raise FileNotFoundError(f'{"--models " if args.models else ""}{folder}: no '
                                    f'{name} there')
    return folder


def _micro_stages(model, folder, frames):
    """Per-call latencies of the parts (the benchmarks `handshake bench` had first)."""
    from handshake_ros.benchmarks.ik import benchmark_ik
    from handshake_ros.benchmarks.lstm_step import benchmark_predictor
    from handshake_ros.benchmarks.promp import benchmark_promp
    from handshake_ros.core.promp import ProMP
    stages = benchmark_predictor(model, frames=frames)
    stages.update(benchmark_promp(repeats=frames))
    ik = benchmark_ik(ROBOT, frames=frames)
    stages['ik_solve_pepper'] = ik['ik_solve']
    stages['ik_reference_lbfgsb_pepper'] = ik['ik_reference_lbfgsb']
    stages['condition_shipped_promp'] = _condition_cost(ProMP.load(folder / PROMP_FILE), frames)
    return stages, ik


def _train_args(data, out, epochs=None):
    """The arguments `handshake train --data DATA --out OUT --quiet` parses to."""
    from handshake_ros.cli import train_command

    parser = argparse.ArgumentParser()
    train_command.add_parser(parser.add_subparsers())
    extra = [] if epochs is None else ['--epochs', str(epochs)]
    return parser.parse_args(['train', '--data', str(data), '--out', str(out), '--quiet',
                              *extra])


def training_time(data=None, epochs=None):
    """Seconds of `handshake train` (the same function, default settings; `epochs` only to
    test this quickly) on `data`, or on the quick-start corpus synthesised and extracted
    first (those steps timed too)."""
    from handshake_ros.dataset.build import build_dataset, skeleton_files
    from handshake_ros.dataset.episode_store import save_episodes
    from handshake_ros.dataset.extraction import ExtractionSettings
    from handshake_ros.synth.corpus import SynthSettings, write_corpus

    result = {}
    with tempfile.TemporaryDirectory(prefix='handshake_bench_') as work:
        work = Path(work)
        if data is None:
            start = time.perf_counter()
            write_corpus(work / 'synth', SynthSettings(**QUICK_START_CORPUS))
            result['synth_seconds'] = round(time.perf_counter() - start, 1)
            start = time.perf_counter()
            settings = ExtractionSettings()
            episodes, _ = build_dataset(skeleton_files(work / 'synth'), settings)
            data = work / 'episodes.npz'
            save_episodes(data, episodes, settings.fps, settings.as_dict())
            result['dataset_seconds'] = round(time.perf_counter() - start, 1)
            result['corpus'] = (f'README quick start: {QUICK_START_CORPUS["count"]} '
                                f'recordings, seed {QUICK_START_CORPUS["seed"]}')
        else:
            result['corpus'] = str(data)
        args = _train_args(data, work / 'models', epochs)
        start = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            args.run(args)
        result['train_command_seconds'] = round(time.perf_counter() - start, 1)
        report = json.loads((work / 'models' / 'training_report.json').read_text())
    predictor = report['predictor']
    result.update(episodes=report['data']['episodes'], epochs=predictor['epochs'],
                  predictor_train_seconds=predictor['train_seconds'],
                  promp_demos=report['promp']['demos'])
    return result


def _print_table(stages, groups):
    width = max(len(name) for name in stages)
    for group, names in groups.items():
        print(f'{GROUP_TITLES[group]}:')
        print(f'  {"stage":<{width}}  {"p50 us":>9}  {"p99 us":>9}  {"frames":>6}')
        for name in names:
            numbers = stages[name]
            count = numbers.get('frames', numbers.get('repeats', ''))
            print(f'  {name:<{width}}  {numbers["p50_us"]:>9.2f}  {numbers["p99_us"]:>9.2f}  '
                  f'{count:>6}')


def _stage_groups(stages):
    """The bare controller's stages and the reference's, in the order of the tables."""
    return (('pipeline', (*stages, 'other', 'total_reaching', 'onset_frame')),
            ('reference', (*(f'reference_{s}' for s in stages), 'reference_total_reaching')))


def run(args):
    from handshake_ros.benchmarks.pipeline import (BENCH_SEED, benchmark_graph,
                                                   benchmark_pipeline, single_threaded,
                                                   skeleton_episodes, STAGES,
                                                   synthetic_recordings)
    from handshake_ros.benchmarks.promp_peer import benchmark_promp_peer
    from handshake_ros.benchmarks.report import machine
    from handshake_ros.core.promp import ProMP
    from handshake_ros.evaluation.replay_memory import replay_memory
    from handshake_ros.learning.hand_predictor import load_predictor
    from handshake_ros.robots.robot_profile import load_profile
    folder = _checked(args)
    machine_before = machine()
    logging.getLogger('handshake_ros.sim.fake_robot').setLevel(logging.ERROR)
    path = folder / PREDICTOR_FILE
    model = load_predictor(path)
    promp = ProMP.load(folder / PROMP_FILE)
    model_dir = folder if args.models else None
    profile = load_profile(ROBOT)
    seconds = {}
    sections = ['pipeline', 'graph', 'graph_no_cdr', 'per_call', 'promp_peer'] \
        + (['memory'] if args.replay_frames else []) + (['training'] if args.training else [])
    bar = progress_bar(total=len(sections), desc='bench', unit='section')

    def timed(name, call, *call_args, **kwargs):
        bar.set_postfix_str(name)
        start = time.perf_counter()
        value = call(*call_args, **kwargs)
        seconds[name] = round(time.perf_counter() - start, 1)
        bar.update()
        return value

    with single_threaded() as blas_libraries, \
            tempfile.TemporaryDirectory(prefix='handshake_bench_') as work:
        recordings = synthetic_recordings(work)
        # Memory first: the process's peak RSS is not yet raised by the other runs.
        memory = (timed('memory', replay_memory, recordings[0], profile, args.replay_frames,
                        model_dir, trace=not args.replay_untraced)
                  if args.replay_frames else None)
        episodes = skeleton_episodes(recordings, profile, model_dir)
        pipeline = timed('pipeline', benchmark_pipeline, model, promp, profile, episodes,
                         args.frames, args.reference_frames)
        graph = timed('graph', benchmark_graph, recordings[0], profile, args.frames,
                      model_dir=model_dir)
        nodes_only = timed('graph_no_cdr', benchmark_graph, recordings[0], profile,
                           args.frames, model_dir=model_dir, wire=False)
        micro, ik = timed('per_call', _micro_stages, model, folder, args.frames)
        # The same ProMP task in movement_primitives, in this run (skipped without it).
        peer = timed('promp_peer', benchmark_promp_peer, repeats=args.frames, fit_repeats=3)
        recording_names = [p.name for p in recordings]
    training = timed('training', training_time, args.training_data) if args.training else None
    bar.close()
    measured = {**pipeline['stages'], **graph['stages'], **nodes_only['stages'], **micro}
    # A stage that never ran on these frames (e.g. the IK on a too short reference run)
    # has no percentiles: listed apart, so every entry of `stages` has numbers.
    stages = {name: v for name, v in measured.items() if v['p50_us'] is not None}
    total, reference = pipeline['total'], pipeline['reference_total']
    result = {
        'threads': 1, 'blas_libraries_limited': blas_libraries, 'robot': ROBOT,
        'frames': args.frames,
        'input': {'recordings': recording_names, 'synth_seed': BENCH_SEED,
                  'frames_per_recording': [len(stamps) for stamps, _ in episodes],
                  'warmup_frames': pipeline['warmup_frames'],
                  'interactions': pipeline['interactions'],
                  'reaching_share': pipeline['reaching_share']},
        'predictor_weights': str(path),
        'stages': stages,
        'stages_not_run': [name for name in measured if name not in stages],
        'stage_groups': {group: [name for name in members if name in stages]
                         for group, members in (*_stage_groups(STAGES),
                                                ('graph', graph['stages']),
                                                ('graph_no_cdr', nodes_only['stages']),
                                                ('per_call', micro))},
        'total': total,
        'total_source': 'bare controller: LivePrediction.step + ReachingController.step per '
                        'frame (the in-process graph step, CDR included, is '
                        'stages.graph_step)',
        'reference_total': reference,
        'reference': {
            'frames': pipeline['reference_frames'],
            'subset': 'every frame of the first `frames` timed frames (from the start '
                      'of an interaction)',
            'lstm': 'torch HandPredictor re-run over the whole interaction history',
            'ik': 'scipy L-BFGS-B with finite differences (reference_solve), warm-started',
            'total_ours_same_frames': pipeline['total_on_reference_frames'],
            'max_command_difference_rad': pipeline['reference_max_command_difference_rad']},
        'speedup_p50': pipeline['speedup_p50'], 'speedup_p99': pipeline['speedup_p99'],
        'graph': graph['frames'],
        'memory': memory, 'training': training,
        'speedup_lstm_step_vs_rerun_p50': round(
            micro['lstm_rerun_history_torch']['p50_us'] / micro['lstm_step_numpy']['p50_us'],
            1),
        'speedup_ik_vs_lbfgsb_p50': ik['ik_speedup_p50'],
        'ik_mean_iterations': ik['ik_mean_iterations'],
        'ik_p99_iterations': ik['ik_p99_iterations'],
        'section_seconds': seconds,
        'promp_peer': peer,
        'machine': {**machine_before, 'speed_probe_us': {
            'before': machine_before['speed_probe_us'],
            'after': machine()['speed_probe_us']}},
    }
    result['goals'] = goals(result)
    _report(result)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1) + '\n')


def goals(result):
    """The issue's goals against this run: [{goal, measured, met}]."""
    stages, rows = {**result['stages'], 'total': result['total']}, []
    for text, stage, statistic, bound in STAGE_GOALS:
        if stage in stages:
            value = stages[stage][statistic]
            rows.append({'goal': text, 'measured': f'{value:.1f} us', 'met': value <= bound})
    rows.append({'goal': f'>= {GOAL_SPEEDUP:.0f}x faster than the reference at p50',
                 'measured': f'{result["speedup_p50"]}x',
                 'met': result['speedup_p50'] >= GOAL_SPEEDUP})
    peer = result.get('promp_peer')
    if peer and peer.get('conditioning_speedup_p50') is not None:
        rows.append({'goal': 'ProMP conditioning >= 2x faster than movement_primitives (p50)',
                     'measured': f'{peer["conditioning_speedup_p50"]}x',
                     'met': peer['conditioning_speedup_p50'] >= 2.0})
    return rows


def _report(result):
    inputs, total, reference = result['input'], result['total'], result['reference_total']
    print(f'per frame, skeleton in -> joint command out ({result["robot"]}, 1 thread, '
          f'{result["frames"]} frames after {inputs["warmup_frames"]} of warm-up: '
          f'{len(inputs["recordings"])} synthetic handshakes cycled, '
          f'{inputs["interactions"]} interactions, {inputs["reaching_share"]:.0%} of the '
          f'frames reaching)')
    _print_table(result['stages'], result['stage_groups'])
    if result['stages_not_run']:
        print(f'not run on these frames: {", ".join(result["stages_not_run"])}')
    probe = result['machine']['speed_probe_us']
    print(f'machine: {result["machine"]["cpus"]} cores, load {result["machine"]["load_1min"]}; '
          f'speed probe {probe["before"]} us before, {probe["after"]} us after (a fixed '
          f'workload of floats and 4x4 numpy calls: a larger number is a slower spell)')
    print(f'total (bare controller): p50 {total["p50_us"]} us, p99 {total["p99_us"]} us '
          f'(goal p99 <= {GOAL_TOTAL_P99_US:.0f} us: '
          f'{"met" if total["p99_us"] <= GOAL_TOTAL_P99_US else "not met"})')
    same = result['reference']['total_ours_same_frames']
    print(f'reference (LSTM re-run over the history, L-BFGS-B IK) on the first '
          f'{result["reference"]["frames"]} frames: p50 {reference["p50_us"]} us, p99 '
          f'{reference["p99_us"]} us; ours there p50 {same["p50_us"]} us, p99 '
          f'{same["p99_us"]} us: {result["speedup_p50"]}x faster at p50, '
          f'{result["speedup_p99"]}x at p99 (goal >= {GOAL_SPEEDUP:.0f}x: '
          f'{"met" if result["speedup_p50"] >= GOAL_SPEEDUP else "not met"} at p50); '
          f'commands within {result["reference"]["max_command_difference_rad"]} rad')
    graph = result['graph']
    print(f'in-process graph: {graph["camera_frames"]} camera frames, {graph["skeletons"]} '
          f'skeletons, {graph["commands"]} commands, dropped {graph["dropped"] or "none"}; '
          f'graph_step p50 {result["stages"]["graph_step"]["p50_us"]} us')
    memory = result['memory']
    if memory:
        print(f'looped replay of {memory["frames"]} frames ({memory["seconds"]} s): '
              f'{memory["skeletons"]} skeletons, {memory["commands"]} commands, dropped '
              f'{memory["dropped"] or "none"}; peak RSS {memory["rss_peak_before_mb"]} -> '
              f'{memory["rss_peak_after_mb"]} MB; RSS {memory["rss_at_baseline_mb"]} MB at '
              f'frame {memory["baseline_frame"]}, {memory["rss_at_end_mb"]} MB at the end '
              f'({memory["rss_growth_mb"]:+} MB); '
              + (f'traced Python {memory["traced_growth_mb"]:+} MB, peak '
                 f'{memory["traced_peak_mb"]} MB' if memory['traced'] else 'untraced'))
    training = result['training']
    if training:
        print(f'training on {training["corpus"]} ({training["episodes"]} episodes): '
              f'`handshake train` {training["train_command_seconds"]} s, of which the LSTM '
              f'({training["epochs"]} epochs) {training["predictor_train_seconds"]} s')
    print(f'online numpy LSTM step vs re-running torch over the history: '
          f'{result["speedup_lstm_step_vs_rerun_p50"]}x faster at p50')
    print(f'task-space IK (Pepper, {result["ik_mean_iterations"]} iterations per solve, '
          f'p99 {result["ik_p99_iterations"]:.0f}) vs the earlier L-BFGS-B: '
          f'{result["speedup_ik_vs_lbfgsb_p50"]}x faster at p50')
    peer = result['promp_peer']
    if 'skipped' in peer:
        print(f'ProMP against movement_primitives: skipped ({peer["skipped"]})')
    else:
        print(f'ProMP against movement_primitives ({peer["task"]}), p50 us ours / theirs: '
              + ', '.join(f'{name} {entry["ours"]["p50_us"]:.1f} / '
                          f'{entry["theirs"]["p50_us"]:.1f}'
                          for name, entry in peer['operations'].items()))
    print('goals:')
    width = max(len(row['goal']) for row in result['goals'])
    for row in result['goals']:
        print(f'  {row["goal"]:<{width}}  {row["measured"]:>12}  '
              f'{"met" if row["met"] else "NOT met"}')
