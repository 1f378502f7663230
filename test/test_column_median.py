import numpy as np
import pytest

from handshake_ros.core.column_median import column_median


def test_the_same_numbers_as_numpy_median():
    rng = np.random.default_rng(3)
    for count in (1, 2, 3, 4, 9, 10, 35, 300):
        for shape in ((count, 3), (count, 5, 3)):
            values = rng.normal(size=shape)
            values[rng.random(shape) < 0.1] = 0.25     # ties
            assert np.array_equal(column_median(values), np.median(values, axis=0))


def test_nan_and_inf_columns_as_numpy():
    values = np.abs(np.random.default_rng(4).normal(size=(10, 3)))
    values[3, 1] = np.nan
    values[5, 2] = np.inf
    np.testing.assert_array_equal(column_median(values), np.median(values, axis=0))
    assert np.isnan(column_median(values)[1]) and np.isfinite(column_median(values)[2])


def test_no_values_is_an_error():
    with pytest.raises(ValueError, match='no values'):
        column_median(np.zeros((0, 3)))
