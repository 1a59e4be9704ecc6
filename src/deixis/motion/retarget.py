"""Retargeting of foreign skeleton motion onto the deixis humanoid.

Four steps, each a small function: (1) a joint-name map says which source joint plays which of our key
points (built-in maps for common rigs in ``motion/rigs/*.yaml``, chosen by matching names, else the rig
matcher of ``motion/rig_match.py``, which reads names and hierarchy, or a user YAML file); (2) the source skeleton is normalised to our frame: its up axis, facing and unit are found
from its rest pose and it is scaled to our body size by leg length; (3) its key points are carried over
to our proportions (limbs by direction, the upper torso by its fitted rotation; see
``retargeted_key_points``); (4) the humanoid is fitted to them frame by frame with position-based IK
(mink, joint limits respected), warm-started from the previous frame, with the root placed from the
source hips.

The format readers (``motion/bvh.py``) compute the source's world joint positions by its own forward
kinematics and hand them here; nothing in this module knows about file formats.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from deixis import transforms as tf
from deixis.body import N_JOINTS, asset_xml, humanoid
from deixis.errors import DeixisError, FormatError
from deixis.fileio import load_yaml, yaml_problem
from deixis.motion import rig_match

#: Our key points: the body each is attached to and its offset in that body's frame (m). Joint centres
#: sit at body origins; "head" is a point in the head above the neck base (a BVH rig's Head joint), and
#: the toes are the balls of the feet (a BVH rig's ToeBase joint).
KEY_POINTS: dict[str, tuple[str, tuple[float, float, float]]] = {
    "pelvis": ("pelvis", (0.0, 0.0, 0.0)),
    "chest": ("chest", (0.0, 0.0, 0.0)),
    "neck": ("neck", (0.0, 0.0, 0.0)),
    "head": ("neck", (0.0, 0.0, 0.10)),
    "right_shoulder": ("right_shoulder", (0.0, 0.0, 0.0)),
    "right_elbow": ("right_elbow", (0.0, 0.0, 0.0)),
    "right_wrist": ("right_wrist", (0.0, 0.0, 0.0)),
    "left_shoulder": ("left_shoulder", (0.0, 0.0, 0.0)),
    "left_elbow": ("left_elbow", (0.0, 0.0, 0.0)),
    "left_wrist": ("left_wrist", (0.0, 0.0, 0.0)),
    "right_hip": ("right_hip", (0.0, 0.0, 0.0)),
    "right_knee": ("right_knee", (0.0, 0.0, 0.0)),
    "right_ankle": ("right_ankle", (0.0, 0.0, 0.0)),
    "right_toe": ("right_ankle", (0.10, 0.0, -0.04)),
    "left_hip": ("left_hip", (0.0, 0.0, 0.0)),
    "left_knee": ("left_knee", (0.0, 0.0, 0.0)),
    "left_ankle": ("left_ankle", (0.0, 0.0, 0.0)),
    "left_toe": ("left_ankle", (0.10, 0.0, -0.04)),
}
#: Key points a joint map must supply; the rest (chest, neck, head, toes) are used when present.
REQUIRED_KEY_POINTS = (
    "pelvis",
    "right_shoulder", "right_elbow", "right_wrist", "left_shoulder", "left_elbow", "left_wrist",
    "right_hip", "right_knee", "right_ankle", "left_hip", "left_knee", "left_ankle",
)
#: IK weight per key point (position cost; 1 if absent): a rig's ToeBase is a rough match for our toe
#: point, so the toes steer the ankles less than the limbs steer the other joints.
KEY_POINT_WEIGHTS = {"right_toe": 0.5, "left_toe": 0.5}

#: Metres per unit of the units a BVH file may use; the detected one makes the body a human size.
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254}
RIGS_PACKAGE = "deixis.motion"
RIGS_DIR = "rigs"


# ----- joint-name maps -----------------------------------------------------------------------------
@dataclass(frozen=True)
class JointMap:
    """Which source joint plays each of our key points; a tuple lists alternatives, first present wins."""

    name: str
    keypoints: dict[str, tuple[str, ...]]
    namespace: str = ""
    origin: str = ""

    def resolve(self, joint_names: list[str]) -> dict[str, str]:
        """Our key point -> the file's joint name, for the key points this map finds in ``joint_names``."""
        by_canon: dict[str, str] = {}
        for name in joint_names:
            by_canon.setdefault(canonical_joint_name(name), name)
        found = {}
        for key, candidates in self.keypoints.items():
            for cand in candidates:
                hit = by_canon.get(canonical_joint_name(cand))
                if hit is not None:
                    found[key] = hit
                    break
        return found

    def missing(self, joint_names: list[str]) -> list[str]:
        found = self.resolve(joint_names)
        return [k for k in REQUIRED_KEY_POINTS if k not in found]


