"""The one summary rule: sample sd (ddof=1), 0.0 for one value, None for none; Table II prints no sd of one."""

import numpy as np
import pytest

from deixis.analysis.tables import _pm
from deixis.stats import mean_sd, robust_stats


def test_mean_sd_of_none_one_and_two_values():
    assert mean_sd([]) == {"mean": None, "sd": None, "n": 0}
    assert mean_sd([2.5]) == {"mean": 2.5, "sd": 0.0, "n": 1}
    assert mean_sd([True, False]) == {"mean": 0.5, "sd": pytest.approx(np.sqrt(0.5)), "n": 2}


def test_robust_stats_adds_median_and_p90_in_a_fixed_order():
    s = robust_stats([1.0, 2.0, 3.0, 10.0])
    assert list(s) == ["mean", "sd", "median", "p90", "n"]
    assert (s["mean"], s["median"], s["n"]) == (4.0, 2.5, 4) and s["p90"] == pytest.approx(7.9)
    assert robust_stats([]) == {"mean": None, "sd": None, "median": None, "p90": None, "n": 0}


def test_a_table_prints_no_sd_of_a_single_value():
    assert _pm(mean_sd([1.234]), 2) == "1.23 ± —"
    assert _pm(mean_sd([1.0, 3.0]), 2) == "2.00 ± 1.41"
    assert _pm(mean_sd([]), 2) == "—"
