"""`handshake evaluate`: closed loop on held-out partners, per robot and method.

The models, the fake robot (pybullet) and the plots are imported when the command runs
(cli/main.py)."""
from dataclasses import replace
import json
import logging
from pathlib import Path

from handshake_ros.control.controller_settings import ControllerSettings, METHODS
from handshake_ros.core.progress import progress_bar
from handshake_ros.robots.actuator_model import ACTUATOR_MODES, chosen_actuator
from handshake_ros.share_files import (available_profiles, chosen_profiles, default_model_dir,
                                       PREDICTOR_FILE, PROMP_FILE)


def add_parser(sub):
    parser = sub.add_parser(
        'evaluate', help='closed-loop evaluation on held-out partners with the fake robot',
        description='Replay held-out episodes (the test performers of `handshake train`): '
                    'the initiator is the human partner, the robot stands where the '
                    'responder stood, the controller drives the pybullet robot. Writes '
                    'DIR/evaluation.json (final error, arrival and onset delay, jerk, limit '
                    'violations per robot and method, over reachable partner hands and '
                    'over all) and plots per robot.')
    parser.add_argument('--robot', action='append', metavar='NAME[,NAME...]',
                        help='robot profile, a comma list, or all (repeatable; default: all '
                             f'shipped: {", ".join(available_profiles())}); one table, and '
                             "each robot's reachable share in evaluation.json")
    parser.add_argument('--models', metavar='DIR', help='trained models (default: shipped)')
    parser.add_argument('--data', required=True, metavar='FILE.npz',
                        help='episodes from `handshake dataset`')
    parser.add_argument('--out', metavar='DIR', help='output folder (required unless '
                        '--fit-placement)')
    parser.add_argument('--methods', default=','.join(METHODS),
                        help='comma-separated (default: %(default)s); promp_oracle is '
                             'promp_lstm told the true final hand from the first frame: the '
                             'floor a perfect predictor would reach')
    parser.add_argument('--episodes', type=int, default=0, metavar='N',
                        help='evaluate only the first N held-out episodes (default: all)')
    parser.add_argument('--all-episodes', action='store_true',
                        help='evaluate every episode of --data, not only the held-out '
                             'performers: for recordings the models were not trained on '
                             '(your own, or a real data set)')
    parser.add_argument('--test-fraction', type=float, default=0.2,
                        help='held-out share of performers, as in training (default: '
                             '%(default)s)')
    parser.add_argument('--seed', type=int, default=0,
                        help='split seed, as in training (default: %(default)s)')
    parser.add_argument('--fit-placement', action='store_true',
                        help="print each robot's placement fitted on the training split "
                             "(for the profiles' placement.base_xyz) and exit")
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        dest='settings',
                        help='a controller setting for an ablation, e.g. velocity_timing=false '
                             'or expected_duration=1.2 (repeatable; names: '
                             f'{", ".join(ControllerSettings.__dataclass_fields__)})')
    parser.add_argument('--known-onset', action='store_true',
                        help="start each reach at the partner's onset instead of detecting "
                             'it: how late the robot would start with a perfect detector')
    parser.add_argument('--actuator', choices=ACTUATOR_MODES, default='ideal',
                        help='ideal: the fake robot follows each command at once (within '
                             "its velocity limits); profile: with the robot profile's command "
                             'delay and first-order lag, like the real arm (default: '
                             '%(default)s)')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.set_defaults(run=run)


def controller_settings(assignments):
    """ControllerSettings with `NAME=VALUE` assignments (bool, int or float by field)."""
    fields = ControllerSettings.__dataclass_fields__
    values = {}
    for assignment in assignments:
        name, sep, text = assignment.partition('=')
        name, text = name.strip(), text.strip()
        if not sep or name not in fields:
            raise ValueError(f'--set {assignment!r}: expected NAME=VALUE with NAME one of '
                             f'{", ".join(fields)}')
        kind = type(fields[name].default)
        if kind is bool:
            if text.lower() not in ('true', 'false'):
                raise ValueError(f'--set {assignment!r}: {name} is true or false')
            values[name] = text.lower() == 'true'
            continue
        try:
            values[name] = kind(text)
        except ValueError:
            what = 'an integer' if kind is int else 'a number'
            raise ValueError(f'--set {assignment!r}: {name} must be {what}') from None
    return ControllerSettings(**values)


