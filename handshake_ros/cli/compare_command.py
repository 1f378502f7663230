"""`handshake compare`: two episode sets side by side (synthetic people against real ones).

The comparison (scipy, matplotlib) is imported when the command runs (cli/main.py)."""
import json
from pathlib import Path

#: The joints that can stand for the reaching hand (population_comparison.POINTS).
POINT_CHOICES = ('hand', 'wrist')


def add_parser(sub):
    parser = sub.add_parser(
        'compare', help='compare two episode sets (e.g. synthetic and real people)',
        description='Put two episode files of `handshake dataset` side by side, per '
                    'person: the final wrist (or hand) relative to the right shoulder in '
                    "the person's body frame, the responders' final canonical arm angles, "
                    'the reach duration (own onset to contact) and the peak speed. Writes '
                    'DIR/comparison.json (count, median, 5th/95th percentiles per set, and '
                    'the share of the real values inside the synthetic 5-95 % range) and '
                    'DIR/comparison.png.')
    parser.add_argument('--synthetic', required=True, metavar='A.npz',
                        help='the reference episodes (e.g. a `handshake synth` corpus)')
    parser.add_argument('--real', required=True, metavar='B.npz',
                        help='the episodes checked against them (e.g. real recordings)')
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='output folder for comparison.json and comparison.png')
    parser.add_argument('--point', choices=POINT_CHOICES, default='wrist',
                        help='the joint that stands for the reaching hand; the wrist is '
                             'measured by every tracker (NuiSI has no hand joint, so an '
                             'imported hand is an estimate) (default: %(default)s)')
    parser.set_defaults(run=run)


def run(args):
    from handshake_ros.dataset.episode_store import load_episodes
    from handshake_ros.learning.population_comparison import (compare_populations,
                                                              plot_comparison)
    synthetic, real = load_episodes(args.synthetic), load_episodes(args.real)
    comparison, values = compare_populations(synthetic, real, args.point,
                                             labels=('synthetic', 'real'))
    comparison['sets']['synthetic']['file'] = str(args.synthetic)
    comparison['sets']['real']['file'] = str(args.real)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'comparison.json').write_text(json.dumps(comparison, indent=1) + '\n')
    plot_comparison(out / 'comparison.png', comparison, values)
    print(f'{"statistic":<24} {"synthetic median [p5, p95]":>30} {"real median [p5, p95]":>30}'
          f' {"real inside":>11}')
    for name, entry in comparison['statistics'].items():
        a, b = entry['synthetic'], entry['real']
        print(f'{name:<24} {a["median"]:>10.3f} [{a["p5"]:>7.3f}, {a["p95"]:>7.3f}]'
              f'     {b["median"]:>10.3f} [{b["p5"]:>7.3f}, {b["p95"]:>7.3f}]'
              f'     {entry["real_inside_synthetic_p5_p95"]:>6.0%}')
    print(f'wrote {out / "comparison.json"} and {out / "comparison.png"} '
          f'({comparison["sets"]["synthetic"]["episodes"]} synthetic and '
          f'{comparison["sets"]["real"]["episodes"]} real episodes, point '
          f'{comparison["point"]})')
    return 0
