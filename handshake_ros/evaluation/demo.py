"""`handshake demo`: the whole system on a fresh machine, with the paper's figures.

Deterministic synthetic handshakes between people never seen in training (their own
synth seed) are replayed through the full node graph in the in-process runtime with the
shipped models and the pybullet fake robot. The report holds the final error, arrival
delay, limit violations and the per-frame pipeline latency; the figures are those of
the paper: prediction snapshots, the interaction (joints against the ProMP band, hand
against target) and spatial robustness (final positions over a grid of partner hand
locations, per robot), plus an animation of the fake robot meeting the hand. With
`actuator='profile'` the fake robots answer late and lagging, with their profiles'
actuator models, instead of ideally.
"""
from dataclasses import replace
import json
from pathlib import Path
import time

import numpy as np

from handshake_ros.control.reaching_controller import ControllerSettings, robot_prior
from handshake_ros.core.promp import ProMP
from handshake_ros.dataset.build import build_dataset, skeleton_files
from handshake_ros.dataset.extraction import ExtractionSettings
from handshake_ros.evaluation.closed_loop import (EpisodeGeometry, EpisodeRun, run_episode,
                                                  summarise)
from handshake_ros.evaluation.demo_figures import (PARTNER_ARM, plot_prediction_snapshots,
                                                   render_meeting_gif)
from handshake_ros.evaluation.evaluation_plots import plot_interaction, plot_spatial
from handshake_ros.learning.hand_predictor import load_predictor
from handshake_ros.robots.actuator_model import chosen_actuator
from handshake_ros.robots.robot_profile import available_profiles, load_profile
from handshake_ros.runtimes.parameters_file import default_parameters_file
from handshake_ros.runtimes.simulation_graph import (HOLD_FRAMES, latency_summary_ms,
                                                     recording_frames, replay_recording,
                                                     REPLAY_TICK_S)
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE, PROMP_FILE
from handshake_ros.sim.fake_robot import arm_spec
from handshake_ros.synth.corpus import SynthSettings, write_corpus

#: Synth seed of the demo's people: training used other seeds, so they are new people.
DEMO_SEED = 4242
#: Offsets (m) of the partner, sideways and up, in the responder's frame for the grid.
GRID_OFFSETS = (-0.1, 0.0, 0.1)
#: What every demo run writes into its folder, besides its per-robot figures.
DEMO_FILES = ('report.json', 'summary.md', 'prediction_snapshots.png', 'meeting.gif')
#: How summary.md names the fake robot's actuator mode.
ACTUATOR_TEXT = {'ideal': 'ideal actuators: each setpoint at once, within the velocity limits',
                 'profile': "the profile's actuator model: command delay and first-order lag"}


def demo_outputs(robot, spatial_robots):
    """The files a demo run for `robot` writes into its folder (recordings/ aside)."""
    return [*DEMO_FILES, f'interaction_{robot}.png',
            *(f'spatial_{name}.png' for name in spatial_robots)]


def earlier_outputs(out, names):
    """The files an earlier demo wrote into `out`, as its report.json tells (so a run for
    another robot can remove the figures that would be stale); ValueError, before any
    work, when `out` holds a file of `names` that no demo report accounts for: someone
    else's, which the demo must not overwrite."""
    out = Path(out)
    earlier = set()
    report = out / 'report.json'
    if report.is_file():
        try:
            known = json.loads(report.read_text())
        except (ValueError, OSError):
            known = None             # not a demo's report: it is someone else's file
        if isinstance(known, dict) and {'robot', 'per_episode'} <= set(known):
            earlier = set(demo_outputs(known['robot'],
                                       known.get('spatial_final_error_m', {})))
    foreign = [name for name in names if (out / name).exists() and name not in earlier]
    if foreign:
        raise ValueError(f'{out}: holds {", ".join(foreign)}, not written by handshake demo '
                         f'(no demo report.json there lists it); choose another --out')
    return earlier


def demo_recordings(folder, count, seed=DEMO_SEED):
    """The demo's recordings: reused when `folder` already holds this set."""
    folder = Path(folder)
    manifest = folder / 'manifest.json'
    if manifest.is_file():
        known = json.loads(manifest.read_text())
        if known.get('seed') == seed and known.get('count') == count and known.get('clean'):
            return skeleton_files(folder)
    write_corpus(folder, SynthSettings(count=count, seed=seed, clean=True))
    return skeleton_files(folder)


def limit_violations(series, profile, period):
    """Commands outside the joint limits or beyond what the velocity limits allow from
    the command before them (the first from the measured arm), as `handshake evaluate`
    counts them: an arm that lags its commands is behind them by more than a step."""
    commands, joints = series['commands'], series['joints']
    valid = np.isfinite(commands).all(axis=1)
    commands, joints = commands[valid], joints[valid]
    outside = (commands < profile.lower - 1e-9) | (commands > profile.upper + 1e-9)
    previous = np.vstack([joints[:1], commands[:-1]])
    # (1 microradian of slack: stamps on the wire are whole nanoseconds.)
    fast = np.abs(commands - previous) > profile.max_velocity * period + 1e-6
    return int((outside | fast).any(axis=1).sum())


