"""Marker roles: which labels of a marker take are each arm's hand (wrist), finger and elbow, and which are the
head or eyes (an HMD, a headset, the front-head pair).

The hand track is what the segmentation follows; the rays of ``deixis.pointing``'s two rules come from the
other roles: forearm = elbow -> hand, eye-fingertip = head/eye -> finger. Labels are matched
case-insensitively. For each role the first group of ``DEFAULT_ROLE_MARKERS`` with any label present is used
(every present label of that group is averaged: a wrist marker pair gives the wrist centre); names without a
side (``Hand``, ``IndexTip``, ``Elbow``) stand for the dominant arm when it has no sided marker for the role.
An arm without a hand (or finger) marker is not recorded: it is left out, not refused; only a take with no arm
at all is refused.

A user's roles (``parse_roles``): ``finger=RFIN,hand=RHAND,elbow=RELB,head=HMD`` (several labels joined by
``+`` are averaged; ``right.``/``left.`` prefixes name the arm, unprefixed roles the dominant arm; ``eye`` is
``head``) or a YAML file with the same keys (``right:``/``left:`` mappings for the arms).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from deixis.body import HANDS
from deixis.errors import DeixisError
from deixis.fileio import load_yaml

ROLES = ("hand", "finger", "elbow")
HEAD = "head"

Groups = tuple[tuple[str, ...], ...]


def _sided(right: Groups) -> dict[str, Groups]:
    def mirror(label: str) -> str:
        for a, b in (("Right", "Left"), ("right", "left"), ("_R", "_L"), ("R_", "L_")):
            if a in label:
                return label.replace(a, b)
        return "L" + label[1:] if label[0] == "R" else label

    return {"right": right, "left": tuple(tuple(mirror(x) for x in g) for g in right)}


_FINGER_RIGHT: Groups = (("RFIN",), ("RIFT",), ("RIndexTip",), ("RIndex",), ("RightIndexTip",), ("RightIndex",),
                         ("RightIndexFinger",), ("RightFingerTip",), ("RightFinger",), ("IndexTip_R",), ("Index_R",),
                         ("R_IndexTip",), ("R_Index",), ("RFINGER",))
_HAND_RIGHT: Groups = (("RWRA", "RWRB"), ("RWRI", "RWRO"), ("RHAND",), ("RHND",), ("RWRIST", "RWR"),
                       ("RightHand",), ("RightWrist",), ("Hand_R",), ("Wrist_R",), ("R_Hand",), ("R_Wrist",),
                       ("RightController",), ("RightHandController",))
DEFAULT_ROLE_MARKERS: dict[str, dict[str | None, Groups]] = {
    # The hand track falls back on the finger when there is no wrist marker.
    "hand": {**{h: g + _sided(_FINGER_RIGHT)[h] for h, g in _sided(_HAND_RIGHT).items()},
             None: (("Hand",), ("Wrist",), ("Controller",), ("IndexTip",), ("Index",), ("FIN",), ("Finger",))},
    "finger": {**_sided(_FINGER_RIGHT), None: (("IndexTip",), ("Index",), ("FIN",), ("FingerTip",), ("Finger",))},
    "elbow": {**_sided((("RELB",), ("RELBOW",), ("RightElbow",), ("Elbow_R",), ("R_Elbow",), ("RightForeArm",))),
              None: (("Elbow",), ("ELB",))},
}
DEFAULT_HEAD_MARKERS: Groups = (("RFHD", "LFHD"), ("HMD",), ("Headset",), ("Head",), ("CenterEyeAnchor",),
                                ("CenterEye",), ("Eyes",), ("Eye",), ("MainCamera",), ("Camera",), ("HEAD_TOP",))

#: A spec: {"right": {"hand": [labels], ...}, "left": {...}, "head": [labels]}; every part optional.
Spec = dict[str, Any]


@dataclass
class MarkerRoles:
    """The labels chosen for each role: ``arms[hand][role]`` (only recorded arms) and ``head``."""

    arms: dict[str, dict[str, list[str]]] = field(default_factory=dict)
    head: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)  # arms with no hand marker

    def describe(self) -> str:
        parts = [f"{hand} {role} = {'+'.join(labels)}" for hand, roles in self.arms.items()
                 for role, labels in roles.items()]
        parts.append(f"head/eye = {'+'.join(self.head)}" if self.head else "head/eye = none")
        return "; ".join(parts)


def _tried(hand: str) -> str:
    groups = DEFAULT_ROLE_MARKERS["hand"][hand]
    return ", ".join("+".join(g) for g in groups[:6]) + ", ..."


def normalise_spec(markers: Spec | None) -> Spec:
    """The old ``{"right": [labels], "left": [labels]}`` (hand markers) or a full spec, as a full spec."""
    out: Spec = {}
    for key, value in (markers or {}).items():
        if key == HEAD:
            out[HEAD] = list(value)
        elif key in HANDS and isinstance(value, (list, tuple)):
            if value:
                out.setdefault(key, {})["hand"] = list(value)
        elif key in HANDS and isinstance(value, dict):
            roles = {r: list(v) for r, v in value.items() if v}
            if roles:
                out.setdefault(key, {}).update(roles)
        else:
            raise DeixisError(f"marker roles: unknown key {key!r} (expected right, left or head)")
    return out


def _labels(value: Any, key: str) -> list[str]:
    items = value if isinstance(value, (list, tuple)) else str(value).split("+")
    labels = [str(x).strip() for x in items if str(x).strip()]
    if not labels:
        raise DeixisError(f"--markers: {key} names no marker label")
    return labels


def _put(spec: Spec, key: str, value: Any, dominant: str) -> None:
    key = key.strip().lower().replace("-", "_")
    hand = dominant
    for side in HANDS:
        for sep in (".", "_"):
            if key.startswith(side + sep):
                hand, key = side, key[len(side) + 1 :]
    if key in ("eye", "eyes", HEAD):
        spec[HEAD] = _labels(value, key)
    elif key in ("wrist",) + ROLES:
        spec.setdefault(hand, {})["hand" if key == "wrist" else key] = _labels(value, key)
    else:
        raise DeixisError(f"--markers: unknown role {key!r}; roles are finger, hand (or wrist), elbow and head "
                          "(or eye), optionally prefixed right. or left.")


def parse_roles(text: str, dominant: str = "right") -> Spec:
    """A spec from ``finger=RFIN,hand=RHAND,elbow=RELB,head=HMD`` or from a YAML file of that mapping."""
    text = text.strip()
    spec: Spec = {}
    if text.lower().endswith((".yaml", ".yml")) or ("=" not in text and Path(text).is_file()):
        import yaml

        path = Path(text).expanduser()
        try:
            data = load_yaml(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
            first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            raise DeixisError(f"--markers {path}: cannot be read as YAML ({first})") from None
        if not isinstance(data, dict):
            raise DeixisError(f"--markers {path}: expected a mapping of roles to marker labels "
                              "(finger: RFIN, hand: RHAND, elbow: RELB, head: HMD)")
        for key, value in data.items():
            if str(key).lower() in HANDS and isinstance(value, dict):
                for role, labels in value.items():
                    _put(spec, f"{str(key).lower()}.{role}", labels, dominant)
            else:
                _put(spec, str(key), value, dominant)
        return spec
    for item in text.split(","):
        if not item.strip():
            continue
        if "=" not in item:
            raise DeixisError(f"--markers: {item.strip()!r} is not ROLE=LABEL (e.g. finger=RFIN,hand=RHAND,"
                              "elbow=RELB,head=HMD), nor a YAML file")
        key, value = item.split("=", 1)
        _put(spec, key, value, dominant)
    if not spec:
        raise DeixisError("--markers names no role")
    return spec


def resolve_roles(labels: list[str], markers: Spec | None = None, dominant: str = "right") -> MarkerRoles:
    """The labels for every role in a take with ``labels``: as named in ``markers`` (each must exist), else
    the defaults. Refuses only a take where no arm has a hand marker."""
    spec = normalise_spec(markers)
    by_lower = {label.lower(): label for label in labels}
    available = ", ".join(labels) or "(none)"

    def named(what: str, names: list[str]) -> list[str]:
        missing = [m for m in names if m.lower() not in by_lower]
        if missing:
            raise DeixisError(f"{what} markers {', '.join(missing)} are not in the take; available: {available}")
        return [by_lower[m.lower()] for m in names]

    def first(groups: Groups) -> list[str]:
        for group in groups:
            present = [by_lower[m.lower()] for m in group if m.lower() in by_lower]
            if present:
                return present
        return []

    roles = MarkerRoles()
    for hand in HANDS:
        arm: dict[str, list[str]] = {}
        for role in ROLES:
            if spec.get(hand, {}).get(role):
                arm[role] = named(f"{hand} {role}", spec[hand][role])
                continue
            found = first(DEFAULT_ROLE_MARKERS[role][hand])
            if not found and hand == dominant:
                found = first(DEFAULT_ROLE_MARKERS[role][None])
            if found:
                arm[role] = found
        if "hand" not in arm and "finger" in arm:
            arm["hand"] = list(arm["finger"])
        if "hand" in arm:
            roles.arms[hand] = {r: arm[r] for r in ROLES if r in arm}
        else:
            roles.missing.append(hand)
    roles.head = named("head", spec[HEAD]) if spec.get(HEAD) else first(DEFAULT_HEAD_MARKERS)
    if not roles.arms:
        raise DeixisError(f"no hand marker found (tried {_tried('right')} and the left-side names); name them with "
                          "--markers hand=LABEL (or --right-markers/--left-markers); "
                          f"available: {available}")
    return roles
