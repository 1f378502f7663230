"""`handshake dataset`: extract handshake episodes from a folder of NTU files.

The readers and the extraction (scipy) are imported when the command runs (cli/main.py)."""
import json
from pathlib import Path
import sys

from handshake_ros.core.atomic_files import check_can_write, staged_files
from handshake_ros.core.progress import progress_bar
from handshake_ros.dataset.extraction_settings import ExtractionSettings
from handshake_ros.dataset.nuisi_labels import NUISI_LABELS, parse_labels
from handshake_ros.ntu.file_names import HANDSHAKE_ACTION


def add_parser(sub):
    defaults = ExtractionSettings()
    parser = sub.add_parser(
        'dataset', help='extract handshake episodes from NTU .skeleton files',
        description='Select the handshake files (A058) of an NTU RGB+D skeleton folder '
                    '(real or from `handshake synth`), follow both people by bodyID, reject '
                    'bad episodes (left-hand shakes, untracked joints, jumps, missing '
                    'bodies), cut each to motion onset .. contact and write them to a '
                    'versioned .npz, with a JSON report of what was kept and why not. With '
                    '--bag, the same from rosbag2 recordings of a camera skeleton topic, '
                    'cut into one recording per handshake; with --nuisi or --nuitrack, from '
                    'the NuiSI dataset (processed arm sequences, or raw Nuitrack streams).')
    parser.add_argument('--ntu-dir', metavar='DIR',
                        help='folder with .skeleton files (searched recursively)')
    parser.add_argument('--bag', action='append', metavar='PATH',
                        help='instead of --ntu-dir: a rosbag2 bag (folder with metadata.yaml, '
                             'or its .mcap/.db3 file) of a camera skeleton topic, or a folder '
                             'of bags; repeatable. Each bag may hold several handshakes one '
                             'after another; each becomes an episode or a rejection')
    parser.add_argument('--topic', metavar='NAME',
                        help='with --bag: the camera topic (geometry_msgs/PoseArray, 25 or 15 '
                             'joints per body, or the Azure Kinect K4ABT MarkerArray); default: '
                             'the one such topic of each bag')
    parser.add_argument('--performer', type=int, action='append', metavar='N',
                        help='with --bag: performer id of the people in the bags, for the '
                             'by-performer split (once for all bags, or once per bag in the '
                             'order of --bag); default: a new id per bag, from 1001, so bag '
                             'ids never meet NTU ones (1..999)')
    parser.add_argument('--nuisi', metavar='FILE.npz',
                        help='instead of --ntu-dir: NuiSI processed sequences (seq_000.. (T, '
                             '18) right shoulder, elbow, wrist of both people in their own body '
                             'frames, and labels); hand and torso are estimated, the two people '
                             'placed facing each other with their hands together at contact')
    parser.add_argument('--nuisi-labels', nargs='+', default=['handshake'], metavar='LABEL',
                        help='with --nuisi: the sequence labels to import, by name or number ('
                             + ', '.join(f'{k} {v}' for k, v in NUISI_LABELS.items())
                             + '; default: handshake)')
    parser.add_argument('--nuitrack', nargs=2, metavar=('P1.txt', 'P2.txt'),
                        help='instead of --ntu-dir: the raw Nuitrack text streams of one NuiSI '
                             'session, one camera per person, aligned by timestamp and cut into '
                             'interactions; performer id 20001')
    parser.add_argument('--out', required=True, metavar='FILE.npz', help='episode file')
    parser.add_argument('--report', required=True, metavar='FILE.json', help='report file')
    parser.add_argument('--action', type=int, default=HANDSHAKE_ACTION,
                        help='NTU action id to select (default: %(default)s, shaking hands)')
    parser.add_argument('--skip-list', metavar='FILE',
                        help='sample names to skip, one per line (e.g. the NTU list of '
                             'samples with missing skeletons)')
    parser.add_argument('--max-joint-step', type=float, default=defaults.max_joint_step,
                        metavar='M', help='largest joint motion per frame before an episode '
                                          'counts as discontinuous (default: %(default)s m)')
    parser.add_argument('--max-contact-distance', type=float,
                        default=defaults.max_contact_distance, metavar='M',
                        help='hands closer than this have met (default: %(default)s m)')
    parser.add_argument('--min-frames', type=int, default=defaults.min_frames,
                        help='shortest episode kept (default: %(default)s frames)')
    parser.add_argument('--cross-hand-tolerance', type=float,
                        default=defaults.cross_hand_tolerance, metavar='M',
                        help='right hands that come within this of the closest hand pair meet, '
                             'so an occluded left hand tracked a little nearer is no cross-hand '
                             'shake (default: %(default)s m)')
    parser.add_argument('--truth', metavar='MANIFEST.json',
                        help='ground truth of a synthetic corpus (`handshake synth` writes '
                             'DIR/manifest.json): adds a `truth` section to the report with '
                             'decision mismatches and onset/contact errors in frames')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.set_defaults(run=run)


