"""Comparing recipes over seeds: Welch's interval of the difference of means (evaluation.protocol.seed_difference)
and benchmarks/compare_recipes.py's verdict, which the bundling rule (docs/design.md D63) reads."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from deixis.errors import DeixisError
from deixis.evaluation.protocol import seed_difference

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("compare_recipes", ROOT / "benchmarks" / "compare_recipes.py")
compare_recipes = importlib.util.module_from_spec(spec)
spec.loader.exec_module(compare_recipes)


def test_the_difference_carries_welchs_interval():
    new, old = [0.52, 0.55, 0.60], [0.47, 0.48, 0.50, 0.49]
    d = seed_difference(new, old)
    welch = stats.ttest_ind(new, old, equal_var=False).confidence_interval(0.95)
    assert d["difference"] == pytest.approx(np.mean(new) - np.mean(old))
    assert d["ci95"] == pytest.approx([welch.low, welch.high])
    # by hand: the Welch-Satterthwaite degrees of freedom
    va, vb = np.var(new, ddof=1) / 3, np.var(old, ddof=1) / 4
    assert d["df"] == pytest.approx((va + vb) ** 2 / (va**2 / 2 + vb**2 / 3))
    assert d["n"] == [3, 4]
    # unequal spreads: a pooled interval would be narrower than Welch's
    pooled = stats.ttest_ind(new, old, equal_var=True).confidence_interval(0.95)
    assert d["ci95"][1] - d["ci95"][0] > pooled.high - pooled.low


def test_identical_seeds_give_an_exact_difference_and_one_seed_is_refused():
    assert seed_difference([0.0, 0.0], [0.0, 0.0, 0.0])["ci95"] == [0.0, 0.0]
    with pytest.raises(DeixisError, match="at least 2 seeds"):
        seed_difference([0.5], [0.4, 0.45])


def test_the_verdict_claims_a_gain_only_where_the_seeds_show_it():
    v = compare_recipes.verdict
    assert v([0.01, 0.05], +1) == "better" and v([-0.05, -0.01], +1) == "worse"
    assert v([-0.05, -0.01], -1) == "better" and v([0.01, 0.05], -1) == "worse"  # lower is better
    assert v([-0.01, 0.05], +1) == "not shown" and v([0.0, 0.0], -1) == "not shown"
    assert v([2.0, 3.0], 0) == "higher"


def test_the_script_reads_the_spread_record_and_writes_its_comparison(tmp_path, capsys, monkeypatch):
    def record(r_max, falls):
        return {"seeds": [{"r_max": r, "fall_rate": f} for r, f in zip(r_max, falls)]}
    spread = tmp_path / "spread.json"
    spread.write_text(json.dumps({"recipes": {"new": record([0.60, 0.62, 0.61], [0, 0, 0]),
                                              "old": record([0.50, 0.52, 0.49], [0, 0.1, 0]),
                                              "one": record([0.5], [0])}}))
    out = tmp_path / "cmp.json"
    monkeypatch.setattr("sys.argv", ["compare_recipes.py", "new", "old", "--spread", str(spread), "--out", str(out)])
    assert compare_recipes.main() == 0
    table = capsys.readouterr().out
    assert "| r_max |" in table and "better" in table
    result = json.loads(out.read_text())["new vs old"]
    assert result["r_max"]["verdict"] == "better" and result["fall_rate"]["verdict"] == "not shown"
    assert "jerk_r" not in result  # not measured on these records
    for names, message in ((["new", "absent"], "not in"), (["new", "one"], "at least 2 seeds")):
        monkeypatch.setattr("sys.argv", ["compare_recipes.py", *names, "--spread", str(spread), "--out", str(out)])
        assert compare_recipes.main() == 2
        assert message in capsys.readouterr().err