def canonical_joint_name(name: str) -> str:
    """Joint name for matching: namespace (up to the last ':') dropped, lower case, letters and digits only."""
    return re.sub(r"[^0-9a-z]", "", name.rsplit(":", 1)[-1].lower())


def _namespace(name: str) -> str:
    return name.rsplit(":", 1)[0].lower() if ":" in name else ""


def joint_map_from_dict(data: Any, origin: str) -> JointMap:
    """Validate a parsed YAML joint map (``{name, namespace, keypoints: {ours: theirs | [theirs...]}}``)."""
    def bad(problem: str) -> FormatError:
        return FormatError(origin, f"joint map: {problem}; see the README section 'Bringing your own BVH'")

    if not isinstance(data, Mapping) or not isinstance(data.get("keypoints"), Mapping):
        raise bad("expected a mapping with a 'keypoints:' entry (our key point -> BVH joint name)")
    unknown = set(data) - {"name", "namespace", "keypoints"}
    if unknown:
        raise bad(f"unknown entries {sorted(unknown)} (allowed: name, namespace, keypoints)")
    keypoints: dict[str, tuple[str, ...]] = {}
    for key, value in data["keypoints"].items():
        if key not in KEY_POINTS:
            raise bad(f"unknown key point {key!r}; ours are {', '.join(KEY_POINTS)}")
        names = [value] if isinstance(value, str) else value
        if not isinstance(names, list) or not names or not all(isinstance(n, str) and n for n in names):
            raise bad(f"key point {key!r} must name a BVH joint or a list of joint names, got {value!r}")
        keypoints[key] = tuple(names)
    return JointMap(str(data.get("name", Path(origin).stem)), keypoints, str(data.get("namespace", "")).lower(), origin)


def load_joint_map(path: str | Path) -> JointMap:
    """Read a user's YAML joint map."""
    import yaml

    path = Path(path)
    try:
        data = load_yaml(path.read_text())
    except OSError as e:
        raise FormatError(path, f"cannot read the joint map: {e.strerror or e}") from None
    except yaml.YAMLError as e:
        raise FormatError(path, f"joint map: {yaml_problem(e)}") from None
    return joint_map_from_dict(data, str(path))


@functools.lru_cache(maxsize=1)
def builtin_joint_maps() -> dict[str, JointMap]:
    """The joint maps shipped in ``deixis/motion/rigs``, by name."""
    import yaml

    maps = {}
    rigs = resources.files(RIGS_PACKAGE).joinpath(RIGS_DIR)
    for entry in sorted(rigs.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".yaml"):
            jm = joint_map_from_dict(load_yaml(entry.read_text()), f"{RIGS_DIR}/{entry.name}")
            maps[jm.name] = jm
    return maps


@dataclass
class JointMapChoice:
    """What ``detect_joint_map`` chose: the map, its resolution (our key point -> the file's joint), how it
    was chosen ("builtin", "matcher" or "given"), the matcher's rule per key point it supplied, and the
    optional key points the matcher added to a built-in map's resolution."""

    joint_map: JointMap
    found: dict[str, str]
    how: str
    rules: dict[str, str]
    filled: list[str]


MATCHER_NAME = "auto"


def _rig_matcher_chest_fraction() -> float:
    ours = our_rest_key_points()
    p = ours["pelvis"]
    axis = 0.5 * (ours["left_shoulder"] + ours["right_shoulder"]) - p
    return float((ours["chest"] - p) @ axis / (axis @ axis))