def run(args):
    from handshake_ros.dataset.build import (build_dataset, compare_with_manifest,
                                             find_skeleton_files, load_manifest,
                                             read_skip_list)
    check_can_write(args.out, args.report)
    settings = ExtractionSettings(max_joint_step=args.max_joint_step,
                                  max_contact_distance=args.max_contact_distance,
                                  min_frames=args.min_frames,
                                  cross_hand_tolerance=args.cross_hand_tolerance)
    if args.nuisi or args.nuitrack:
        return run_nuisi(args, settings)
    if args.bag:
        return run_bags(args, settings)
    if not args.ntu_dir:
        raise ValueError('give --ntu-dir DIR, --bag PATH, --nuisi FILE.npz or --nuitrack '
                         'P1.txt P2.txt (see --help)')
    skip = read_skip_list(args.skip_list) if args.skip_list else set()
    manifest = load_manifest(args.truth) if args.truth else None
    files, unreadable = find_skeleton_files(args.ntu_dir)
    for folder, error in unreadable:
        print(f'handshake dataset: warning: cannot read {folder} ({error}); its files are '
              f'left out (listed in the report under unreadable_folders)', file=sys.stderr)
    with progress_bar(total=len(files), desc='dataset', unit='file', quiet=args.quiet) as bar:
        episodes, report = build_dataset(files, settings, action=args.action, skip=skip,
                                         progress=lambda _: bar.update(),
                                         unreadable_folders=unreadable)
    if report['selected'] == 0:
        raise ValueError(f'none of the {len(files)} files under {args.ntu_dir} is of action '
                         f'A{args.action:03d} (or all are on the skip list)')
    if manifest is not None:
        report['truth'] = compare_with_manifest(report, manifest)
    write_outputs(args, episodes, settings.fps, settings.as_dict(), report)
    rejected = _rejected(report)
    print(f'{report["files_seen"]} files seen, {report["episodes"]} episodes written to '
          f'{args.out}; rejected: {rejected}')
    if args.truth:
        truth = report['truth']
        onset, contact = truth['onset_error_frames'], truth['contact_error_frames']
        print(f'against {args.truth}: {len(truth["mismatches"])} decision mismatches; onset '
              f'error frames {onset}; contact error frames {contact}')
        if truth['mismatches']:
            return 1


def _rejected(report):
    return ', '.join(f'{k} {v}' for k, v in report['rejected'].items()) or 'none'


def write_outputs(args, episodes, fps, settings, report):
    """The episode file and the report, each whole or not at all; with no episode the
    report alone (it says why) and an error: an empty episode file would train nothing.
    Episodes are written at the models' 30 fps (dataset/frame_rate.py); returns that."""
    from handshake_ros.dataset.episode_store import save_episodes
    from handshake_ros.dataset.frame_rate import at_model_rate, needs_resampling
    if episodes and needs_resampling(fps):
        report['resampled_from_fps'] = round(float(fps), 3)
        episodes, fps = at_model_rate(episodes, fps)
    text = json.dumps(report, indent=1) + '\n'
    if not episodes:
        with staged_files(args.report) as (report_path,):
            report_path.write_text(text)
        earlier = ' (the earlier one is left as it was)' if Path(args.out).exists() else ''
        raise ValueError(f'no usable episode (rejected: {_rejected(report)}); nothing written '
                         f'to {args.out}{earlier}, see {args.report}')
    with staged_files(args.out, args.report) as (out_path, report_path):
        save_episodes(out_path, episodes, fps, settings)
        report_path.write_text(text)
    return fps


def run_bags(args, settings):
    """`--bag`: the handshakes of rosbag2 camera recordings, same episode file and report."""
    from handshake_ros.dataset.bag_recordings import build_bag_dataset, describe, find_bags
    for option, given in (('--ntu-dir', args.ntu_dir), ('--skip-list', args.skip_list),
                          ('--truth', args.truth)):
        if given:
            raise ValueError(f'{option} is for NTU folders and cannot be used with --bag')
    bags = find_bags(args.bag)
    with progress_bar(total=len(bags), desc='dataset', unit='bag', quiet=args.quiet) as bar:
        episodes, report, fps = build_bag_dataset(bags, settings, topic=args.topic,
                                                  performers=args.performer,
                                                  progress=lambda _: bar.update())
    write_outputs(args, episodes, fps, report['settings'], report)
    print(f'{describe(report)}; wrote {args.out}')


def run_nuisi(args, settings):
    """`--nuisi` / `--nuitrack`: NuiSI recordings, same episode file and report."""
    from handshake_ros.dataset.nuisi import build_nuisi_dataset
    from handshake_ros.dataset.nuitrack_pairs import build_nuitrack_dataset
    for option, given in (('--ntu-dir', args.ntu_dir), ('--bag', args.bag),
                          ('--skip-list', args.skip_list), ('--truth', args.truth),
                          ('--nuitrack' if args.nuisi else '--nuisi',
                           args.nuitrack if args.nuisi else None)):
        if given:
            raise ValueError(f'{option} cannot be used with '
                             f'{"--nuisi" if args.nuisi else "--nuitrack"}')
    if args.nuisi:
        labels = parse_labels(args.nuisi_labels)
        episodes, report = build_nuisi_dataset(args.nuisi, labels, settings)
        fps, seen = settings.fps, (f'{report["sequences_seen"]} sequences seen, '
                                   f'{report["selected"]} with label '
                                   f'{", ".join(NUISI_LABELS[k] for k in labels)}')
    else:
        episodes, report, fps = build_nuitrack_dataset(*args.nuitrack, settings)
        seen = f'{report["interactions"]} interactions seen in {report["frames"]} frames'
    fps = write_outputs(args, episodes, fps, report['settings'], report)
    rejected = _rejected(report)
    print(f'{seen}, {report["episodes"]} episodes written to {args.out} ({fps:.4g} fps); '
          f'rejected: {rejected}')
