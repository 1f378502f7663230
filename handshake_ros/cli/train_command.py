"""`handshake train`: the hand predictor and the reaching ProMP from an episode file.

The data, the training (torch) and the plots are imported when the command runs
(cli/main.py)."""
import argparse
from dataclasses import asdict
import json
from pathlib import Path

from handshake_ros.core.atomic_files import staged_files
from handshake_ros.core.rbf_basis import BASIS_PRESETS
from handshake_ros.learning.arm_demos import ANGLE_NAMES, PEOPLE
from handshake_ros.learning.hand_predictor import FEATURES
from handshake_ros.learning.predictor_training import TrainingSettings
from handshake_ros.share_files import PREDICTOR_FILE, PROMP_FILE

REPORT_FILE = 'training_report.json'
#: Everything `train` writes into DIR (save_predictor puts the config beside the weights).
OUTPUT_FILES = (PREDICTOR_FILE, str(Path(PREDICTOR_FILE).with_suffix('.json')), PROMP_FILE,
                'loss.png', 'promp.png', REPORT_FILE)


def add_parser(sub):
    defaults = TrainingSettings()
    parser = sub.add_parser(
        'train', help='train the hand predictor (LSTM) and the reaching ProMP',
        description='Train the online hand predictor (2-layer LSTM, hidden 64) on the '
                    'partners of the episodes, split by performer, and learn a ProMP of the '
                    'canonical right-arm angles of the reaches. Writes the models, '
                    'training_report.json (test errors vs. baselines, ProMP reconstruction '
                    'error), loss.png and promp.png into DIR.')
    parser.add_argument('--data', required=True, metavar='FILE.npz',
                        help='episode file from `handshake dataset`')
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='output folder; one that already holds files of an earlier '
                             'training is refused unless --overwrite is given')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace the model files, report and plots already in DIR '
                             '(each file at once, only when training has finished)')
    parser.add_argument('--epochs', type=int, default=defaults.epochs,
                        help='training epochs (default: %(default)s)')
    parser.add_argument('--batch-size', type=int, default=defaults.batch_size,
                        help='default: %(default)s')
    parser.add_argument('--learning-rate', type=float, default=defaults.learning_rate,
                        help='Adam step size (default: %(default)s)')
    parser.add_argument('--seed', type=int, default=defaults.seed,
                        help='seed of the split, initialisation and shuffling (default: '
                             '%(default)s)')
    parser.add_argument('--split-seed', type=int, default=None, metavar='S',
                        help='seed of the split alone (default: --seed), to compare '
                             'training seeds or settings on the same test performers')
    parser.add_argument('--test-fraction', type=float, default=0.2,
                        help='share of performers held out for testing (default: %(default)s)')
    parser.add_argument('--validation-fraction', type=float, default=0.15,
                        help='share of the training performers used to pick the best epoch '
                             '(default: %(default)s)')
    parser.add_argument('--input-noise', type=float, default=defaults.input_noise, metavar='M',
                        help='std of the noise added to training inputs (default: %(default)s m)')
    parser.add_argument('--features', choices=sorted(FEATURES), default=defaults.features,
                        help='what posture the LSTM sees: arm_from_shoulder (elbow, wrist and '
                             'hand relative to the right shoulder), right_arm (shoulder, '
                             'elbow, wrist and hand relative to SpineShoulder) or upper_body '
                             "(all 15 joints, the paper's input) (default: %(default)s)")
    parser.add_argument('--hand-motion', action=argparse.BooleanOptionalAction,
                        default=defaults.hand_motion,
                        help="also give the LSTM the hand's step since the previous frame: "
                             'how far a hand still goes is in how fast it moves, and that '
                             'transfers from synthetic to real people better than the arm '
                             'posture does (default: %(default)s)')
    parser.add_argument('--motion-frames', type=int, default=defaults.motion_frames,
                        metavar='N',
                        help="the hand motion is the hand's mean step per frame over the last "
                             'N frames: one frame is mostly tracker jitter late in a reach '
                             '(default: %(default)s)')
    parser.add_argument('--absolute', action='store_true',
                        help="predict the final hand itself (the paper's output) instead of "
                             "the hand's remaining displacement from where it is now")
    parser.add_argument('--scale-augmentation', type=float,
                        default=defaults.scale_augmentation, metavar='S',
                        help='scale each training sequence by a factor drawn from 1 +- S '
                             '(default: %(default)s)')
    parser.add_argument('--direction-augmentation', type=float,
                        default=defaults.direction_augmentation, metavar='RAD',
                        help="turn each training sequence's arm about the shoulder by a yaw "
                             'and a pitch drawn from +- RAD (default: %(default)s)')
    parser.add_argument('--check-data', action='append', default=[], metavar='FILE.npz',
                        help='another episode file (e.g. real recordings) on which every '
                             'episode is used to check the trained models: LSTM errors '
                             "against the baselines and the ProMP's 2-sigma band, reported "
                             'beside the test split (repeatable)')
    parser.add_argument('--basis', default='auto',
                        choices=['auto', *BASIS_PRESETS],
                        help='ProMP basis preset, or "auto": the one under which a ProMP '
                             'fitted on the training performers best explains the validation '
                             "performers' reaches (default: %(default)s)")
    parser.add_argument('--promp-people', choices=sorted(PEOPLE), default='responder',
                        help='whose reaches, each from its own onset, are ProMP '
                             'demonstrations; the robot plays the responder '
                             '(default: %(default)s)')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.set_defaults(run=run)