def detect_joint_map(
    joint_names: list[str],
    joint_map: str | Path | Mapping | JointMap | None,
    source: str | Path,
    *,
    parents: Mapping[str, str | None] | None = None,
    rest: Mapping[str, np.ndarray] | None = None,
) -> JointMapChoice:
    """The joint map for a file's joints, chosen as ``choose_joint_map`` says, with the rig matcher
    (``motion/rig_match.py``) when the hierarchy (``parents``, joint -> parent) is given.

    With ``joint_map`` None: a built-in map that finds every required key point is used (the matcher adds
    the optional key points it lacks if it reads the required ones the same way); otherwise the matcher
    maps the rig from its names and hierarchy. A rig neither can map raises one FormatError naming the
    missing key points and the file's closest joints for each.
    """
    auto = joint_map is not None and str(joint_map) == MATCHER_NAME and not isinstance(joint_map, (Mapping, JointMap))
    if (joint_map is not None and not auto) or parents is None:
        jm, found = choose_joint_map(joint_names, joint_map, source)
        return JointMapChoice(jm, found, "given" if joint_map is not None else "builtin", {}, [])
    builtins = builtin_joint_maps()
    match = rig_match.match_rig(joint_names, parents, rest, _rig_matcher_chest_fraction())
    best, best_found = _best_builtin(joint_names)
    if not auto and not best.missing(joint_names):
        filled = []
        if not match.missing and all(match.keypoints[k] == best_found[k] for k in REQUIRED_KEY_POINTS):
            for k in KEY_POINTS:
                if k not in best_found and k in match.keypoints:
                    best_found[k] = match.keypoints[k]
                    filled.append(k)
        return JointMapChoice(best, best_found, "builtin", {k: match.rules[k] for k in filled}, filled)
    if match.missing:
        raise FormatError(
            source,
            f"no built-in joint map ({', '.join(builtins)}) or name matcher maps this skeleton: missing "
            f"{match.describe_missing()}. Write a YAML joint map (keypoints: {{our key point: BVH joint}}, see the "
            f"README section 'Bringing your own BVH') and pass it with joint_map= or --joint-map",
        )
    found = {k: match.keypoints[k] for k in KEY_POINTS if k in match.keypoints}
    jm = JointMap(MATCHER_NAME, {k: (v,) for k, v in found.items()}, "", "rig matcher")
    return JointMapChoice(jm, found, "matcher", {k: match.rules[k] for k in found}, [])


def _best_builtin(joint_names: list[str]) -> tuple[JointMap, dict[str, str]]:
    """The built-in map that finds the most key points (ties: a namespace match, such as Mixamo's, then the
    most names spelled exactly as in the map) and its resolution."""
    namespaces = {_namespace(n) for n in joint_names}

    def score(jm: JointMap) -> tuple[int, int, int, int]:
        found = jm.resolve(joint_names)
        ns_hit = bool(jm.namespace) and any(ns.startswith(jm.namespace) for ns in namespaces)
        exact = sum(name in jm.keypoints[k] for k, name in found.items())  # spelled as in the map
        return (sum(k in found for k in REQUIRED_KEY_POINTS), int(ns_hit), len(found), exact)

    best = max(builtin_joint_maps().values(), key=score)
    return best, best.resolve(joint_names)


