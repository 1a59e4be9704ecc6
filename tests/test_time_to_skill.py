"""benchmarks/time_to_skill.py: the skill criterion (first reached, then held) and the comparison of result files."""

import importlib.util
import json
from pathlib import Path

import matplotlib.image
import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("time_to_skill", ROOT / "benchmarks" / "time_to_skill.py")
time_to_skill = importlib.util.module_from_spec(spec)
spec.loader.exec_module(time_to_skill)


def evaluations(values, samples_per_check=80_000, minutes_per_check=0.5):
    return [{"iteration": 20 * (i + 1), "samples": samples_per_check * (i + 1),
             "minutes": minutes_per_check * (i + 1), "r_max": v, "fall_rate": 0.0} for i, v in enumerate(values)]


def test_skill_is_the_first_check_at_the_threshold_that_the_next_checks_hold():
    ev = evaluations([0.50, 0.56, 0.53, 0.55, 0.56, 0.57, 0.55])
    assert time_to_skill.first_skilled(ev, 0.548, stay=3)["iteration"] == 80  # 0.56 at 40 fell back at 60
    assert time_to_skill.first_skilled(ev, 0.548, stay=0)["iteration"] == 40
    assert time_to_skill.first_skilled(ev[:6], 0.548, stay=3) is None  # not yet held for 3 more checks


def result_file(path: Path, name: str, values, minutes_per_check, threshold=0.548) -> Path:
    ev = evaluations(values, minutes_per_check=minutes_per_check)
    seed = {"seed": 0, "skilled": time_to_skill.first_skilled(ev, threshold, 1), "evaluations": ev,
            "trained_minutes": ev[-1]["minutes"], "samples": ev[-1]["samples"]}
    summary = time_to_skill.summary_row(name, [seed], threshold)
    path.write_text(json.dumps({"summary": summary, "per_seed": [seed],
                                "settings": {"threshold": threshold, "eval_every": 20, "stay": 1,
                                             "max_minutes": 10.0}}))
    return path


def test_compare_reports_each_experiments_speed_and_draws_both(tmp_path, capsys):
    slow = result_file(tmp_path / "slow.json", "slow", [0.4, 0.5, 0.55, 0.56], minutes_per_check=1.0)
    fast = result_file(tmp_path / "fast.json", "fast", [0.4, 0.5, 0.55, 0.56], minutes_per_check=0.5)
    figure = tmp_path / "out" / "compare.png"
    assert time_to_skill.main(["--compare", str(slow), str(fast), "--out", str(figure)]) == 0
    rows = {line.split("|")[1].strip(): line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")}
    assert rows["slow"].split("|")[-4].strip() == "1,333" and rows["fast"].split("|")[-4].strip() == "2,667"
    assert "3.0 (3.0-3.0)" in rows["slow"] and "1.5 (1.5-1.5)" in rows["fast"]  # minutes to skill
    assert rows["slow"].split("|")[-3].strip() == "3.0 (3.0-3.0), 1/1"  # first touched the threshold
    assert rows["fast"].split("|")[-2].strip() == "0.537 (0.537-0.537)"  # mean of the last 3 checks
    image = matplotlib.image.imread(figure)
    assert image.shape[1] > image.shape[0] and image[..., :3].std() > 0.05  # two panels with curves on them


def test_compare_refuses_files_measured_against_different_thresholds(tmp_path):
    a = result_file(tmp_path / "a.json", "a", [0.5], 1.0, threshold=0.548)
    b = result_file(tmp_path / "b.json", "b", [0.5], 1.0, threshold=0.6)
    with pytest.raises(SystemExit, match="different thresholds"):
        time_to_skill.main(["--compare", str(a), str(b), "--out", str(tmp_path / "c.png")])
    with pytest.raises(SystemExit, match="FIGURE.png"):
        time_to_skill.main(["--compare", str(a), "--out", str(tmp_path / "c.json")])


def test_the_median_over_seeds_counts_a_seed_that_never_got_there_as_the_slowest():
    held = {"minutes": 9.0, "samples": 1_000_000}
    seeds = [{"skilled": held}, {"skilled": {"minutes": 9.6, "samples": 1_300_000}}, {"skilled": None}]
    row = time_to_skill.summary_row("x", seeds, 0.548)
    assert row["reached"] == 2 and row["median_minutes"] == 9.6 and row["median_samples"] == 1_300_000
    assert row["minutes_range"] == [9.0, 9.6]
    assert time_to_skill.summary_row("x", seeds[1:], 0.548)["median_minutes"] is None  # half: not known
