"""The sphere distribution: generated elevations all around, skewed strokes, its selections, and that the paper
distribution it grew out of is untouched."""

import json

import numpy as np
import pytest

from deixis.pointing import ELEVATION_BANDS, elevation_band, elevation_deg
from deixis.motion.profiles import minimum_jerk
from deixis.synth.kinematics import skewed_peak, skewed_stroke, stroke_profile


@pytest.fixture(scope="module")
def sphere():
    from deixis.dataset import Dataset
    from deixis.default_data import shipped_dataset_path

    return Dataset.open(shipped_dataset_path("sphere"))


def _peak_time(fn, n=20001):
    tau = np.linspace(0.0, 1.0, n)
    speed = np.gradient(fn(tau), tau)
    return tau[speed.argmax()], speed.max()


@pytest.mark.parametrize("peak_at", [0.3, 0.39, 0.45, 0.6])
def test_a_skewed_stroke_peaks_where_asked_and_starts_and_ends_at_rest(peak_at):
    when, peak = _peak_time(lambda t: skewed_stroke(t, peak_at))
    assert when == pytest.approx(peak_at, abs=1e-3)
    assert peak == pytest.approx(skewed_peak(peak_at), rel=1e-3)
    tau = np.linspace(0, 1, 2001)
    s = skewed_stroke(tau, peak_at)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0) and np.all(np.diff(s) >= -1e-12)
    v = np.gradient(s, tau)
    assert abs(v[0]) < 1e-3 and abs(v[-1]) < 2e-2  # speed starts and ends at zero


def test_the_symmetric_stroke_is_minimum_jerk_to_the_bit_and_the_skewed_formula_agrees_near_it():
    tau = np.linspace(0, 1, 501)
    assert np.array_equal(stroke_profile(tau, 1.0, 0.5), minimum_jerk(tau))
    assert skewed_peak(0.5) == 1.875
    for bell in (1.0, 0.6):  # the general formula, just off 0.5, meets the published one (cruise included)
        assert np.abs(stroke_profile(tau, bell, 0.5 + 1e-9) - stroke_profile(tau, bell, 0.5)).max() < 1e-6


def test_a_cruise_keeps_the_skew_before_and_the_stroke_whole():
    tau = np.linspace(0, 1, 4001)
    s = stroke_profile(tau, 0.6, 0.35)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0) and np.all(np.diff(s) >= -1e-12)
    v = np.gradient(s, tau)
    # acceleration ends (the cruise begins) at 0.6 * 0.35 of the stroke, and the cruise speed is its peak
    assert v[np.searchsorted(tau, 0.21)] == pytest.approx(v.max(), rel=1e-2)


def test_elevation_bands_cover_the_sphere_without_overlap():
    bands = list(ELEVATION_BANDS.values())
    assert bands[0][0] <= -90 and bands[-1][1] > 90
    assert all(a[1] == b[0] for a, b in zip(bands, bands[1:]))
    eye = elevation_deg(np.zeros((1, 3)))  # the feet, seen from the eye
    assert eye[0] < -80 and elevation_band(np.array([0.3, 0.0, 0.0])) == "below_-40"
    assert elevation_band(np.array([1.0, 0.0, 4.0])) == "above_50"


def test_the_shipped_sphere_dataset_is_what_its_index_says(sphere):
    from deixis.synth.version import DISTRIBUTION_VERSIONS

    assert sphere.info["generator_version"] == DISTRIBUTION_VERSIONS["sphere"] == 6
    assert sphere.info["distribution"] == "sphere" and sphere.synthetic
    assert sphere.content_hash() == sphere.info["shipped"]["content_hash"]
    assert "sphere" in sphere.info["shipped"]["command"]
    assert "SYNTHETIC" in sphere.info["description"] and "generated" in sphere.info["description"]


def test_sphere_movements_reach_every_band_on_both_sides_and_the_paper_structure_stays(sphere):
    truth = json.loads((sphere.root / "ground_truth.json").read_text())["movements"]
    by_task = {}
    for m in truth:
        by_task.setdefault(m["task"], []).append(m)
    assert len(by_task["single"]) == 83 and len(by_task["selection"]) == 15 and len(by_task["point_and_place"]) == 24
    moved = by_task["sphere"]
    el = np.array([m["elevation_deg"] for m in moved])
    assert el.min() < -65 and el.max() > 65 and np.all(np.abs(el) <= 75.01)
    groups = {(m["band"], m["target"][0] >= 0) for m in moved}
    assert len(groups) == 2 * len(ELEVATION_BANDS)
    # every apex puts the fingertip on the eye-target line (the generator's tolerance)
    assert max(m["eye_ray_angle"] for m in moved) <= np.radians(2.95) + 1e-9
    # the floor near the feet is among the targets
    assert min(m["target"][2] for m in moved) < 0.05


