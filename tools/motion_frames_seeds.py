"""How the hand motion's window (`handshake train --motion-frames`) changes the LSTM's
final-hand error, over several training seeds on one split, so that a difference is
not one seed's luck. Each run is a `handshake train` (about a minute on 2 cores).

    python tools/motion_frames_seeds.py --data data/train_episodes.npz \
        --check-data data/real_episodes.npz --json results/motion_frames_seeds.json
"""
import argparse
import json
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

from handshake_ros.benchmarks.report import write_report
from handshake_ros.core.progress import progress_bar

FRACTIONS = ('25', '50', '75', '100')


def train_once(data, check_data, frames, seed, split_seed, epochs, out):
    """(synthetic test errors, check-data errors or None) of one training run."""
    command = [shutil.which('handshake') or 'handshake', 'train', '--data', str(data),
               '--out', str(out), '--overwrite', '--quiet', '--epochs', str(epochs),
               '--seed', str(seed), '--split-seed', str(split_seed),
               '--motion-frames', str(frames)]
    if check_data:
        command += ['--check-data', str(check_data)]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    report = json.loads((Path(out) / 'training_report.json').read_text())
    checks = report.get('checks', {})
    real = next(iter(checks.values()))['hand_predictor_error_m']['predictor'] \
        if checks else None
    return report['predictor']['test_error_m'], real


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--data', required=True, help='training episodes (.npz)')
    parser.add_argument('--check-data', help='episodes to check on, e.g. real people (.npz)')
    parser.add_argument('--frames', default='1,4',
                        help='comma-separated --motion-frames values (default: %(default)s)')
    parser.add_argument('--seeds', type=int, default=6,
                        help='training seeds 0..N-1 for each (default: %(default)s)')
    parser.add_argument('--split-seed', type=int, default=0,
                        help='the one split of every run (default: %(default)s)')
    parser.add_argument('--epochs', type=int, default=100, help='(default: %(default)s)')
    parser.add_argument('--json', help='write the figures here')
    args = parser.parse_args(argv)
    frames = [int(value) for value in args.frames.split(',')]
    runs = []
    with tempfile.TemporaryDirectory() as scratch:
        bar = progress_bar([(f, s) for f in frames for s in range(args.seeds)],
                           desc='trainings', unit='run')
        for frame_count, seed in bar:
            synthetic, real = train_once(args.data, args.check_data, frame_count, seed,
                                         args.split_seed, args.epochs, Path(scratch) / 'out')
            runs.append({'motion_frames': frame_count, 'seed': seed, 'synthetic': synthetic,
                         'real': real})
    summary = {}
    for frame_count in frames:
        mine = [run for run in runs if run['motion_frames'] == frame_count]
        summary[str(frame_count)] = {
            people: {key: [min(run[people][key] for run in mine),
                           max(run[people][key] for run in mine)] for key in FRACTIONS}
            for people in ('synthetic', 'real') if mine[0][people] is not None}
    print('motion_frames  people     ' + '  '.join(f'{k:>15s} %' for k in FRACTIONS))
    for frame_count, people in summary.items():
        for name, ranges in people.items():
            cells = '  '.join(f'{low:.4f}-{high:.4f}' for low, high in ranges.values())
            print(f'{frame_count:>13s}  {name:9s}  {cells}')
    write_report({'data': args.data, 'check_data': args.check_data,
                  'split_seed': args.split_seed, 'epochs': args.epochs,
                  'range_min_max_m': summary, 'runs': runs}, args.json)


if __name__ == '__main__':
    sys.exit(main())
