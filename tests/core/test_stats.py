"""core.stats equals numpy's median and percentile to the bit, and leaves numpy.ma unloaded."""

import subprocess
import sys

import numpy as np
import pytest

from creature_puppet.core.stats import median, percentile


@pytest.mark.parametrize("n", [1, 2, 3, 10, 64, 209, 1000])
def test_median_and_percentile_equal_numpys(n):
    rng = np.random.default_rng(n)
    for x in (rng.normal(size=n) * 50.0, np.round(rng.uniform(-1, 1, size=n), 1), rng.normal(size=(n, 3))):
        assert median(x) == float(np.median(x))
        for q in (0.0, 2.0, 5.0, 37.5, 50.0, 95.0, 98.0, 100.0, float(rng.uniform(0, 100))):
            assert percentile(x, q) == float(np.percentile(x, q)), q


def test_known_answers_nan_and_bad_input():
    assert median([3.0, 1.0, 2.0]) == 2.0 and median([4.0, 1.0, 2.0, 3.0]) == 2.5
    assert percentile(np.arange(11.0), 5) == 0.5 and percentile([7.0], 5) == 7.0
    assert np.isnan(median([1.0, np.nan])) and np.isnan(percentile([np.nan, 1.0], 5))
    with pytest.raises(ValueError, match="empty"):
        median([])
    with pytest.raises(ValueError, match="percentile"):
        percentile([1.0], 101)


def test_no_numpy_ma():
    code = ("import sys; from creature_puppet.core.stats import median, percentile; "
            "median([1.0, 2.0]); percentile([1.0, 2.0], 5); print('numpy.ma' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
