"""`handshake synth`: write synthetic NTU-format handshake recordings.

The generator (scipy) is imported when the command runs (cli/main.py)."""
from handshake_ros.core.progress import progress_bar


def add_parser(sub):
    parser = sub.add_parser(
        'synth', help='write synthetic two-person handshake recordings (.skeleton)',
        description='Write N synthetic two-person handshake recordings as NTU RGB+D '
                    '.skeleton files (action A058) plus DIR/manifest.json with the ground '
                    'truth of each file (defect, motion onset, contact, meeting point, '
                    'initiator). Deterministic for a seed. The corpus is written beside '
                    'DIR and then takes its place, so a stopped run leaves the earlier '
                    'corpus whole.')
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='output folder: new, empty, or a corpus of an earlier run '
                             '(replaced); a folder holding any other file is refused')
    parser.add_argument('--count', type=int, default=60, metavar='N',
                        help='number of recordings (default: %(default)s)')
    parser.add_argument('--seed', type=int, default=0, metavar='S',
                        help='random seed (default: %(default)s)')
    parser.add_argument('--defect-share', type=float, default=0.3, metavar='F',
                        help='share of files with a defect: left-hand shake, tracking loss, '
                             'jump, third body, swapped body order, missing skeleton '
                             '(default: %(default)s)')
    parser.add_argument('--clean', action='store_true', help='no defects at all')
    parser.add_argument('--performers', type=int, default=0, metavar='P',
                        help='number of distinct performer pairs (default: count / 3)')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.set_defaults(run=run)


def run(args):
    from handshake_ros.synth.corpus import SynthSettings, write_corpus
    settings = SynthSettings(count=args.count, seed=args.seed, defect_share=args.defect_share,
                             clean=args.clean, performers=args.performers)
    with progress_bar(total=settings.count, desc='synth', unit='file', quiet=args.quiet) as bar:
        manifest = write_corpus(args.out, settings, progress=lambda _: bar.update())
    defects = sum(1 for entry in manifest['files'].values() if entry['defect'] != 'none')
    print(f'wrote {len(manifest["files"])} recordings ({defects} with defects) and '
          f'manifest.json to {args.out}')