def _check_out(out, overwrite):
    """Refuse before training when DIR cannot take the outputs or would lose earlier ones
    without --overwrite."""
    if out.exists() and not out.is_dir():
        raise ValueError(f'--out {out} is a file, not a folder')
    present = [name for name in OUTPUT_FILES if (out / name).exists()]
    if present and not overwrite:
        raise ValueError(f'{out} already holds {", ".join(present)}; give --overwrite to '
                         f'replace them, or another --out')


def _performers(episodes, indices):
    return sorted({episodes[i].performer for i in indices})


def run(args):
    from handshake_ros.dataset.episode_store import load_episodes
    from handshake_ros.dataset.frame_rate import episode_set_at_model_rate
    from handshake_ros.dataset.subject_split import split_by_performer
    from handshake_ros.learning.arm_demos import arm_demos
    from handshake_ros.learning.basis_selection import compare_bases
    from handshake_ros.learning.hand_predictor import save_predictor
    from handshake_ros.learning.held_out_checks import (band_share, expected_length,
                                                        held_out_checks, predictor_errors)
    from handshake_ros.learning.partner_sequences import partner_sequences
    from handshake_ros.learning.predictor_training import train_predictor
    from handshake_ros.learning.training_plots import plot_losses, plot_promp
    settings = TrainingSettings(epochs=args.epochs, batch_size=args.batch_size,
                                learning_rate=args.learning_rate, seed=args.seed,
                                input_noise=args.input_noise, features=args.features,
                                residual=not args.absolute, hand_motion=args.hand_motion,
                                motion_frames=args.motion_frames,
                                scale_augmentation=args.scale_augmentation,
                                direction_augmentation=args.direction_augmentation)
    out = Path(args.out)
    _check_out(out, args.overwrite)
    data = episode_set_at_model_rate(load_episodes(args.data), args.data)
    checks = {str(path): episode_set_at_model_rate(load_episodes(path), path)
              for path in args.check_data}
    out.mkdir(parents=True, exist_ok=True)
    episodes = data.episodes
    performers = len(set(data.performers.tolist()))
    if performers < 3:
        raise ValueError(f'{args.data}: {performers} performers; training needs at least 3 '
                         f'(train, validation and test are split by performer)')
    split_seed = args.seed if args.split_seed is None else args.split_seed
    train_idx, test_idx = split_by_performer(data.performers, args.test_fraction, split_seed)
    fit_rel, val_rel = split_by_performer(data.performers[train_idx], args.validation_fraction,
                                          split_seed + 1)
    fit_idx, val_idx = train_idx[fit_rel], train_idx[val_rel]
    train = partner_sequences([episodes[i] for i in fit_idx])
    validation = partner_sequences([episodes[i] for i in val_idx])
    test = partner_sequences([episodes[i] for i in test_idx])
    result = train_predictor(train, validation, test, settings, quiet=args.quiet)
    expected = expected_length(train)
    errors = predictor_errors(result.model, test, expected)

    per_episode = [arm_demos([e], args.promp_people) for e in episodes]
    fit_demos = [d for i in fit_idx for d in per_episode[i]]
    validation_demos = [d for i in val_idx for d in per_episode[i]]
    demos = [d for demo_list in per_episode for d in demo_list]
    promp, basis_name, rmse, candidates = compare_bases(fit_demos, validation_demos, demos,
                                                        args.basis, ANGLE_NAMES)
    test_demos = [d for i in test_idx for d in per_episode[i]]
    checked = {path: held_out_checks(result.model, promp, check.episodes, expected)
               for path, check in checks.items()}
    report = {
        'data': {'file': str(args.data), 'episodes': len(episodes),
                 'train_episodes': len(fit_idx), 'validation_episodes': len(val_idx),
                 'test_episodes': len(test_idx),
                 'split_seed': split_seed,
                 'train_performers': _performers(episodes, fit_idx),
                 'validation_performers': _performers(episodes, val_idx),
                 'test_performers': _performers(episodes, test_idx), 'fps': data.fps},
        'predictor': {
            'file': PREDICTOR_FILE, 'test_error_m': errors['predictor'],
            'epochs': settings.epochs, 'train_seconds': round(result.seconds, 2),
            'best_epoch': result.best_epoch,
            'sequences': {'train': len(train), 'validation': len(validation),
                          'test': len(test)},
            'loss_at_best_epoch_m2': {
                'train': result.train_loss[result.best_epoch - 1],
                'validation': result.validation_loss[result.best_epoch - 1],
                'test': result.test_loss[result.best_epoch - 1]},
            'settings': asdict(settings), 'architecture': asdict(result.model.config)},
        'baselines': {'last_observed': errors['last_observed'],
                      'constant_velocity': errors['constant_velocity']},
        'baseline_settings': {'expected_length_frames': errors['expected_length_frames']},
        'promp': {'file': PROMP_FILE, 'demos': len(demos), 'people': args.promp_people,
                  'basis': {'name': basis_name, **asdict(promp.basis)},
                  'reconstruction_rmse_rad': dict(zip(ANGLE_NAMES,
                                                      [round(float(v), 5) for v in rmse])),
                  'basis_candidates': candidates,
                  'basis_rule': 'preset with the highest log-likelihood of the validation '
                                'performers trajectories under a ProMP fitted on the '
                                'training performers; then fitted on all demos',
                  'test_band_share': band_share(promp, test_demos) if test_demos else None},
        # Every episode of each --check-data file, with the same measures: the models
        # have seen none of them.
        'checks': checked,
    }
    # Written only now, each beside its place first: a run stopped earlier or failing
    # here leaves the earlier models as they were.
    _check_out(out, args.overwrite)  # again: another run may have written DIR meanwhile
    with staged_files(*(out / name for name in OUTPUT_FILES)) as paths:
        staged = dict(zip(OUTPUT_FILES, paths))
        save_predictor(result.model, staged[PREDICTOR_FILE])
        promp.save(staged[PROMP_FILE])
        plot_losses(staged['loss.png'], result)
        plot_promp(staged['promp.png'], promp, demos)
        staged[REPORT_FILE].write_text(json.dumps(report, indent=1) + '\n')
    e, b = errors['predictor'], errors
    print(f'hand predictor: {settings.epochs} epochs in {result.seconds:.1f} s (best validation '
          f'epoch {result.best_epoch}); mean final-hand error on the test split (m) after '
          f'25/50/75/100 % observed: '
          f'{e["25"]}/{e["50"]}/{e["75"]}/{e["100"]} (last observed '
          f'{"/".join(str(v) for v in b["last_observed"].values())}, constant velocity '
          f'{"/".join(str(v) for v in b["constant_velocity"].values())})')
    print(f'ProMP: {len(demos)} demos, basis {basis_name} ({promp.basis.count} bases), '
          f'reconstruction RMSE {", ".join(f"{v:.4f}" for v in rmse)} rad')
    for path, check in checked.items():
        e, share = check['hand_predictor_error_m'], check['promp_band_share']['share']
        print(f'{path} ({check["episodes"]} episodes): final-hand error (m) after 25/50/75/100 '
              f'% observed {"/".join(str(v) for v in e["predictor"].values())} (last observed '
              f'{"/".join(str(v) for v in e["last_observed"].values())}); responders inside '
              f'the ProMP 2-sigma band: '
              f'{", ".join(f"{k} {v:.0%}" for k, v in share.items())}')
    print(f'wrote {out}')
