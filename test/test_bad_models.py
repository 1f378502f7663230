"""Model files that load but would compute NaN, or would make us allocate gigabytes, are
refused at load with one line naming the file (issue 14 items 3 and 4)."""
import json

import numpy as np
import pytest
import torch

from handshake_ros.learning.hand_predictor import (load_predictor, MAX_HIDDEN, MAX_LAYERS,
                                                   save_predictor)
from handshake_ros.learning.predictor_network import HandPredictor


@pytest.fixture(params=['npz', 'pt'])
def saved(tmp_path, request):
    """A valid hand predictor in tmp_path: p.json and its weights, p.npz, or a torch
    checkpoint p.pt as earlier versions wrote."""
    torch.manual_seed(0)
    model = HandPredictor()
    rng = np.random.default_rng(0)
    model.set_normalisation(rng.normal(0.2, 0.5, (200, 45)), rng.normal(0.4, 0.1, (200, 3)))
    save_predictor(model.to_model(), tmp_path / 'p.npz')
    if request.param == 'pt':
        (tmp_path / 'p.npz').unlink()
        torch.save(model.state_dict(), tmp_path / 'p.pt')
    return tmp_path / f'p.{request.param}'


def rewrite(saved, changes):
    """The weights of `saved` with some arrays filled with a value, written back."""
    if saved.suffix == '.pt':
        state = torch.load(saved, weights_only=True)
        for name, value in changes.items():
            state[name].fill_(value)
        torch.save(state, saved)
        return
    arrays = dict(np.load(saved))
    for name, value in changes.items():
        arrays[name] = np.full_like(arrays[name], value)
    np.savez(saved, **arrays)


def one_line_error(path, match):
    with pytest.raises(ValueError, match=match) as info:
        load_predictor(path)
    text = str(info.value)
    assert '\n' not in text
    return text


@pytest.mark.parametrize('changes, message', [
    ({'lstm.weight_ih_l0': np.nan}, 'lstm.weight_ih_l0 is not finite'),
    ({'head.bias': np.inf}, 'head.bias is not finite'),
    ({'input_mean': -np.inf}, 'input_mean is not finite'),
    ({'input_std': 0.0}, r'input_std must be > 0, its smallest value is 0.0'),
    ({'input_std': -1.0}, 'input_std must be > 0'),
    ({'output_std': 0.0}, 'output_std must be > 0'),
    ({'output_std': np.nan}, 'output_std is not finite'),
    # Every number finite, but the output overflows float32 (the online step's).
    ({'output_std': 1e38, 'head.bias': 10.0},
     'computes non-finite predictions on a zero input'),
])
def test_a_model_that_would_compute_nan_is_refused_at_load(saved, changes, message):
    rewrite(saved, changes)
    assert one_line_error(saved, message).startswith(f'hand predictor {saved}: ')


@pytest.mark.parametrize('field, value, bound', [
    ('hidden', 0, MAX_HIDDEN), ('hidden', -1, MAX_HIDDEN), ('hidden', 1e9, MAX_HIDDEN),
    ('hidden', 10 ** 9, MAX_HIDDEN), ('hidden', MAX_HIDDEN + 1, MAX_HIDDEN),
    ('hidden', 'x', MAX_HIDDEN), ('hidden', True, MAX_HIDDEN), ('hidden', None, MAX_HIDDEN),
    ('layers', 0, MAX_LAYERS), ('layers', 10 ** 6, MAX_LAYERS), ('layers', '2', MAX_LAYERS),
    ('layers', True, MAX_LAYERS),
])
def test_a_bad_or_huge_size_in_the_config_is_refused_before_building(
        saved, field, value, bound):
    # 10**9 hidden units used to try to allocate 16 GB; True loaded a 1-unit LSTM and
    # failed with torch's many-line size mismatch. Refused before the weights are read.
    meta_path = saved.with_suffix('.json')
    meta = json.loads(meta_path.read_text())
    meta['config'][field] = value
    meta_path.write_text(json.dumps(meta))
    text = one_line_error(saved, rf'{field} must be an integer in \[1, {bound}\], got')
    assert text.startswith(f'{meta_path}: ')


@pytest.mark.parametrize('field, value, message', [
    ('dropout', True, r'dropout must be a number in \[0, 1\), got True'),
    ('dropout', 'x', 'dropout must be a number'),
    ('input_size', 45.5, 'input_size must be 45'),
    ('features', ['right_arm'], 'features must be one of'),
    ('residual', 1, 'residual must be true or false, got 1'),
    ('hand_motion', 'yes', 'hand_motion must be true or false'),
])
def test_other_bad_config_values_are_named(saved, field, value, message):
    meta_path = saved.with_suffix('.json')
    meta = json.loads(meta_path.read_text())
    meta['config'][field] = value
    meta_path.write_text(json.dumps(meta))
    assert one_line_error(saved, message).startswith(f'{meta_path}: ')


@pytest.mark.parametrize('field, value, shape', [
    ('hidden', 32, r'lstm.weight_ih_l0 has shape \(256, 9\), the config needs \(128, 9\)'),
    ('layers', 1, r"unexpected \['lstm.bias_hh_l1'"),
    ('layers', 3, r"missing \['lstm.bias_hh_l2'"),
    ('hand_motion', True, r'input_mean has shape \(9,\), the config needs \(12,\)'),
])
def test_weights_of_another_size_are_one_line_naming_the_file(saved, field, value, shape):
    meta_path = saved.with_suffix('.json')
    meta = json.loads(meta_path.read_text())
    meta['config'][field] = value
    meta_path.write_text(json.dumps(meta))
    assert one_line_error(saved, f'weights do not fit the config: .*{shape}').startswith(
        f'hand predictor {saved}: ')


def test_a_good_model_still_loads(saved):
    assert load_predictor(saved).config.hidden == 64
