"""The checks of learnt models on unseen people: the ProMP band share and the LSTM's
errors beside its baselines."""
import numpy as np
import pytest

from handshake_ros.core.promp import ProMP
from handshake_ros.core.rbf_basis import BASIS_PRESETS
from handshake_ros.learning.held_out_checks import band_share, predictor_errors
from handshake_ros.learning.partner_sequences import PartnerSequence


def _demos(rng, count, shift=0.0, length=(25, 40)):
    demos = []
    for _ in range(count):
        n = int(rng.integers(*length))
        z = np.linspace(0, 1, n)[:, None]
        start = rng.normal([0.0, -0.1, 1.0, 0.2], 0.03)
        end = rng.normal([1.2, -0.2, 1.3, 0.9], 0.05) + shift
        demos.append(start + (end - start) * z ** 2 * (3 - 2 * z))
    return demos


def test_band_share_is_high_for_people_like_the_demos_and_low_for_others():
    rng = np.random.default_rng(0)
    promp = ProMP.fit(_demos(rng, 80), BASIS_PRESETS['k5'],
                      dof_names=('a', 'b', 'c', 'd'))
    alike = band_share(promp, _demos(rng, 40))
    assert set(alike) == {'a', 'b', 'c', 'd'}
    assert all(0.85 <= v <= 1.0 for v in alike.values())
    # People whose reaches end 0.3 rad higher on every joint (6 sigmas of the ends):
    # at the end of the reach they are outside, at its start still inside.
    higher = band_share(promp, _demos(rng, 40, shift=0.3))
    assert all(0.2 < v < alike[k] - 0.3 for k, v in higher.items())
    with pytest.raises(ValueError, match='no demonstrations'):
        band_share(promp, [])


def test_predictor_errors_report_the_model_beside_both_baselines(monkeypatch):
    rng = np.random.default_rng(1)
    sequences = []
    for i in range(6):
        n = 20
        joints = rng.normal(0, 0.05, (n, 15, 3))
        z = np.linspace(0, 1, n)[:, None]
        joints[:, 11] = [0.1, -0.2, -0.4] + z * [0.3, 0.0, 0.2]
        sequences.append(PartnerSequence(joints=joints, label=joints[-1, 11].copy(),
                                         performer=i, source=str(i), person=0))
    # An oracle (the label at every frame) has no error at any fraction.
    monkeypatch.setattr('handshake_ros.learning.held_out_checks.predict_sequences',
                        lambda model, seqs: [np.tile(s.label, (len(s.joints), 1))
                                             for s in seqs])
    errors = predictor_errors(None, sequences, expected_frames=20)
    assert errors['predictor'] == {'25': 0.0, '50': 0.0, '75': 0.0, '100': 0.0}
    # The hand moves 0.36 m linearly: at 25 % observed it still has ~0.27 m to go.
    assert errors['last_observed']['25'] == pytest.approx(0.36 * 15 / 19, abs=0.01)
    assert errors['last_observed']['100'] == 0.0
    # Constant velocity on a linear reach with the right horizon is exact.
    assert errors['constant_velocity']['50'] == pytest.approx(0.0, abs=1e-9)
    assert errors['sequences'] == 6