def choose_joint_map(
    joint_names: list[str], joint_map: str | Path | Mapping | JointMap | None, source: str | Path
) -> tuple[JointMap, dict[str, str]]:
    """The joint map to use and its resolution on ``joint_names``.

    ``joint_map`` is None (pick the built-in map that finds the most key points; ties go to a namespace
    match, such as Mixamo's, then to the most names spelled exactly as in the map), a built-in map's
    name, a YAML path, a dict or a JointMap.
    """
    builtins = builtin_joint_maps()
    if joint_map is None:
        best, found = _best_builtin(joint_names)
        missing = best.missing(joint_names)
        if missing:
            raise FormatError(
                source,
                f"no built-in joint map ({', '.join(builtins)}) fits this skeleton; the closest ({best.name}) "
                f"leaves our key points {', '.join(missing)} unmapped. Write a YAML joint map "
                f"(keypoints: {{our key point: BVH joint}}, see the README section 'Bringing your own BVH') "
                f"and pass it with joint_map= or --joint-map. The file's joints are: {', '.join(joint_names)}",
            )
        return best, found
    if isinstance(joint_map, JointMap):
        jm = joint_map
    elif isinstance(joint_map, Mapping):
        jm = joint_map_from_dict({"name": "user", "keypoints": dict(joint_map)}, "joint map")
    elif str(joint_map) in builtins:
        jm = builtins[str(joint_map)]
    else:
        if not Path(joint_map).exists():
            raise DeixisError(
                f"joint map {str(joint_map)!r} is neither a YAML file nor a built-in map ({', '.join(builtins)}) "
                f"nor {MATCHER_NAME!r} (the rig matcher)"
            )
        jm = load_joint_map(joint_map)
    found = jm.resolve(joint_names)
    absent = {k: v for k, v in jm.keypoints.items() if k not in found}
    missing = [k for k in REQUIRED_KEY_POINTS if k not in found]
    if missing:
        named = "; ".join(f"{k} -> {' or '.join(absent[k])} (not in the file)" if k in absent else f"{k} (not in the map)"
                          for k in missing)
        raise FormatError(
            source,
            f"joint map {jm.name!r} leaves required key points unmapped: {named}. "
            f"The file's joints are: {', '.join(joint_names)}",
        )
    return jm, found


# ----- normalising the source skeleton --------------------------------------------------------------
def _snap_to_axis(v: np.ndarray) -> np.ndarray:
    """The signed coordinate axis closest to direction v."""
    out = np.zeros(3)
    i = int(np.argmax(np.abs(v)))
    out[i] = np.sign(v[i]) or 1.0
    return out


def source_axes(rest: Mapping[str, np.ndarray], up: str | None = None) -> np.ndarray:
    """Rotation A (3x3) taking source vectors into our frame (Z up, facing +x, left +y).

    From the rest pose: up is the signed coordinate axis closest to ankles -> head (or given as
    "x"/"y"/"z", optionally signed), left the one closest to right hip -> left hip, forward = left x up.
    """
    if up is None:
        top = rest["head"] if "head" in rest else rest["neck"] if "neck" in rest else rest["pelvis"]
        up_v = _snap_to_axis(top - 0.5 * (rest["left_ankle"] + rest["right_ankle"]))
    else:
        sign = -1.0 if up.startswith("-") else 1.0
        axis = up.lstrip("+-").lower()
        if axis not in ("x", "y", "z"):
            raise DeixisError(f"up axis must be x, y or z (optionally signed), got {up!r}")
        up_v = np.zeros(3)
        up_v["xyz".index(axis)] = sign
    lr = rest["left_hip"] - rest["right_hip"]
    lr = lr - up_v * (lr @ up_v)
    if np.linalg.norm(lr) < 1e-9:
        raise DeixisError("cannot tell left from right: the rest pose's hips lie on the up axis")
    left_v = _snap_to_axis(lr)
    fwd_v = np.cross(left_v, up_v)
    # Rows: the source directions that become our x (forward), y (left), z (up).
    return np.stack([fwd_v, left_v, up_v])


def leg_length(rest: Mapping[str, np.ndarray]) -> float:
    """Mean hip-knee-ankle length of both legs in the rest pose (source units)."""
    sides = [np.linalg.norm(rest[f"{s}_knee"] - rest[f"{s}_hip"]) + np.linalg.norm(rest[f"{s}_ankle"] - rest[f"{s}_knee"])
             for s in ("left", "right")]
    return float(np.mean(sides))


def our_rest_key_points() -> dict[str, np.ndarray]:
    h = humanoid()
    root_pos, root_quat = h.standing_root()
    pose = h.fk(root_pos, root_quat, np.zeros(N_JOINTS))
    out = {}
    for key, (body, offset) in KEY_POINTS.items():
        b = h.body(body)
        out[key] = pose.body_pos[b] + pose.body_rot[b] @ np.asarray(offset)
    return out