def test_sphere_selections_are_three_per_band_and_side_and_disjoint(sphere):
    test, val = (set(sphere.selection(n).refs) for n in ("test_sphere", "val_sphere"))
    train = set(sphere.selection("train_sphere").refs)
    whole = sphere.selection("whole")
    assert len(test) == len(val) == 3 * 2 * len(ELEVATION_BANDS)
    assert not test & val and not (test | val) & train and not (test | val) & set(whole.refs)
    assert whole.phase == "full" and set(sphere.selection("train").refs) <= set(whole.refs)
    for name in ("test_sphere", "val_sphere"):
        counts = {}
        for ref in sphere.selection(name).refs:
            p = sphere.movement_target(ref).position
            key = (elevation_band(p), p[0] >= 0)
            counts[key] = counts.get(key, 0) + 1
        assert set(counts.values()) == {3} and len(counts) == 10, name
    # the paper's held-out splits are built from single movements alone, as in the paper distribution
    for name in ("test", "test360", "val360"):
        assert all(sphere.task(r.take) == "single" for r in sphere.selection(name).refs)


@pytest.mark.slow  # 7 s: segments both datasets
def test_sphere_strokes_are_skewed_and_the_paper_ones_are_not(sphere, synthetic_dataset):
    from deixis.body import wrist_positions

    def peak_fractions(ds, task):
        out = []
        for ref in ds.movements():
            if ds.task(ref.take) != task:
                continue
            mv, clip = ds.movement(ref), ds.load_take(ref.take)
            speed = np.linalg.norm(np.gradient(wrist_positions(clip.joints, mv.hand), 1 / clip.fps, axis=0), axis=-1)
            t = np.arange(len(speed)) / clip.fps
            rise = (t >= mv.start - 1e-9) & (t <= mv.rise_end + 1e-9)
            out.append((t[rise][speed[rise].argmax()] - mv.start) / (mv.rise_end - mv.start))
        return np.array(out)

    paper = peak_fractions(synthetic_dataset, "single")
    skewed = np.concatenate([peak_fractions(sphere, "single"), peak_fractions(sphere, "sphere")])
    assert 0.46 < paper.mean() < 0.54
    assert 0.35 < skewed.mean() < 0.43  # people: 0.39 +- 0.08 in 135 real VR trials (docs/design.md D31)


def test_low_targets_bend_the_chest_forward_and_high_ones_raise_the_arm():
    from deixis.body import humanoid
    from deixis.synth.pose import ApexSolver

    h = humanoid()
    rng = np.random.default_rng(0)
    bent, upright = ApexSolver(hip_bend=True), ApexSolver()
    floor = np.array([0.45, -0.1, 0.03])
    assert bent.solve(floor, "right", 0.6, 0.0, rng).joints[h.joint("chest_y")] > np.radians(10)
    assert upright.posture_guess(floor, "right", 0.6)[h.joint("chest_y")] == 0.0  # the paper distribution's model
    high = bent.solve(np.array([0.8, -0.4, 3.5]), "right", 0.6, 0.0, rng)
    pose = h.fk(*h.standing_root(), high.joints)
    assert pose.body_pos[h.body("right_wrist")][2] > pose.body_pos[h.body("right_shoulder")][2] + 0.15
    assert high.eye_ray_angle < np.radians(3)


def test_builtin_dataset_names_open_the_shipped_copies(tmp_path, monkeypatch):
    from deixis.default_data import open_dataset

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    ds = open_dataset("synthetic:sphere", progress=False)
    assert ds.info["distribution"] == "sphere" and (tmp_path / "deixis").is_dir()
    assert "distribution" not in open_dataset("synthetic:paper", progress=False).info


def test_an_unknown_distribution_is_one_clear_error(tmp_path):
    from deixis.errors import DeixisError
    from deixis.synth import generate_dataset

    with pytest.raises(DeixisError, match="unknown synthetic distribution 'moon'; choose one of paper, sphere"):
        generate_dataset(tmp_path / "x", distribution="moon")
    assert not (tmp_path / "x").exists()


PAPER_SPLITS = ("train", "test", "val", "test360", "val360", "dm4", "dm16", "dm32", "amp_fr", "anywhere")


def assert_paper_splits(ds, paper):
    """Every paper split of ``ds`` holds the paper dataset's movements: the same refs, target ids and positions."""
    for name in PAPER_SPLITS:
        ours, theirs = ds.selection(name).refs, paper.selection(name).refs
        assert ours == theirs, name
        assert [ds.movement(r).target_id for r in ours] == [paper.movement(r).target_id for r in theirs], name
        assert all(np.array_equal(ds.movement_target(a).position, paper.movement_target(b).position)
                   for a, b in zip(ours, theirs)), name


def test_the_paper_splits_hold_the_same_movements_in_both_distributions(sphere, synthetic_dataset):
    # what is held out of the paper dataset is held out of the sphere dataset (and the other way round)
    assert_paper_splits(sphere, synthetic_dataset)