def interaction_run(result):
    """The EpisodeRun of one replay, from the partner's onset to the end of the hold."""
    series = result['series']
    frames = recording_frames(series['stamps'])
    keep = (frames >= result['onset_frame']) & \
        (frames <= result['contact_frame'] + HOLD_FRAMES)
    times = (frames[keep] - result['onset_frame']) * REPLAY_TICK_S
    return EpisodeRun(
        source=result['input'], method=result['method'], times=times,
        partner_hand=series['partner_hand'][keep], predicted=series['predicted'][keep],
        target=series['target'][keep], end_effector=series['robot_hand'][keep],
        joints=series['joints'][keep], commands=series['commands'][keep],
        arrival_frame=int(np.searchsorted(frames[keep], result['contact_frame'])),
        reachable=result['reachable'], violations=0, speed_corrections=0)


def typical_result(results):
    """The episode the figures show: typical, neither the best nor a corner case. Among
    the partners the arm can reach (all, if none is), the one with the most jerk left
    out (when three or more remain), the median by final error."""
    chosen = [r for r in results if r['reachable']] or list(results)
    if len(chosen) >= 3:
        jerkiest = max(chosen, key=lambda r: r['max_jerk'])
        chosen = [r for r in chosen if r is not jerkiest]
    return sorted(chosen, key=lambda r: r['final_error_m'])[(len(chosen) - 1) // 2]


def shifted_episode(episode, offset):
    """The episode with the partner moved by `offset` (responder frame, m)."""
    geometry = EpisodeGeometry(episode)
    joints = episode.joints.copy()
    joints[:, 0] += geometry.responder_frame.rotation @ np.asarray(offset, dtype=float)
    return replace(episode, joints=joints)


def spatial_runs(episode, profile, promp, predictor, offsets=GRID_OFFSETS, actuator='ideal'):
    """Closed-loop runs of one episode over a grid of partner positions."""
    kinematics = profile.kinematics()
    model = chosen_actuator(actuator, profile)
    runs = []
    for dy in offsets:
        for dz in offsets:
            runs.append(run_episode(shifted_episode(episode, (0.0, dy, dz)), 'promp_lstm',
                                    profile, kinematics, promp, predictor,
                                    profile.placement, actuator=model))
    return runs


def _reachable_block(results):
    """Final error over the partners whose final hand the robot's arm can reach."""
    reachable = [r for r in results if r['reachable']]
    block = {'episodes': len(reachable)}
    if reachable:
        block['final_error_m'] = summarise([r['final_error_m'] for r in reachable])
    return block


def summary_table(report):
    e, a = report['final_error_m'], report['arrival_delay_s']
    lat, reach = report['step_latency_ms'], report['reachable']
    reach_error = reach.get('final_error_m', {}).get('mean', float('nan'))
    return '\n'.join([
        '| robot | episodes | final error mean ± std (m) | median | p95 | reachable: n, '
        'mean (m) | abs arrival delay mean / p95 (s) | limit violations | '
        'step latency p50 / p99 (ms) |',
        '|---|---|---|---|---|---|---|---|---|',
        f'| {report["robot"]} | {report["episodes"]} | {e["mean"]:.4f} ± {e["std"]:.4f} | '
        f'{e["median"]:.4f} | {e["p95"]:.4f} | {reach["episodes"]}, {reach_error:.4f} | '
        f'{a["mean"]:.3f} / {a["p95"]:.3f} | {report["limit_violations"]} | '
        f'{lat["p50"]:.2f} / {lat["p99"]:.2f} |'])


def write_summary(out, report, figures):
    lines = [
        f'# handshake demo: {report["robot"]}', '',
        f'{report["episodes"]} synthetic handshakes with people never seen in training '
        f'(synth seed {report["seed"]}), each replayed through the whole node graph '
        '(skeleton_replay → skeleton_ingest → hand_predictor → promp_conditioner → '
        'fake_robot) in the in-process runtime, with the shipped models and the pybullet '
        f'fake robot ({ACTUATOR_TEXT[report.get("actuator", "ideal")]}). Final error: '
        "robot hand to partner hand when the partner's hand arrives. Step latency: wall "
        'time of ingest, prediction and conditioning per frame, CDR encoding included.', '',
        summary_table(report), '',
        'The paper reports 0.062 ± 0.025 m on the real Pepper over 10 interactions; this '
        'is simulation on synthetic partners (see the README for what differs).', '']
    for title, name in figures:
        lines += [f'## {title}', '', f'![{title}]({name})', '']
    (Path(out) / 'summary.md').write_text('\n'.join(lines))


def run_demo(out, robot='pepper', episodes=12, size=(640, 480), grid=GRID_OFFSETS,
             spatial_robots=None, progress=None, actuator='ideal'):
    """Everything `handshake demo` writes into `out`; returns the report dict.

    Files in `out` that an earlier demo wrote and this run does not (another robot's
    interaction figure) are removed at the end; no other file is touched.
    """
    started = time.perf_counter()
    out = Path(out)
    step = progress or (lambda _: None)
    profile = load_profile(robot)
    chosen_actuator(actuator, profile)     # refuse an unknown mode before any work
    spatial_robots = list(spatial_robots or available_profiles())
    names = demo_outputs(profile.name, spatial_robots)
    earlier = earlier_outputs(out, names)
    out.mkdir(parents=True, exist_ok=True)
    period = 1.0 / profile.control_rate
    files = demo_recordings(out / 'recordings', episodes)
    step('recordings')
    parameters = default_parameters_file()
    results = []
    for path in files:
        results.append(replay_recording(path, profile.name, parameters, keep_series=True,
                                        overrides={'fake_robot': {'actuator': actuator}}))
        step('replay')
    arrival = np.abs([r['arrival_delay_s'] for r in results])
    report = {
        'robot': profile.name, 'episodes': len(results), 'seed': DEMO_SEED,
        'actuator': actuator,
        'final_error_m': summarise([r['final_error_m'] for r in results]),
        'reachable': _reachable_block(results),
        'arrival_delay_s': {
            'mean': round(float(arrival.mean()), 4),
            'p95': round(float(np.percentile(arrival, 95)), 4),
            'signed_mean': round(float(np.mean([r['arrival_delay_s'] for r in results])), 4)},
        'onset_delay_s': summarise([r['onset_delay_s'] for r in results]),
        'limit_violations': sum(limit_violations(r['series'], profile, period)
                                for r in results),
        'step_latency_ms': latency_summary_ms(
            np.concatenate([r['step_latency_s'] for r in results])),
        'dropped_frames': sum(sum(sum(c.values()) for c in r['dropped'].values())
                              for r in results),
        'per_episode': [{k: v for k, v in r.items() if k not in ('series', 'step_latency_s')}
                        for r in results],
    }
    shown = typical_result(results)
    report['shown_episode'] = shown['input']
    run = interaction_run(shown)
    promp = ProMP.load(default_model_dir() / PROMP_FILE)
    figures = []
    series = shown['series']
    frames = recording_frames(series['stamps'])
    window = (frames >= shown['onset_frame']) & (frames <= shown['contact_frame'])
    plot_prediction_snapshots(out / 'prediction_snapshots.png', series['skeletons'][window],
                              series['predicted'][window], series['target'][window],
                              series['robot_hand'][window], title=f'{profile.name}: '
                              f'{Path(shown["input"]).name}', period=period)
    figures.append(('Prediction snapshots at 0/25/50/75/100 % of the reach',
                    'prediction_snapshots.png'))
    plot_interaction(out / f'interaction_{profile.name}.png', run,
                     robot_prior(promp, profile), ControllerSettings().expected_duration,
                     profile.name)
    figures.append(('Interaction: joints against the learnt ProMP, hand against target',
                    f'interaction_{profile.name}.png'))
    step('figures')
    clip = (frames >= shown['onset_frame'] - 5) & \
        (frames <= shown['contact_frame'] + HOLD_FRAMES // 2)
    render_meeting_gif(out / 'meeting.gif', arm_spec(profile), series['joints'][clip],
                       series['partner_hand'][clip], period, size=size,
                       base_frame=profile.base_frame,
                       partner_arms=series['skeletons'][clip][:, PARTNER_ARM])
    figures.append(("The fake robot meeting the partner's hand (pybullet, headless)",
                    'meeting.gif'))
    step('animation')
    predictor = load_predictor(default_model_dir() / PREDICTOR_FILE)
    data, _ = build_dataset(files[:1], ExtractionSettings())
    for name in spatial_robots:
        other = load_profile(name)
        runs = spatial_runs(data[0], other, promp, predictor, grid, actuator)
        plot_spatial(out / f'spatial_{name}.png', runs, name)
        errors = [float(np.linalg.norm(r.end_effector[r.arrival_frame]
                                       - r.partner_hand[r.arrival_frame])) for r in runs]
        report.setdefault('spatial_final_error_m', {})[name] = summarise(errors)
        figures.append((f'Spatial robustness: {name}', f'spatial_{name}.png'))
        step('spatial')
    report['wall_seconds'] = round(time.perf_counter() - started, 1)
    (out / 'report.json').write_text(json.dumps(report, indent=1) + '\n')
    write_summary(out, report, figures)
    for name in sorted(earlier - set(names)):
        (out / name).unlink(missing_ok=True)
    return report