def metres_per_unit(unit: str | float) -> float:
    """Metres per file unit for a unit name in UNITS or a number."""
    if isinstance(unit, str):
        if unit not in UNITS:
            raise DeixisError(f"unknown length unit {unit!r}; use one of {', '.join(UNITS)} or metres per unit")
        return UNITS[unit]
    value = float(unit)
    if not (value > 0 and np.isfinite(value)):
        raise DeixisError(f"metres per unit must be positive, got {unit}")
    return value


def detect_unit(rest: Mapping[str, np.ndarray]) -> str:
    """The unit in UNITS that gives the source legs the length nearest to ours (on a log scale)."""
    ratio = leg_length(our_rest_key_points()) / max(leg_length(rest), 1e-12)
    return min(UNITS, key=lambda u: abs(np.log(UNITS[u] / ratio)))


# ----- the IK fit -------------------------------------------------------------------------------------
@dataclass
class RetargetResult:
    root_pos: np.ndarray  # (T, 3)
    root_quat: np.ndarray  # (T, 4)
    joints: np.ndarray  # (T, 28)
    error_m: float  # mean distance of our key points to the retargeted ones (the fit)
    error_by_key_m: dict[str, float]
    source_error_m: float  # mean distance of our key points to the body-scaled source joints
    source_error_by_key_m: dict[str, float]
    forearm_error_deg: float  # mean angle between our forearms (elbow -> wrist) and the source's
    iterations: float  # mean IK iterations per frame


#: Limb key points and their parents. Each is retargeted by direction: it hangs from its retargeted
#: parent along the source's parent -> child direction at our length, so that limbs keep their pose,
#: and a forearm its pointing direction, whatever the source's proportions and rest pose (T-pose or not):
#: fitting raw positions of a rig with longer arms would bend the torso to reach the hands.
LIMB_PARENTS = {
    "head": "neck",
    "right_elbow": "right_shoulder", "right_wrist": "right_elbow",
    "left_elbow": "left_shoulder", "left_wrist": "left_elbow",
    "right_knee": "right_hip", "right_ankle": "right_knee", "right_toe": "right_ankle",
    "left_knee": "left_hip", "left_ankle": "left_knee", "left_toe": "left_ankle",
}
#: Key points that turn with the upper torso. Rigs put these joints in very different places relative to
#: their spine (a CMU rig's Neck sits on Spine1, its arms nearly level with it), so no single direction
#: means the same on two rigs; instead the torso's rotation is fitted to them (relative to the source's
#: rest pose, which is upright on every rig) and applied to our torso.
TORSO_KEY_POINTS = ("neck", "right_shoulder", "left_shoulder")
#: How each optional key point is made up for when a rig has no joint for it (``meta["inferred_key_points"]``).
INFERRED_WHEN_MISSING = {
    "chest": "torso rotation fitted about the pelvis instead of the chest",
    "neck": "head hangs from the chest (or pelvis) along the source's direction; the torso rotation is "
            "fitted to the shoulders alone",
    "head": "neck joints follow the torso (head orientation from the IK posture task)",
    "right_toe": "right ankle angles from the IK posture task (foot square to the shin)",
    "left_toe": "left ankle angles from the IK posture task (foot square to the shin)",
}
#: Key points fixed by the root placement (not fitted by IK); our chest origin is fixed on the pelvis too.
ROOT_KEY_POINTS = ("pelvis", "right_hip", "left_hip", "chest")


def torso_rotation(source: Mapping[str, np.ndarray], source_rest: Mapping[str, np.ndarray]) -> np.ndarray:
    """(T, 3, 3) rotation of the source's upper torso (neck and shoulders about the chest) from its rest."""
    anchor = "chest" if "chest" in source else "pelvis"
    members = [k for k in TORSO_KEY_POINTS if k in source]
    rest_vec = np.stack([source_rest[k] - source_rest[anchor] for k in members])
    posed = np.stack([np.asarray(source[k], float) - np.asarray(source[anchor], float) for k in members], axis=-2)
    return tf.rotation_fit(np.broadcast_to(rest_vec, posed.shape), posed)


