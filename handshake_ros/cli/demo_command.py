"""`handshake demo`: the main job on a fresh machine (no ROS, camera, GPU or downloads).

The graph, the fake robot and the figures are imported when the command runs
(cli/main.py)."""
import logging

from handshake_ros.core.progress import progress_bar
from handshake_ros.robots.actuator_model import ACTUATOR_MODES
from handshake_ros.share_files import available_profiles, chosen_profiles

#: The spatial figures' robots by default: the three profiles written by hand.
SPATIAL_ROBOTS = 'pepper,elenoide,romeo'


def add_parser(sub):
    parser = sub.add_parser(
        'demo', help='the whole graph in-process on synthetic handshakes, with figures',
        description='Generate (or reuse) deterministic synthetic handshakes with people '
                    'never seen in training, run the whole node graph on each in the '
                    'in-process runtime with the shipped models and the pybullet fake robot, '
                    'and write report.json, summary.md, the paper-style figures (prediction '
                    'snapshots, interaction, spatial robustness per robot) and an animation '
                    "of the robot meeting the partner's hand into DIR. Figures an earlier "
                    'demo wrote there for another robot are removed; a file of the same '
                    'name that no demo wrote stops it before any work.')
    parser.add_argument('--out', default='handshake_demo', metavar='DIR',
                        help='output folder (default: %(default)s)')
    parser.add_argument('--robot', default='pepper',
                        help=f'robot profile (default: %(default)s; shipped: '
                             f'{", ".join(available_profiles())})')
    parser.add_argument('--episodes', type=int, default=12, metavar='N',
                        help='handshakes to replay (default: %(default)s)')
    parser.add_argument('--size', default='640x480', metavar='WxH',
                        help='animation size in pixels (default: %(default)s; the legend '
                             'is drawn from 200 pixels high)')
    parser.add_argument('--grid', type=int, default=3, choices=(1, 2, 3, 4, 5),
                        help='partner positions per axis of the spatial grid (default: '
                             '%(default)s)')
    parser.add_argument('--actuator', choices=ACTUATOR_MODES, default='ideal',
                        help='ideal: the fake robot follows each setpoint at once (within its '
                             "velocity limits); profile: with the robot profile's command "
                             'delay and first-order lag, like the real arm (default: '
                             '%(default)s)')
    parser.add_argument('--spatial-robots', action='append', metavar='NAME[,NAME...]',
                        help='robots of the spatial robustness figures: names, a comma list '
                             f'or all (repeatable; default: {SPATIAL_ROBOTS}; each adds a few '
                             'seconds)')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.set_defaults(run=run)


def _size(text):
    try:
        width, height = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise ValueError(f'--size must be WIDTHxHEIGHT, got {text!r}') from None
    if width < 16 or height < 16:
        raise ValueError(f'--size must be at least 16x16, got {text!r}')
    return width, height


def run(args):
    from handshake_ros.evaluation.demo import GRID_OFFSETS, run_demo, summary_table
    if args.episodes < 1:
        raise ValueError(f'--episodes must be >= 1, got {args.episodes}')
    size = _size(args.size)
    span = GRID_OFFSETS[-1]
    grid = tuple(span * (2 * i / (args.grid - 1) - 1) for i in range(args.grid)) \
        if args.grid > 1 else (0.0,)
    robots = chosen_profiles(args.spatial_robots, '--spatial-robots', (SPATIAL_ROBOTS,))
    logging.getLogger('handshake_ros.sim.fake_robot').setLevel(logging.ERROR)
    logging.getLogger('handshake_ros.inprocess').setLevel(logging.ERROR)
    total = 1 + args.episodes + 2 + len(robots)
    with progress_bar(total=total, desc='demo', unit='step', quiet=args.quiet) as bar:
        report = run_demo(args.out, args.robot, args.episodes, size, grid, robots,
                          progress=lambda _: bar.update(), actuator=args.actuator)
    print(summary_table(report))
    print(f'wrote report.json, summary.md, figures and meeting.gif to {args.out} in '
          f'{report["wall_seconds"]:.0f} s')
