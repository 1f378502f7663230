"""The ProMP benchmark beside movement_primitives: its report's structure, both sides' agreement
(with the peer installed, as in CI) and a clean skip without it. No timing is asserted."""
import json

import numpy as np
import pytest

from handshake_ros.benchmarks import promp_peer
from handshake_ros.core.rbf_basis import RbfBasis

CASES = {'fit_200x40', 'mean_trajectory_100', 'condition', 'condition_full_cov',
         'condition_two_via_points'}


@pytest.fixture(scope='module')
def report():
    pytest.importorskip('movement_primitives')
    return promp_peer.benchmark_promp_peer(repeats=7, fit_repeats=1)


def test_both_sides_are_timed_on_every_case(report):
    assert report['peer'].startswith('movement_primitives ')
    assert set(report['operations']) == CASES
    assert report['conditioning_speedup_p50'] == report['operations']['condition']['speedup_p50']
    for name, case in report['operations'].items():
        for side in ('ours', 'theirs'):
            timing = case[side]
            assert 0.0 < timing['p50_us'] <= timing['p99_us']
            assert timing['repeats'] == (1 if name == 'fit_200x40' else 7)
        assert case['speedup_p50'] > 0.0 and case['speedup_p99'] > 0.0
    assert report['settings']['basis_width'] == promp_peer.PEER_WIDTH


def test_both_sides_give_the_same_results(report):
    agreement = report['agreement']
    assert agreement['agree'] is True
    for name in ('condition_mean_max_abs', 'condition_cov_max_abs', 'mean_trajectory_max_abs'):
        assert 0.0 <= agreement[name] <= promp_peer.AGREEMENT_TOLERANCE
    # Different estimators of the same demos' mean: close, not equal.
    assert agreement['fit_mean_trajectory_max_abs'] < 1e-2


def test_the_task_uses_the_peers_own_basis():
    peer_class = pytest.importorskip('movement_primitives.promp').ProMP
    peer = peer_class(promp_peer.DOF, promp_peer.BASIS_COUNT)
    ours = RbfBasis(promp_peer.BASIS_COUNT, promp_peer.PEER_WIDTH)
    for phase in np.linspace(0.0, 1.0, 13):
        np.testing.assert_allclose(ours(phase)[0], peer._rbfs_1d_point(phase), atol=1e-15)


def test_without_the_peer_it_skips_with_a_reason(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(promp_peer, '_peer_class', lambda: None)
    skipped = promp_peer.benchmark_promp_peer(repeats=2, fit_repeats=1)
    assert set(skipped) == {'skipped'}
    assert 'movement_primitives is not installed' in skipped['skipped']
    assert promp_peer.PEER_REQUIREMENT in skipped['skipped']
    out = tmp_path / 'peer.json'
    assert promp_peer.main(['--repeats', '2', '--json', str(out)]) == 0
    assert json.loads(out.read_text()) == skipped
    captured = capsys.readouterr()
    assert captured.out == '' and 'skipped: movement_primitives' in captured.err


def test_the_command_prints_and_writes_the_report(report, monkeypatch, capsys, tmp_path):
    asked = []
    monkeypatch.setattr(promp_peer, 'benchmark_promp_peer',
                        lambda *args: asked.append(args) or report)
    out = tmp_path / 'peer.json'
    assert promp_peer.main(['--repeats', '3', '--fit-repeats', '1', '--json', str(out)]) == 0
    assert asked == [(3, 1)]
    table = capsys.readouterr().out
    assert all(name in table for name in CASES) and 'agree' in table
    assert json.loads(out.read_text()) == json.loads(json.dumps(report))


def test_time_pair_alternates_blocks_on_the_same_inputs():
    calls = []
    result = promp_peer.time_pair(lambda i: calls.append(('ours', i)),
                                  lambda i: calls.append(('peer', i)), 5, warmup=0, block=2)
    assert calls == [('ours', 0), ('ours', 1), ('peer', 0), ('peer', 1), ('ours', 2),
                     ('ours', 3), ('peer', 2), ('peer', 3), ('ours', 4), ('peer', 4)]
    assert result['ours']['repeats'] == result['theirs']['repeats'] == 5
