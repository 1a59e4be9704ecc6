"""VR-style pointing trials as a lab would log them: one take per trial, arm-only markers (the right arm's
shoulder, elbow, wrist and index tip, both shoulders and the HMD), written as Unity-style CSV (y up,
left-handed, metres, irregular frame times) with a ``targets.csv`` in the same frame. Each trial starts at
rest and ends while the finger still holds the point (no retraction): what most pointing experiments record.

Kinematics (our frame: x forward, y left, z up): the actor stands at the origin facing +x. At the apex the
fingertip lies on the eye (HMD) -> target ray at 0.6-0.68 m from the shoulder (a slightly bent elbow, how
people aim); the wrist is 9 cm back along the shoulder -> finger line and the elbow below the middle of the
shoulder -> wrist line. Each marker follows a minimum-jerk path from rest (with a small upward bow); some
trials stop 8 % short and finish with a slow corrective sub-movement. The hold sways by 2 mm; markers get
0.5 mm of white noise; frame times jitter around 90 Hz (Unity's ``Time.time``).

``make_trials`` returns the trials with their true (noise-free, irregularly sampled) wrist paths for checks;
``write_trials`` writes the CSV folder.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deixis.motion.profiles import minimum_jerk

#: Marker names as a Unity logger would write them (the analysis recognises these names by default).
MARKERS = ("HMD", "RightShoulder", "LeftShoulder", "RightElbow", "RightHand", "RightIndexTip")
RATE = 90.0


@dataclass
class Trial:
    name: str
    times: np.ndarray  # (T,) s, irregular
    markers: dict[str, np.ndarray]  # name -> (T, 3) m, our frame, with noise
    wrist: np.ndarray  # (T, 3) noise-free wrist path, our frame
    target: np.ndarray  # (3,) our frame
    start: float  # true movement start (s)
    apex: float  # true apex (s)
    corrective: bool = False  # the rise ends with a corrective sub-movement


def ours_to_unity(p: np.ndarray) -> np.ndarray:
    """Our (x forward, y left, z up) -> Unity (x right, y up, z forward, left-handed)."""
    p = np.asarray(p, float)
    return np.stack([-p[..., 1], p[..., 2], p[..., 0]], axis=-1)


def make_trials(n: int = 12, seed: int = 0, rate: float = RATE, jitter: float = 0.15) -> list[Trial]:
    """``n`` trials toward targets spread over the front and the right side, 1.5-3.5 m away."""
    rng = np.random.default_rng(seed)
    trials = []
    for k in range(n):
        rest_t = rng.uniform(0.4, 1.2)
        rise = rng.uniform(0.5, 1.1)
        hold = rng.uniform(1.0, 2.5)
        total = rest_t + rise + hold
        dt = np.clip(rng.normal(1.0, jitter, size=int(total * rate * 1.5) + 10), 0.4, 2.0) / rate
        times = np.concatenate([[0.0], np.cumsum(dt)])
        times = times[times <= total]
        az = np.radians(rng.uniform(-80, 30))  # right side to a little left
        dist = rng.uniform(1.5, 3.5)
        target = np.array([dist * np.cos(az), dist * np.sin(az), rng.uniform(0.3, 2.2)])
        shoulder_r = np.array([0.0, -0.18, 1.42])
        shoulder_l = np.array([0.0, 0.18, 1.42])
        eye = np.array([0.08, 0.0, 1.62])
        reach = rng.uniform(0.60, 0.68)
        u = (target - eye) / np.linalg.norm(target - eye)
        w = eye - shoulder_r  # |w + s u| = reach
        b, c = float(w @ u), float(w @ w) - reach**2
        s = -b + np.sqrt(max(b * b - c, 0.0))
        finger_apex = eye + s * u
        along = (finger_apex - shoulder_r) / np.linalg.norm(finger_apex - shoulder_r)
        wrist_apex = finger_apex - 0.09 * along
        elbow_apex = 0.5 * (shoulder_r + wrist_apex) + np.array([0.0, -0.02, -0.07])
        rest = {"RightElbow": shoulder_r + [0.0, -0.03, -0.29], "RightHand": shoulder_r + [0.02, -0.04, -0.55],
                "RightIndexTip": shoulder_r + [0.04, -0.04, -0.64]}
        apex = {"RightElbow": elbow_apex, "RightHand": wrist_apex, "RightIndexTip": finger_apex}
        corrective = rng.uniform() < 0.25
        t = times - rest_t
        if corrective:
            main = 0.75 * rise
            prog = np.where(t < main, 0.92 * minimum_jerk(t / main),
                            0.92 + 0.08 * minimum_jerk((t - main) / (rise - main)))
        else:
            prog = minimum_jerk(t / rise)
        bow = 0.06 * np.sin(np.pi * np.clip(prog, 0, 1))
        sway = 0.002 * np.sin(2 * np.pi * 0.5 * times + rng.uniform(0, 6.28))[:, None] * np.array([1.0, 0.6, 0.3])
        sway = sway * (t > rise)[:, None]
        markers: dict[str, np.ndarray] = {}
        clean = {}
        for name in ("RightElbow", "RightHand", "RightIndexTip"):
            path = rest[name] + prog[:, None] * (apex[name] - rest[name])
            path = path + bow[:, None] * np.array([0.0, 0.0, 1.0]) * (name != "RightElbow")
            clean[name] = path + sway
        head_sway = 0.003 * np.sin(2 * np.pi * 0.3 * times)[:, None] * np.array([1.0, 1.0, 0.2])
        clean["HMD"] = eye + head_sway
        clean["RightShoulder"] = shoulder_r + 0.5 * head_sway
        clean["LeftShoulder"] = shoulder_l + 0.5 * head_sway
        for name in MARKERS:
            markers[name] = clean[name] + rng.normal(0, 0.0005, size=clean[name].shape)
        trials.append(Trial(f"trial{k + 1:03d}", times, markers, clean["RightHand"], target, rest_t, rest_t + rise,
                            bool(corrective)))
    return trials


def write_trials(trials: list[Trial], out: str | Path) -> Path:
    """Write one Unity-style CSV per trial (time, NAME_x/_y/_z per marker, the HMD's rotation, which the
    import ignores) and ``targets.csv`` (Unity frame, metres) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for tr in trials:
        header = ["time", "frame"] + [f"{m}_{a}" for m in MARKERS for a in "xyz"] + ["HMD_qx", "HMD_qy", "HMD_qz",
                                                                                       "HMD_qw"]
        with open(out / f"{tr.name}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            for i, t in enumerate(tr.times):
                row = [f"{t:.5f}", i]
                for m in MARKERS:
                    row += [f"{v:.5f}" for v in ours_to_unity(tr.markers[m][i])]
                w.writerow(row + ["0", "0", "0", "1"])
    with open(out / "targets.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["take", "target_id", "x", "y", "z", "onset"])
        for tr in trials:
            w.writerow([tr.name, f"{tr.name}_t", *[f"{v:.4f}" for v in ours_to_unity(tr.target)], "0"])
    return out
