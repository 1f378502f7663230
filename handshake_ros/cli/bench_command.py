"""`handshake bench`: per-call latency of the learnt parts, measured on this machine."""
import itertools
import json
from pathlib import Path

import numpy as np
import torch

from handshake_ros.core.latency import time_call
from handshake_ros.core.promp import ProMP
from handshake_ros.core.promp_benchmark import benchmark_promp
from handshake_ros.learning.hand_predictor import HandPredictor, load_predictor
from handshake_ros.learning.predictor_benchmark import benchmark_predictor
from handshake_ros.robots.ik_benchmark import benchmark_ik
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE, PROMP_FILE


def add_parser(sub):
    parser = sub.add_parser(
        'bench', help='measure per-frame latency (p50/p99, microseconds)',
        description='Single-threaded latency of the online hand predictor (our numpy step, '
                    'torch with carried state, and torch re-run over the whole history as '
                    'the earlier public code did), of the ProMP (fit of 200 demos x 4 DoF, '
                    'one conditioning, a 100-step mean trajectory) and of the task-space IK '
                    'on Pepper (warm-started along a reaching target stream, against the '
                    'earlier L-BFGS-B with finite differences on a tenth of the frames). '
                    'Reports what it measured; nothing is asserted.')
    parser.add_argument('--frames', type=int, default=10000,
                        help='timed frames per stage after warm-up (default: %(default)s)')
    parser.add_argument('--models', metavar='DIR', default=None,
                        help='folder with hand_predictor.pt (default: the shipped models)')
    parser.add_argument('--json', metavar='FILE', help='also write the numbers as JSON')
    parser.set_defaults(run=run)


def _condition_cost(promp, repeats):
    """One joint-space conditioning of the shipped ProMP at a changing phase."""
    phases = itertools.cycle(np.linspace(0.05, 0.95, 37))
    value = promp.marginal(0.5)[0]
    variances = np.full(promp.dof, 1e-4)
    return time_call(lambda: promp.condition(next(phases), value, variances), repeats)


def run(args):
    if args.frames < 100:
        raise ValueError(f'--frames must be at least 100, got {args.frames}')
    torch.set_num_threads(1)
    folder = Path(args.models) if args.models else default_model_dir()
    path = folder / PREDICTOR_FILE
    if args.models and not path.is_file():
        raise FileNotFoundError(f'--models {folder}: no {PREDICTOR_FILE} there')
    model = load_predictor(path) if path.is_file() else HandPredictor().eval()
    stages = benchmark_predictor(model, frames=args.frames)
    stages.update(benchmark_promp(repeats=args.frames))
    ik = benchmark_ik('pepper', frames=args.frames)
    stages['ik_solve_pepper'] = ik['ik_solve']
    stages['ik_reference_lbfgsb_pepper'] = ik['ik_reference_lbfgsb']
    promp_path = folder / PROMP_FILE
    if promp_path.is_file():
        stages['condition_shipped_promp'] = _condition_cost(ProMP.load(promp_path), args.frames)
    result = {'threads': 1, 'frames': args.frames,
              'predictor_weights': str(path) if path.is_file() else 'untrained (same cost)',
              'stages': stages,
              'speedup_lstm_step_vs_rerun_p50': round(
                  stages['lstm_rerun_history_torch']['p50_us']
                  / stages['lstm_step_numpy']['p50_us'], 1),
              'speedup_ik_vs_lbfgsb_p50': ik['ik_speedup_p50'],
              'ik_mean_iterations': ik['ik_mean_iterations']}
    width = max(len(name) for name in stages)
    print(f'{"stage":<{width}}  {"p50 us":>9}  {"p99 us":>9}')
    for name, numbers in stages.items():
        print(f'{name:<{width}}  {numbers["p50_us"]:>9.2f}  {numbers["p99_us"]:>9.2f}')
    print(f'online numpy LSTM step vs re-running torch over the history: '
          f'{result["speedup_lstm_step_vs_rerun_p50"]}x faster at p50')
    print(f'task-space IK (Pepper, {ik["ik_mean_iterations"]} iterations per solve) vs the '
          f'earlier L-BFGS-B: {ik["ik_speedup_p50"]}x faster at p50')
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1) + '\n')
