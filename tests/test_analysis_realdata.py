"""Real trial structures (issue "real recordings in"): one take per trial, rest -> point -> hold to the take's
end, one arm, an HMD, logged as Unity-style CSV; plus CSV import errors and marker roles."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, filtfilt

from deixis.analysis.report import analyze_dataset, write_report
from deixis.analysis.roles import parse_roles, resolve_roles
from deixis.dataset.folder import Dataset
from deixis.dataset.importer import import_folder
from deixis.errors import DeixisError, FormatError
from deixis.motion.clip import Movement
from deixis.motion.csv_markers import lab_to_actor, read_marker_csv
from deixis.synth.vr_trials import make_trials, ours_to_unity, write_trials

UNITY = {"up": "y", "handedness": "left"}


@pytest.fixture(scope="module")
def vr(tmp_path_factory):
    root = tmp_path_factory.mktemp("vr")
    trials = make_trials(40, seed=3)
    write_trials(trials, root / "src")
    ds = import_folder(root / "src", root / "ds", progress=False, csv_options=UNITY)
    return trials, ds, analyze_dataset(ds, progress=False)


@pytest.mark.slow
def test_trials_ending_on_the_hold_yield_their_movement(vr):
    trials, ds, an = vr
    found = [t for t in an.takes if len(t.movements) == 1]
    assert len(found) / len(trials) >= 0.95
    assert all(m.end_censored and not m.start_censored for t in found for m in t.movements)
    assert all(m.movement.hold_end == m.movement.end for t in found for m in t.metrics)
    # One note for the missing arm, none per take.
    assert sum("no left hand marker" in n for n in an.notes) == 1
    assert not any("not analysed" in n for n in an.notes)


def independent_rise(times: np.ndarray, hand: np.ndarray, rate: float = 90.0,
                     fraction: float = 0.05) -> tuple[float, float, float]:
    """(5 % window rise s, feet rise s, peak speed mm/s) from a raw hand marker path, sharing no code with the
    segmenter: resampled to ``rate``, 10 Hz 2nd-order Butterworth (filtfilt), speed = norm of the
    central-difference derivative, peak = its maximum.

    The window runs from the last frame under ``fraction`` of the peak before the peak to the first frame under
    it after the last frame above it: these takes end on the hold, so the last fall under the threshold is the
    arrival at the apex, a corrective sub-movement after stopping short included (as the segmenter counts it).
    The feet run on outward from the window's ends while the speed keeps falling: where the hand leaves rest
    and where it stops at the apex, which is what the segmenter's start and rise_end mean."""
    t = np.arange(0.0, times[-1], 1.0 / rate)
    p = np.stack([np.interp(t, times, hand[:, i]) for i in range(3)], axis=1)
    b, a = butter(2, 10.0 / (0.5 * rate))
    v = np.linalg.norm(np.gradient(filtfilt(b, a, p, axis=0), 1.0 / rate, axis=0), axis=1)
    k = int(np.argmax(v))
    above = v >= fraction * v[k]
    onset = k - int(np.argmin(above[k::-1]))
    offset = min(int(np.flatnonzero(above)[-1]) + 1, len(v) - 1)
    start, apex = onset, offset
    while start > 0 and v[start - 1] < v[start]:
        start -= 1
    while apex < len(v) - 1 and v[apex + 1] < v[apex]:
        apex += 1
    return (offset - onset) / rate, (apex - start) / rate, 1e3 * float(v[k])


