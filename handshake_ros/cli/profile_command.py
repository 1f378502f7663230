"""`handshake profile`: a robot profile derived from a URDF (robots/profile_derivation.py).

Pinocchio, the models and the episodes are imported when the command runs (cli/main.py)."""
from pathlib import Path
import sys

from handshake_ros.share_files import default_model_dir, PROMP_FILE


def add_parser(sub):
    parser = sub.add_parser(
        'profile', help='derive a robot profile (config/robots/NAME.yaml) from a URDF',
        description='Walk the chain from --base to --hand, find which four joints play the '
                    'learnt human arm angles (shoulder pitch, shoulder roll, elbow yaw, '
                    'elbow roll) with which sign and offset by comparing their axes with '
                    "the human arm's, hold the other joints of the chain at their URDF zero "
                    '(clipped into the limits), take the limits from the URDF, start at '
                    "the people's onset posture and fit the placement on the training "
                    'split. Prints why each joint got its angle and writes a commented '
                    'profile; refuses, with the reason, a chain that cannot realise the '
                    'four angles. The base link must be x forward, y left, z up (REP-103) '
                    'and the arm a right arm.',
        epilog='example: handshake profile --urdf '
               'example-robot-data:talos_data/robots/talos_reduced.urdf --base torso_2_link '
               '--hand gripper_right_base_link --out config/robots/talos.yaml')
    parser.add_argument('--urdf', required=True, metavar='FILE|example-robot-data:PATH',
                        help='the robot description: a file, or a path inside the '
                             'example-robot-data package (as the shipped profiles name it)')
    parser.add_argument('--base', required=True, metavar='LINK',
                        help='link the arm is expressed in (x forward, y left, z up), e.g. '
                             'the torso; joints between the URDF root and it are held')
    parser.add_argument('--hand', required=True, metavar='LINK',
                        help="link that meets the partner's hand (palm or gripper)")
    parser.add_argument('--out', metavar='FILE',
                        help='write the profile here (default: print it)')
    parser.add_argument('--overwrite', action='store_true', help='replace an existing --out')
    parser.add_argument('--name', help='robot name (default: the --out or URDF file name)')
    parser.add_argument('--data', default='data/train_episodes.npz', metavar='FILE.npz',
                        help='episodes for the placement fit, split as in training '
                             '(default: %(default)s)')
    parser.add_argument('--no-placement', action='store_true',
                        help='do not fit the placement (base_xyz 0, marked not fitted)')
    parser.add_argument('--models', metavar='DIR', help='trained models (default: shipped)')
    parser.add_argument('--test-fraction', type=float, default=0.2,
                        help='held-out share of performers, as in training (default: '
                             '%(default)s)')
    parser.add_argument('--seed', type=int, default=0,
                        help='split seed, as in training (default: %(default)s)')
    parser.set_defaults(run=run)


def run(args):
    from handshake_ros.core.atomic_files import check_can_write, staged_files
    from handshake_ros.core.promp import ProMP
    from handshake_ros.robots.profile_derivation import derive_profile, load_derived
    out = Path(args.out) if args.out else None
    if out is not None:
        if out.exists() and not args.overwrite:
            raise ValueError(f'--out {out} exists; pass --overwrite to replace it')
        check_can_write(out)
    episodes = None
    if not args.no_placement:
        data = Path(args.data)
        if not data.is_file():
            raise ValueError(f'--data {data} does not exist (make it with `handshake synth` '
                             f'and `handshake dataset`, see the README), or pass '
                             f'--no-placement')
        from handshake_ros.dataset.episode_store import load_episodes
        from handshake_ros.dataset.subject_split import split_by_performer
        loaded = load_episodes(data)
        train, _ = split_by_performer(loaded.performers, args.test_fraction, args.seed)
        episodes = [loaded.episodes[i] for i in train]
    models = Path(args.models) if args.models else default_model_dir()
    promp = ProMP.load(models / PROMP_FILE)
    name = args.name or (out.stem if out is not None else None)
    derivation = derive_profile(args.urdf, args.base, args.hand, promp, name=name,
                                training_episodes=episodes)
    load_derived(derivation)            # the loader's checks, before anything is written
    print(derivation.explanation(), file=sys.stderr if out is None else sys.stdout)
    if out is None:
        sys.stdout.write(derivation.yaml_text())
        return 0
    with staged_files(out) as (staged,):
        staged.write_text(derivation.yaml_text())
    print(f'wrote {out}')
    return 0