def run(args):
    import numpy as np

    from handshake_ros.control.reaching_controller import robot_prior
    from handshake_ros.core.promp import ProMP
    from handshake_ros.dataset.episode_store import load_episodes
    from handshake_ros.dataset.frame_rate import episode_set_at_model_rate
    from handshake_ros.dataset.subject_split import split_by_performer
    from handshake_ros.evaluation.closed_loop import (evaluate_method, EVALUATION_METHODS,
                                                      responder_onset_delays, robot_placement,
                                                      run_episode, run_metrics, summarise)
    from handshake_ros.evaluation.demo import typical_result
    from handshake_ros.evaluation.evaluation_plots import plot_interaction, plot_spatial
    from handshake_ros.learning.hand_predictor import load_predictor
    from handshake_ros.learning.held_out_checks import held_out_checks
    from handshake_ros.robots.robot_profile import load_profile
    methods = [m.strip() for m in args.methods.split(',') if m.strip()]
    unknown = sorted(set(methods) - set(EVALUATION_METHODS))
    if unknown or not methods:
        raise ValueError(f'--methods: unknown {unknown}; known: '
                         f'{", ".join(EVALUATION_METHODS)}')
    if args.episodes < 0:
        raise ValueError(f'--episodes must be >= 0, got {args.episodes}')
    models = Path(args.models) if args.models else default_model_dir()
    promp = ProMP.load(models / PROMP_FILE)
    predictor = load_predictor(models / PREDICTOR_FILE)
    data = episode_set_at_model_rate(load_episodes(args.data), args.data)
    train_idx, test_idx = split_by_performer(data.performers, args.test_fraction, args.seed)
    robots = [load_profile(name) for name in chosen_profiles(args.robot)]
    if args.fit_placement:
        training = [data.episodes[i] for i in train_idx]
        for profile in robots:
            placement = robot_placement(profile, profile.kinematics(), promp, training)
            print(f'{profile.name}: placement base_xyz {np.round(placement, 2).tolist()} '
                  f'(profile: {profile.placement.tolist()})')
        return
    if not args.out:
        raise ValueError('--out DIR is required')
    chosen = range(len(data.episodes)) if args.all_episodes else test_idx
    episodes = [data.episodes[i] for i in chosen]
    if args.episodes:
        episodes = episodes[:args.episodes]
    if not episodes:
        raise ValueError(f'{args.data}: no episodes to evaluate' if args.all_episodes else
                         f'{args.data}: no held-out episodes to evaluate (test fraction '
                         f'{args.test_fraction}; --all-episodes takes every episode)')
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    settings = controller_settings(args.settings)
    logging.getLogger('handshake_ros.sim.fake_robot').setLevel(logging.ERROR)
    # Without a robot: the LSTM against its baselines, the ProMP band (the horizon of
    # the constant-velocity baseline is the controller's expected reach duration).
    checks = held_out_checks(predictor, promp, episodes,
                             round(settings.expected_duration / settings.frame_period))
    result = {'data': str(args.data), 'models': str(models), 'episodes': len(episodes),
              'selection': 'all episodes' if args.all_episodes else
              f'held-out performers (test fraction {args.test_fraction}, seed {args.seed})',
              'hand_predictor_error_m': checks['hand_predictor_error_m'],
              'promp_band_share': checks['promp_band_share'],
              'settings': {k: getattr(settings, k) for k in settings.__dataclass_fields__},
              'known_onset': args.known_onset,
              'actuator': args.actuator,
              # The people the robot stands in for: when they started after the partner,
              # by the dataset's onset rule (the robot's start is its hand moving 1 cm).
              'human_responder_onset_delay_s': summarise(
                  responder_onset_delays(episodes, data.fps)),
              'robots': {}}
    total = len(robots) * len(methods) * len(episodes)
    with progress_bar(total=total, desc='evaluate', unit='run', quiet=args.quiet) as bar:
        for profile in robots:
            kinematics = profile.kinematics()
            placement = profile.placement
            entry = {'placement_m': [round(float(v), 4) for v in placement]}
            actuator = chosen_actuator(args.actuator, profile)
            entry['actuator'] = actuator.describe() if actuator is not None else 'ideal'
            robot_settings = settings
            if actuator is not None and not any(a.strip().startswith('actuator_lead_s')
                                                for a in args.settings):
                # The controller knows the lag of the arm it drives (the profile's).
                robot_settings = replace(settings, actuator_lead_s=actuator.lead_s)
            entry['actuator_lead_s'] = robot_settings.actuator_lead_s
            for method in methods:
                runs = []
                for episode in episodes:
                    runs.append(run_episode(episode, method, profile, kinematics, promp,
                                            predictor, placement, robot_settings,
                                            known_onset=args.known_onset,
                                            actuator=actuator))
                    bar.update()
                entry[method] = evaluate_method(runs, settings.frame_period)
                if method == methods[0]:
                    # Whether a partner's final hand is in reach is the robot's, not the
                    # method's: the share of partners it can meet.
                    entry['reachable_share'] = round(float(np.mean([r.reachable
                                                                    for r in runs])), 4)
                    # A typical reachable partner (the demo's rule), not the first.
                    shown = typical_result([
                        {'reachable': r.reachable, 'run': r,
                         **run_metrics(r, settings.frame_period)} for r in runs])['run']
                    entry['shown_episode'] = {'source': shown.source, 'method': method,
                                              'reachable': bool(shown.reachable)}
                    plot_interaction(out / f'interaction_{profile.name}.png', shown,
                                     robot_prior(promp, profile),
                                     settings.expected_duration, profile.name)
                    plot_spatial(out / f'spatial_{profile.name}.png', runs, profile.name)
            result['robots'][profile.name] = entry
    (out / 'evaluation.json').write_text(json.dumps(result, indent=1) + '\n')
    print(f'{"robot":<10} {"method":<14} {"reach":>5} {"share":>6} {"final err m":>12} '
          f'{"arrival s":>10} {"onset s":>8} {"violations":>10}')
    for name, entry in result['robots'].items():
        reach_share = f'{entry["reachable_share"]:.0%}'
        for method in methods:
            m = entry[method]
            if not m['episodes']:
                print(f'{name:<10} {method:<14} {0:>5} {reach_share:>6} '
                      '(no reachable partner hand)')
                continue
            print(f'{name:<10} {method:<14} {m["episodes"]:>5} {reach_share:>6} '
                  f'{m["final_error_m"]["mean"]:>12.4f} {m["arrival_delay_s"]["mean"]:>10.3f} '
                  f'{m["onset_delay_s"]["mean"]:>8.3f} {m["limit_violations"]:>10d}')
    e, share = checks['hand_predictor_error_m'], checks['promp_band_share']['share']
    print(f'hand predictor, final-hand error (m) after 25/50/75/100 % observed: '
          f'{"/".join(str(v) for v in e["predictor"].values())} (last observed '
          f'{"/".join(str(v) for v in e["last_observed"].values())}, constant velocity '
          f'{"/".join(str(v) for v in e["constant_velocity"].values())})')
    print('responders inside the ProMP 2-sigma band: '
          + ', '.join(f'{k} {v:.0%}' for k, v in share.items()))
    print(f'wrote {out / "evaluation.json"} and plots')