def test_rise_time_and_peak_speed_agree_with_an_independent_computation(vr):
    trials, ds, an = vr
    rise, window, peak = [], [], []
    for tr, take in zip(trials, an.takes):
        assert take.name == tr.name
        if not take.metrics:
            continue
        m = take.metrics[0]
        window_rise, feet_rise, peak_speed = independent_rise(tr.times, tr.markers["RightHand"])
        peak.append(m.peak_speed_mm_s / peak_speed - 1)
        rise.append(m.rise_time_s / feet_rise - 1)
        window.append(m.rise_time_s / window_rise - 1)
        # Against the generator's truth, every trial (corrections included).
        assert abs(m.rise_time_s - (tr.apex - tr.start)) < 0.1
    # The goal: within 10 %, peak speed on every trial, rise time on 95 % of them (a noisy foot can land a
    # frame or a sway bump off). Measured (seed 3, 40 trials): peak speed within 0.13 % and rise time within
    # 8.2 % on every trial; over seeds 0-9 (400 trials) rise time within 10 % on 98.5 %, the worst seed 97.5 %.
    assert np.max(np.abs(peak)) < 0.10
    assert np.sum(np.abs(rise) < 0.10) >= 0.95 * len(trials)  # a trial without a movement counts against it
    # Unbiased too (measured median -0.9 %): one boundary left at the 5 % crossing would shift it by about -6 %.
    assert abs(np.median(rise)) < 0.03
    # The 5 % window itself is shorter by definition (docs/design.md, 6.3): a minimum-jerk stroke spends its first
    # and last 5.9 % under 5 % of its peak speed. Measured: ours a median +10.1 % longer (seed 3), +9.9 % (0-9).
    assert 0.05 < np.median(window) < 0.15


def test_precision_under_both_rules_and_the_roles_in_the_report(vr, tmp_path):
    trials, ds, an = vr
    metrics = an.metrics("single")
    assert all(set(m.apex) == {"forearm", "eye_fingertip"} for m in metrics)
    assert np.median([m.apex["eye_fingertip"].angle_deg for m in metrics]) < 2.0
    # Targets went through the same axis conversion as the markers: right-side targets stay on the right.
    for tr, take in zip(trials, an.takes):
        assert np.allclose(take.targets[0].position, tr.target, atol=1e-3)
    data = write_report(an, tmp_path, figures=False)
    assert data["movements"]["both"]["duration_s"]["n"] == 0
    assert data["movements"]["both"]["rise_time_s"]["n"] == len(metrics)
    assert data["censored"]["end"] == len(metrics)
    report = (tmp_path / "report.md").read_text()
    assert "right hand = RightHand" in report and "head/eye = HMD" in report
    assert "complete movements (n=0)" in report or "(n=0)" in report
    assert "end_censored" in (tmp_path / "movements.csv").read_text().splitlines()[0]


def test_censored_fields_survive_the_index_and_old_indexes_still_read(vr, tmp_path):
    trials, ds, an = vr
    take = an.takes[0]
    ds.set_movements(take.name, take.movements)
    ds.save()
    again = Dataset.open(ds.root).take_entry(take.name).movements
    assert again[0].end_censored and not again[0].start_censored
    d = Movement("right", 0, 1, 2, 3).to_dict()
    assert "end_censored" not in d  # complete movements are written as before
    assert Movement.from_dict(d).complete


def test_unity_frame_maps_to_ours():
    p = np.array([0.3, -0.2, 1.5])
    assert np.allclose(lab_to_actor("y", "left") @ ours_to_unity(p), p)
    assert np.allclose(lab_to_actor(), np.eye(3))
    for up in ("x", "y", "z", "-y"):
        assert np.isclose(np.linalg.det(lab_to_actor(up)), 1.0)


def _csv(path, text):
    path.write_text(text)
    return path


def test_csv_forms_units_and_resampling(tmp_path):
    # NAME.X, millimetres (detected), irregular times: resampled to the median rate.
    text = "Time,Frame,RFIN.X,RFIN.Y,RFIN.Z\n" + "".join(
        f"{t:.4f},{i},{1000 + i},{200},{1500}\n" for i, t in enumerate([0, 0.01, 0.021, 0.03, 0.04, 0.05]))
    take = read_marker_csv(_csv(tmp_path / "a.csv", text))
    assert take.labels == ["RFIN"] and take.rate == pytest.approx(100.0)
    assert take.positions[0, 0] == pytest.approx([1.0, 0.2, 1.5])
    assert take.meta["csv_units"].startswith("mm")
    # NAME X with spaces, metres, given rate.
    text = "t,HMD X,HMD Y,HMD Z\n0,0.1,0.2,1.6\n0.5,0.1,0.2,1.6\n1.0,0.1,0.2,1.7\n"
    take = read_marker_csv(_csv(tmp_path / "b.csv", text), rate=10)
    assert take.n_frames == 11 and take.positions[-1, 0, 2] == pytest.approx(1.7)
    # An empty cell is an occluded sample.
    text = "time,h_x,h_y,h_z\n0,1,2,1\n0.1,,,\n0.2,1,2,1\n"
    assert np.isnan(read_marker_csv(_csv(tmp_path / "c.csv", text)).positions[1, 0]).all()