def retargeted_key_points(
    source: Mapping[str, np.ndarray], source_rest: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """Key-point targets on our body from source key points (T, 3) in the pelvis frame (m).

    source_rest: the source's rest-pose key points (3,) in our axes and size. The pelvis, hips and chest
    go where ours are; neck and shoulders turn with the source's upper-torso rotation about our chest;
    every limb point hangs from its retargeted parent along the source's direction at our length (a head
    without a neck from the chest, or the pelvis without a chest).
    """
    ours = our_rest_key_points()
    rest = {k: v - ours["pelvis"] for k, v in ours.items()}
    n = len(next(iter(source.values())))
    out: dict[str, np.ndarray] = {}
    for key in ROOT_KEY_POINTS:
        if key in source:
            out[key] = np.broadcast_to(rest[key], (n, 3)).copy()
    anchor = "chest" if "chest" in source else "pelvis"
    torso = torso_rotation(source, source_rest)
    for key in TORSO_KEY_POINTS:
        if key in source:
            out[key] = rest[anchor] + np.einsum("tij,j->ti", torso, rest[key] - rest[anchor])
    for key in KEY_POINTS:  # parents come before children in this order
        if key in LIMB_PARENTS and key in source:
            parent = LIMB_PARENTS[key]
            if parent not in source:  # a head without a neck hangs from the chest (or the pelvis)
                parent = anchor
            length = np.linalg.norm(rest[key] - rest[parent])
            out[key] = out[parent] + length * tf.normalize(np.asarray(source[key], float) - np.asarray(source[parent], float))
    return out


class KeyPointIK:
    """Position IK of the humanoid with its pelvis fixed at the origin (the root is placed separately).

    One mink FrameTask per key point on a site at the key point, a small posture task that settles the
    directions positions leave free (e.g. head yaw), and mink's configuration limit for the joint ranges.
    """

    def __init__(self, keys: list[str], fit_keys: list[str], *, posture_cost: float = 1e-2, tol: float = 1e-5,
                 cost_tol: float = 1e-9, max_iters: int = 30):
        """Sites for all ``keys`` (to read back); IK tasks for ``fit_keys``."""
        import mink
        import mujoco

        self._mink = mink
        spec = mujoco.MjSpec.from_string(asset_xml())
        spec.delete(spec.joint("root"))
        pelvis = spec.body("pelvis")
        pelvis.pos = [0.0, 0.0, 0.0]
        for key in keys:
            body, offset = KEY_POINTS[key]
            spec.body(body).add_site(name=f"kp_{key}", pos=list(offset))
        self.model = spec.compile()
        names = tuple(self.model.joint(i).name for i in range(self.model.njnt))
        if names != humanoid().joint_names:
            raise AssertionError("fixed-base IK model does not keep the humanoid's joint order")
        self.configuration = mink.Configuration(self.model)
        self.tasks = [
            mink.FrameTask(f"kp_{k}", "site", position_cost=KEY_POINT_WEIGHTS.get(k, 1.0), orientation_cost=0.0)
            for k in fit_keys
        ]
        self.posture = mink.PostureTask(self.model, cost=posture_cost)
        self.posture.set_target(np.zeros(self.model.nq))
        self.limits = [mink.ConfigurationLimit(self.model, gain=0.95)]
        self._site_ids = [self.model.site(f"kp_{k}").id for k in keys]
        self._fit_ids = [self.model.site(f"kp_{k}").id for k in fit_keys]
        self._weights = np.array([KEY_POINT_WEIGHTS.get(k, 1.0) for k in fit_keys])
        self.tol = tol
        self.cost_tol = cost_tol
        self.max_iters = max_iters

    def solve(self, targets: np.ndarray, q0: np.ndarray, max_iters: int | None = None) -> tuple[np.ndarray, int]:
        """Joint angles (28,) whose fitted key points best reach ``targets`` (K, 3, pelvis frame); iterations.

        Gauss-Newton steps (mink's QP with dt = 1) until the step or the decrease of the weighted squared
        error becomes negligible: near a joint limit the limit's gain makes steps shrink geometrically,
        so a step-size test alone would spin there.
        """
        mink = self._mink
        cfg = self.configuration
        cfg.update(np.asarray(q0, float))
        for task, p in zip(self.tasks, targets):
            task.set_target(mink.SE3.from_translation(p))
        tasks = [*self.tasks, self.posture]
        cost = self._cost(targets)
        it = 0
        for it in range(1, (max_iters or self.max_iters) + 1):
            v = mink.solve_ik(cfg, tasks, dt=1.0, solver="daqp", damping=1e-3, limits=self.limits)
            cfg.integrate_inplace(v, 1.0)
            new_cost = self._cost(targets)
            if np.max(np.abs(v)) < self.tol or cost - new_cost < self.cost_tol:
                break
            cost = new_cost
        return cfg.q.copy(), it

    def _cost(self, targets: np.ndarray) -> float:
        d = self.configuration.data.site_xpos[self._fit_ids] - targets
        return float(np.sum(self._weights * np.sum(d * d, axis=1)))

    def key_points(self, q: np.ndarray) -> np.ndarray:
        self.configuration.update(q)
        return self.configuration.data.site_xpos[self._site_ids].copy()


def retarget_key_points(
    source: Mapping[str, np.ndarray],
    source_rest: Mapping[str, np.ndarray],
    root_rot: np.ndarray,
    *,
    progress: bool | None = None,
) -> RetargetResult:
    """Fit the humanoid to source key-point trajectories already in our frame and body size.

    source: key point -> (T, 3) world positions (m, Z up), at least REQUIRED_KEY_POINTS.
    source_rest: key point -> (3,) the source's rest pose in the same frame and size.
    root_rot: (T, 3, 3) pelvis orientation (from the source hips). The root is placed at the midpoint of
    the source hip joints (our pelvis origin lies between our hips) with the hips' orientation; the
    joints are fitted by IK to ``retargeted_key_points``, each frame warm-started from the previous one.
    """
    from tqdm import tqdm

    keys = [k for k in KEY_POINTS if k in source]
    root_pos = 0.5 * (np.asarray(source["left_hip"], float) + np.asarray(source["right_hip"], float))
    root_rot = np.asarray(root_rot, float)
    # Everything in the pelvis frame: p_local = R^T (p - root); distances are unchanged by it.
    local = {k: np.einsum("tji,tj->ti", root_rot, np.asarray(source[k], float) - root_pos) for k in keys}
    targets = retargeted_key_points(local, source_rest)
    fit_keys = [k for k in keys if k not in ROOT_KEY_POINTS]
    goal = np.stack([targets[k] for k in fit_keys], axis=1)  # (T, K, 3)
    n = goal.shape[0]
    ik = KeyPointIK(keys, fit_keys)
    fit_index = [keys.index(k) for k in fit_keys]
    joints = np.empty((n, N_JOINTS))
    fitted = np.empty((n, len(keys), 3))
    q = humanoid().rest_pose()
    total_iters = 0
    show = (n >= 600) if progress is None else progress
    for t in tqdm(range(n), desc="retargeting", unit="frame", disable=not show, leave=False):
        q, iters = ik.solve(goal[t], q, max_iters=100 if t == 0 else None)
        total_iters += iters
        joints[t] = q
        fitted[t] = ik.key_points(q)
    src = np.stack([local[k] for k in keys], axis=1)
    src_dist = np.linalg.norm(fitted - src, axis=-1)
    fit_dist = np.linalg.norm(fitted[:, fit_index] - goal, axis=-1)
    forearm = [
        tf.angle_between(fitted[:, keys.index(f"{s}_wrist")] - fitted[:, keys.index(f"{s}_elbow")],
                         local[f"{s}_wrist"] - local[f"{s}_elbow"])
        for s in ("right", "left")
    ]
    return RetargetResult(
        root_pos=root_pos,
        root_quat=tf.mat_to_quat(root_rot),
        joints=humanoid().clip_to_range(joints),
        error_m=float(fit_dist.mean()),
        error_by_key_m={k: float(fit_dist[:, i].mean()) for i, k in enumerate(fit_keys)},
        source_error_m=float(src_dist.mean()),
        source_error_by_key_m={k: float(src_dist[:, i].mean()) for i, k in enumerate(keys)},
        forearm_error_deg=float(np.degrees(np.mean(forearm))),
        iterations=total_iters / n,
    )
