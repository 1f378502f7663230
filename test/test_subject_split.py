import numpy as np
import pytest

from handshake_ros.dataset.subject_split import split_by_performer


def test_no_performer_in_both_halves_and_all_episodes_used():
    performers = np.random.default_rng(0).integers(1, 21, size=200)
    train, test = split_by_performer(performers, 0.2, seed=3)
    assert set(performers[train]).isdisjoint(performers[test])
    assert sorted(np.concatenate([train, test])) == list(range(200))
    assert len(set(performers[test])) == 4 and len(set(performers[train])) == 16


def test_split_is_seeded():
    performers = np.repeat(np.arange(1, 11), 3)
    a = split_by_performer(performers, seed=1)
    assert all(np.array_equal(x, y) for x, y in zip(a, split_by_performer(performers, seed=1)))
    others = [split_by_performer(performers, seed=s)[1] for s in range(2, 8)]
    assert any(not np.array_equal(a[1], o) for o in others)


def test_tiny_and_bad_inputs():
    train, test = split_by_performer([5, 5, 7], 0.2)
    assert sorted(np.concatenate([train, test])) == [0, 1, 2]
    assert set(np.asarray([5, 5, 7])[test]) in ({5}, {7})
    with pytest.raises(ValueError, match='at least 2 performers'):
        split_by_performer([1, 1, 1])
    with pytest.raises(ValueError, match='split fraction'):
        split_by_performer([1, 2], 1.0)
