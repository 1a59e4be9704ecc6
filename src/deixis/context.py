"""Scenes with distractors: the target among other objects, for judging how well a pointing gesture singles
it out (docs/design.md, "Observers and scenes").

``make_scene`` puts K distractors at a controlled angular separation from the target as seen from the
pointer's eye, around the eye -> target axis (evenly spread with a random phase, or at random angles), at
distances from the eye jittered by +-``distance_jitter`` (relative) around the target's; ``cluttered_scene``
fills a box around the target with uniformly random objects (a count or a density per m^3). Everything is
deterministic per seed (``numpy.random.default_rng(seed)``). In a scene the objects are shuffled (so that no
observer wins a tie by the target's position in the list); ``target_index`` says where the target went.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deixis.observer import DEFAULT_VIEWPOINT, viewpoint
from deixis.pointing import rest_eye  # noqa: F401  (re-exported: scenes measure from it)

SEPARATIONS_DEG = (5.0, 10.0, 20.0, 40.0)
DEFAULT_DISTRACTORS = 4
#: Distractor distance from the eye: the target's times 1 +- this (uniform).
DISTANCE_JITTER = 0.10
ARRANGEMENTS = ("even", "random")


@dataclass(frozen=True)
class Scene:
    """The target and its distractors. ``objects`` (K + 1, 3) holds all of them, the target at
    ``target_index``; ``eye`` is the point separations are measured from; ``observer`` the observer's eye
    position for ``view``."""

    objects: np.ndarray
    target_index: int
    eye: np.ndarray
    separation_deg: float | None
    view: str
    observer: np.ndarray
    seed: int

    @property
    def target(self) -> np.ndarray:
        return self.objects[self.target_index]

    @property
    def distractors(self) -> np.ndarray:
        return np.delete(self.objects, self.target_index, axis=0)

    def separations_deg(self) -> np.ndarray:
        """Angle at the eye between the target and each distractor (degrees)."""
        return np.degrees(angles_at(self.eye, self.target, self.distractors))


def angles_at(origin: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angles (rad) at ``origin`` between origin -> a (3,) and origin -> each of b (K, 3)."""
    u = (a - origin) / np.linalg.norm(a - origin)
    v = (b - origin) / np.linalg.norm(b - origin, axis=-1, keepdims=True)
    # atan2 of |u x v| and u . v: accurate at small angles, where arccos of a dot product is not
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), v @ u)


def observer_position(view: str, hand: str = "right") -> np.ndarray:
    """The observer's eye for a viewpoint, the pointer standing at the origin facing +x (y to the hand's side)."""
    x, y, z = viewpoint(view).offset
    return np.array([x, y if hand == "left" else -y, z])


def _axis_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to the unit ``axis`` and to each other (the first horizontal if it can be)."""
    up = np.array([0.0, 0.0, 1.0])
    e1 = np.cross(up, axis)
    if np.linalg.norm(e1) < 1e-9:
        e1 = np.cross(np.array([1.0, 0.0, 0.0]), axis)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def _shuffled(target: np.ndarray, others: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, int]:
    objects = np.vstack([target[None], others])
    order = rng.permutation(len(objects))
    return objects[order], int(np.flatnonzero(order == 0)[0])


def make_scene(target, separation_deg: float, k: int = DEFAULT_DISTRACTORS, seed: int = 0, eye=None,
               arrangement: str = "even", distance_jitter: float = DISTANCE_JITTER,
               view: str = DEFAULT_VIEWPOINT, hand: str = "right") -> Scene:
    """A scene of ``target`` and ``k`` distractors, each ``separation_deg`` from it as seen from ``eye``
    (default: the rest pose's eye). ``arrangement`` "even": at evenly spread angles around the eye -> target
    axis from a random phase; "random": at independent random angles."""
    target = np.asarray(target, float)
    eye = rest_eye() if eye is None else np.asarray(eye, float)
    if not 0 < separation_deg < 180:
        raise ValueError(f"separation_deg must lie in (0, 180), got {separation_deg}")
    if k < 1:
        raise ValueError(f"a scene needs at least one distractor, got k = {k}")
    if arrangement not in ARRANGEMENTS:
        raise ValueError(f"unknown arrangement {arrangement!r}; choose one of {ARRANGEMENTS}")
    if not 0 <= distance_jitter < 1:
        raise ValueError(f"distance_jitter must lie in [0, 1), got {distance_jitter}")
    rng = np.random.default_rng(seed)
    offset = target - eye
    distance = np.linalg.norm(offset)
    axis = offset / distance
    e1, e2 = _axis_basis(axis)
    if arrangement == "even":
        phi = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(k) / k
    else:
        phi = rng.uniform(0, 2 * np.pi, size=k)
    s = np.radians(separation_deg)
    directions = np.cos(s) * axis + np.sin(s) * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    distances = distance * (1.0 + rng.uniform(-distance_jitter, distance_jitter, size=k))
    objects, index = _shuffled(target, eye + distances[:, None] * directions, rng)
    return Scene(objects, index, eye, float(separation_deg), view, observer_position(view, hand), int(seed))


def cluttered_scene(target, n: int | None = None, density: float | None = None, half_size: float = 0.5,
                    seed: int = 0, eye=None, view: str = DEFAULT_VIEWPOINT, hand: str = "right") -> Scene:
    """A scene of ``target`` and random objects uniform in the cube of half-side ``half_size`` (m) around it:
    ``n`` of them, or a Poisson number with mean ``density`` (objects per m^3) times the cube's volume."""
    target = np.asarray(target, float)
    eye = rest_eye() if eye is None else np.asarray(eye, float)
    if (n is None) == (density is None):
        raise ValueError("give either n (a number of objects) or density (objects per m^3), not both")
    if half_size <= 0:
        raise ValueError(f"half_size must be positive, got {half_size}")
    rng = np.random.default_rng(seed)
    if n is None:
        if density < 0:
            raise ValueError(f"density must be non-negative, got {density}")
        n = int(rng.poisson(density * (2 * half_size) ** 3))
    others = target + rng.uniform(-half_size, half_size, size=(int(n), 3))
    objects, index = _shuffled(target, others, rng)
    return Scene(objects, index, eye, None, view, observer_position(view, hand), int(seed))
