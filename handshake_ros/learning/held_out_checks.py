"""How well the learnt models describe people they were not trained on.

Two checks that need no robot, run by `handshake train` on its test split (and on any
`--check-data` sets) and by `handshake evaluate` on the episodes it evaluates:

* the LSTM's final-hand error after 25/50/75/100 % of each partner's sequence,
  beside the last-observed and constant-velocity baselines it has to beat;
* the share of the responders' joint angles that lie inside the ProMP's ±2σ band:
  each reach (from the responder's own onset) on the phase grid of its own duration,
  against the marginal mean and standard deviation of the ProMP at that phase. A
  ProMP that is to be conditioned on a person has to contain people like them.
"""
import statistics

import numpy as np

from handshake_ros.learning.arm_demos import arm_demos
from handshake_ros.learning.hand_baselines import constant_velocity, last_observed
from handshake_ros.learning.hand_predictor import INPUT_SIZE
from handshake_ros.learning.partner_sequences import observed_step, partner_sequences

#: Half-width of the band, in standard deviations.
BAND_SIGMAS = 2.0
OBSERVED_FRACTIONS = {'25': 0.25, '50': 0.5, '75': 0.75, '100': 1.0}


def expected_length(sequences):
    """The median sequence length (frames): the constant-velocity baseline's horizon."""
    return statistics.median(len(s.joints) for s in sequences)


def predict_sequences(model, sequences):
    """Per-frame predictions (T_i, 3) of the model's batch forward pass (numpy) for each
    sequence, all in one zero-padded batch: padding only follows a sequence's frames,
    so it never changes their predictions."""
    longest = max(len(s.joints) for s in sequences)
    batch = np.zeros((len(sequences), longest, INPUT_SIZE))
    for i, s in enumerate(sequences):
        batch[i, :len(s.joints)] = s.joints.reshape(len(s.joints), -1)
    out = model.predict(batch)
    return [out[i, :len(s.joints)] for i, s in enumerate(sequences)]


def final_hand_errors(predictions, sequences):
    """Mean distance (m) to the final hand after observing 25/50/75/100 % of each sequence."""
    errors = {}
    for key, fraction in OBSERVED_FRACTIONS.items():
        distances = [np.linalg.norm(p[observed_step(len(s.joints), fraction)] - s.label)
                     for p, s in zip(predictions, sequences)]
        errors[key] = round(float(np.mean(distances)), 4)
    return errors


def predictor_errors(model, sequences, expected_frames):
    """Mean final-hand errors (m) of the model and both baselines on `sequences`."""
    return {
        'predictor': final_hand_errors(predict_sequences(model, sequences), sequences),
        'last_observed': final_hand_errors([last_observed(s.hand) for s in sequences],
                                           sequences),
        'constant_velocity': final_hand_errors(
            [constant_velocity(s.hand, expected_frames) for s in sequences], sequences),
        'sequences': len(sequences),
        'expected_length_frames': expected_frames,
    }


def band_share(promp, demos, sigmas=BAND_SIGMAS):
    """Per angle, the share (0-1) of demo samples within mean +- sigmas * std."""
    inside = np.zeros(promp.dof)
    count = 0
    for demo in demos:
        demo = np.asarray(demo, dtype=float)
        mean, cov = promp.marginal(np.linspace(0.0, 1.0, len(demo)))
        std = np.sqrt(np.maximum(np.diagonal(cov, axis1=1, axis2=2), 0.0))
        inside += (np.abs(demo - mean) <= sigmas * std).sum(axis=0)
        count += len(demo)
    if count == 0:
        raise ValueError('no demonstrations to compare with the ProMP band')
    return {str(name): round(float(v), 4) for name, v in zip(promp.dof_names, inside / count)}


def held_out_checks(model, promp, episodes, expected_frames):
    """Both checks on `episodes`, as one JSON-ready dict."""
    sequences = partner_sequences(episodes)
    demos = arm_demos(episodes, 'responder')
    return {
        'episodes': len(episodes),
        'hand_predictor_error_m': predictor_errors(model, sequences, expected_frames),
        'promp_band_share': {'sigmas': BAND_SIGMAS, 'demos': len(demos),
                             'share': band_share(promp, demos)},
    }
