"""MotionClip: a time series of humanoid poses (root position, root quaternion, 28 joint angles) with
its annotations (targets, pointing movements and their phases, speech events, source, metadata)."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from deixis import transforms as tf
from deixis.body import HANDS, N_JOINTS, Pose, humanoid
from deixis.errors import DeixisError
from deixis.limits import check_frames


@dataclass
class Target:
    """A pointing target: an id, a position in metres (actor frame), and the time it was shown (s)."""

    id: str
    position: np.ndarray
    onset: float | None = None

    def __post_init__(self) -> None:
        self.position = np.asarray(self.position, dtype=float).reshape(3)

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "position": [float(v) for v in self.position], "onset": self.onset}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Target":
        return cls(str(d["id"]), np.asarray(d["position"], float), d.get("onset"))


@dataclass
class Movement:
    """One single-arm pointing movement: its hand, its target and its phase boundaries (s, clip time).

    start: the hand leaves rest; rise_end: the apex is reached; hold_end: the retraction begins;
    end: the hand is back at rest.

    ``start_censored``: the take begins mid-movement, so ``start`` is the take's first frame, not where the hand
    left rest. ``end_censored``: the take ends before the hand is back at rest (a trial that ends on the hold,
    as most pointing experiments do), so ``end`` (and ``hold_end`` when the hand still holds) is the take's last
    frame. Censored boundaries are bounds, not measurements; durations of censored movements are not reported.
    """

    hand: str
    start: float
    rise_end: float
    hold_end: float
    end: float
    target_id: str | None = None
    start_censored: bool = False
    end_censored: bool = False

    def __post_init__(self) -> None:
        if self.hand not in HANDS:
            raise DeixisError(f"movement hand must be one of {HANDS}, got {self.hand!r}")
        if not (self.start <= self.rise_end <= self.hold_end <= self.end):
            raise DeixisError(
                f"movement phases must satisfy start <= rise_end <= hold_end <= end, got "
                f"{self.start:.3f}, {self.rise_end:.3f}, {self.hold_end:.3f}, {self.end:.3f}"
            )

    @property
    def duration(self) -> float:
        return self.end - self.start

    @property
    def complete(self) -> bool:
        """Both ends observed: the hand leaves rest and comes back to it within the take."""
        return not (self.start_censored or self.end_censored)

    @property
    def rise_time(self) -> float:
        return self.rise_end - self.start

    def shifted(self, dt: float) -> "Movement":
        return replace(self, start=self.start + dt, rise_end=self.rise_end + dt, hold_end=self.hold_end + dt, end=self.end + dt)

    def to_dict(self) -> dict[str, Any]:
        return {
            "hand": self.hand,
            "start": self.start,
            "rise_end": self.rise_end,
            "hold_end": self.hold_end,
            "end": self.end,
            "target_id": self.target_id,
            # Written only when set, so that indexes of complete movements stay as they were.
            **({"start_censored": True} if self.start_censored else {}),
            **({"end_censored": True} if self.end_censored else {}),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Movement":
        return cls(d["hand"], float(d["start"]), float(d["rise_end"]), float(d["hold_end"]), float(d["end"]),
                   d.get("target_id"), bool(d.get("start_censored", False)), bool(d.get("end_censored", False)))


@dataclass
class SpeechEvent:
    word: str
    start: float
    end: float

    def to_dict(self) -> dict[str, Any]:
        return {"word": self.word, "start": self.start, "end": self.end}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "SpeechEvent":
        return cls(str(d["word"]), float(d["start"]), float(d["end"]))


@dataclass
class MotionClip:
    """Poses sampled at ``fps``: root_pos (T, 3), root_quat (T, 4, w first), joints (T, 28) in radians."""

    fps: float
    root_pos: np.ndarray
    root_quat: np.ndarray
    joints: np.ndarray
    targets: list[Target] = field(default_factory=list)
    movements: list[Movement] = field(default_factory=list)
    speech: list[SpeechEvent] = field(default_factory=list)
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.root_pos = np.asarray(self.root_pos, dtype=float)
        self.root_quat = tf.normalize(np.asarray(self.root_quat, dtype=float))
        self.joints = np.asarray(self.joints, dtype=float)
        n = len(self.root_pos)
        if not (self.fps > 0):
            raise DeixisError(f"clip fps must be positive, got {self.fps}")
        if self.root_pos.shape != (n, 3) or self.root_quat.shape != (n, 4) or self.joints.shape != (n, N_JOINTS):
            raise DeixisError(
                f"clip arrays disagree: root_pos {self.root_pos.shape}, root_quat {self.root_quat.shape}, "
                f"joints {self.joints.shape} (expected (T, 3), (T, 4), (T, {N_JOINTS}))"
            )
        if n == 0:
            raise DeixisError("clip has no frames")
        for name in ("root_pos", "root_quat", "joints"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise DeixisError(f"clip {name} contains NaN or infinite values")

    # ----- basic properties ---------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return len(self.root_pos)

    @property
    def dt(self) -> float:
        return 1.0 / self.fps

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) / self.fps

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.n_frames) / self.fps

    @property
    def hand(self) -> str | None:
        """The pointing hand when every movement uses the same one."""
        hands = {m.hand for m in self.movements}
        return hands.pop() if len(hands) == 1 else None

    def target(self, target_id: str | None) -> Target | None:
        return next((t for t in self.targets if t.id == target_id), None)

    def qpos(self) -> np.ndarray:
        return np.concatenate([self.root_pos, self.root_quat, self.joints], axis=-1)

    # ----- sampling -----------------------------------------------------------------------------
    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose at time(s) t, clamped to the clip: linear for positions and angles, slerp for the root."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        x = t * self.fps
        i0 = np.minimum(np.floor(x).astype(int), self.n_frames - 1)
        i1 = np.minimum(i0 + 1, self.n_frames - 1)
        a = (x - i0)[..., None]
        root_pos = (1 - a) * self.root_pos[i0] + a * self.root_pos[i1]
        joints = (1 - a) * self.joints[i0] + a * self.joints[i1]
        root_quat = tf.slerp(self.root_quat[i0], self.root_quat[i1], a[..., 0])
        return root_pos, root_quat, joints

    def resample(self, fps: float) -> "MotionClip":
        n = check_frames(self.duration, fps, f"resampling {self.source or 'the clip'}")
        root_pos, root_quat, joints = self.sample(np.arange(n) / fps)
        return replace(self, fps=float(fps), root_pos=root_pos, root_quat=root_quat, joints=joints,
                       targets=copy.deepcopy(self.targets), movements=list(self.movements),
                       speech=list(self.speech), meta=copy.deepcopy(self.meta))

    def slice(self, start: float, end: float) -> "MotionClip":
        """Frames in [start, end] (s), with times re-based to 0; annotations outside are dropped."""
        if not (0.0 <= start < end):
            raise DeixisError(f"slice needs 0 <= start < end, got {start}, {end}")
        i0 = int(round(start * self.fps))
        i1 = min(int(round(end * self.fps)), self.n_frames - 1)
        if i1 <= i0:
            raise DeixisError(f"slice [{start}, {end}] s is outside the clip (duration {self.duration:.3f} s)")
        t0 = i0 / self.fps
        t1 = i1 / self.fps
        movements = [m.shifted(-t0) for m in self.movements if m.start >= t0 - 1e-9 and m.end <= t1 + 1e-9]
        speech = [SpeechEvent(s.word, s.start - t0, s.end - t0) for s in self.speech if s.start >= t0 - 1e-9 and s.end <= t1 + 1e-9]
        targets = [Target(t.id, t.position.copy(), None if t.onset is None else t.onset - t0) for t in self.targets]
        return replace(self, root_pos=self.root_pos[i0 : i1 + 1].copy(), root_quat=self.root_quat[i0 : i1 + 1].copy(),
                       joints=self.joints[i0 : i1 + 1].copy(), targets=targets, movements=movements, speech=speech,
                       meta={**copy.deepcopy(self.meta), "sliced_from": [t0, t1]})

    def mirrored(self) -> "MotionClip":
        """Left-right mirror image through the character's xz-plane; targets and hands mirror too."""
        h = humanoid()
        root_pos, root_quat = h.mirror_root(self.root_pos, self.root_quat)
        other = {"right": "left", "left": "right"}
        targets = [Target(t.id, h.mirror_point(t.position), t.onset) for t in self.targets]
        movements = [replace(m, hand=other[m.hand]) for m in self.movements]
        return replace(self, root_pos=root_pos, root_quat=root_quat, joints=h.mirror_joints(self.joints),
                       targets=targets, movements=movements, speech=list(self.speech),
                       meta={**copy.deepcopy(self.meta), "mirrored": not self.meta.get("mirrored", False)})

    # ----- derived quantities -------------------------------------------------------------------
    def velocities(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Finite-difference velocities: root linear (T, 3), root angular in world frame (T, 3), joints (T, 28)."""
        if self.n_frames < 2:
            return np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, N_JOINTS))
        root_lin = np.gradient(self.root_pos, self.dt, axis=0)
        joint_vel = np.gradient(self.joints, self.dt, axis=0)
        root_ang = tf.quat_angular_velocity(self.root_quat, self.dt)
        return root_lin, root_ang, joint_vel

    def fk(self) -> Pose:
        """World positions and rotations of every body and site, per frame."""
        return humanoid().fk(self.root_pos, self.root_quat, self.joints)

    def with_meta(self, **items: Any) -> "MotionClip":
        return replace(self, meta={**self.meta, **items})


def clip_target(clip: MotionClip) -> np.ndarray | None:
    """The target of the clip's first movement (or its first target), world frame; None if it has none."""
    if clip.movements and clip.movements[0].target_id is not None:
        target = clip.target(clip.movements[0].target_id)
        if target is not None:
            return target.position.copy()
    return clip.targets[0].position.copy() if clip.targets else None