@pytest.mark.parametrize("text, message", [
    ("frame,h_x,h_y,h_z\n0,1,2,3\n1,1,2,3\n", "no time column"),
    ("time,h_x,h_y,h_z\n0,1,2,3\n0.1,1,abc,3\n", "line 3: h_y 'abc' is not a number"),
    ("time,h_x,h_y,h_z\n0,1,2,3\n0.1,1,2\n", "line 3: 3 values"),
    ("time,h_x,h_y,h_z\n0,1,2,3\n0.2,1,2,3\n0.1,1,2,3\n", "line 4: time 0.1 goes backwards"),
    ("time,h_x,h_y\n0,1,2\n0.1,1,2\n", "no Z column"),
])
def test_bad_csvs_get_one_line_errors_and_nothing_is_written(tmp_path, text, message):
    src = tmp_path / "src"
    src.mkdir()
    _csv(src / "trial.csv", text)
    _csv(src / "targets.csv", "take,target_id,x,y,z\ntrial,a,1,0,1\n")
    with pytest.raises(FormatError, match=message) as err:
        import_folder(src, tmp_path / "out", progress=False)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()


def test_transcripts_and_marker_csvs_are_told_apart(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    _csv(src / "trial.csv", "time,RHAND_x,RHAND_y,RHAND_z\n" + "".join(f"{i / 100},0,0,1\n" for i in range(50)))
    _csv(src / "words.csv", "take,word,start,end\ntrial,that,0.1,0.3\n")
    _csv(src / "targets.csv", "take,target_id,x,y,z\ntrial,a,1,0,1\n")
    ds = import_folder(src, tmp_path / "out", progress=False)
    entry = ds.take_entry("trial")
    assert entry.kind == "markers" and [s.word for s in entry.speech] == ["that"]


def test_marker_roles_from_flags_yaml_and_defaults(tmp_path):
    labels = ["Headset", "RWRIST", "IndexTip", "RELB", "C7"]
    roles = resolve_roles(labels)
    assert roles.arms == {"right": {"hand": ["RWRIST"], "finger": ["IndexTip"], "elbow": ["RELB"]}}
    assert roles.head == ["Headset"] and roles.missing == ["left"]
    spec = parse_roles("finger=RFIN,hand=RHAND,elbow=RELB,head=HMD")
    assert spec == {"right": {"finger": ["RFIN"], "hand": ["RHAND"], "elbow": ["RELB"]}, "head": ["HMD"]}
    assert parse_roles("left.hand=LWRA+LWRB,eye=HMD") == {"left": {"hand": ["LWRA", "LWRB"]}, "head": ["HMD"]}
    yml = tmp_path / "roles.yaml"
    yml.write_text("finger: RFIN\nhand: [RWRA, RWRB]\nhead: HMD\nleft:\n  hand: LHAND\n")
    assert parse_roles(str(yml)) == {"right": {"finger": ["RFIN"], "hand": ["RWRA", "RWRB"]}, "head": ["HMD"],
                                     "left": {"hand": ["LHAND"]}}
    with pytest.raises(DeixisError, match="unknown role 'knee'"):
        parse_roles("knee=RKNE")
    with pytest.raises(DeixisError, match="right finger markers RFIN are not in the take"):
        resolve_roles(labels, parse_roles("finger=RFIN"))


@pytest.mark.slow
def test_cli_analyze_with_markers_flag(vr, tmp_path, capsys):
    from deixis.cli import main

    trials, ds, an = vr
    rc = main(["analyze", str(ds.root), "--out", str(tmp_path / "a"), "--no-figures",
               "--markers", "finger=RightIndexTip,hand=RightHand,elbow=RightElbow,head=HMD"])
    assert rc == 0
    assert "right finger = RightIndexTip" in (tmp_path / "a" / "report.md").read_text()
    assert main(["analyze", str(ds.root), "--out", str(tmp_path / "b"), "--no-figures", "--markers", "knee=X"]) != 0
    assert "deixis: error:" in capsys.readouterr().err
