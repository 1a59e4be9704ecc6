"""Pointing geometry and the pointing reward: the one definition used by analysis, environment and evaluation.

The paper (section IV-B): V_EH = hand - elbow (the forearm), V_HT = target - hand, angle = angle(V_HT, V_EH),
theta_hat = 1 - angle / pi, r_pt = (exp(theta_hat) - 1) / e. As written r_pt peaks at 1 - 1/e ~ 0.632; the
"normalised" variant (exp(theta_hat) - 1) / (e - 1) peaks at 1.

Two pointing rules are distinguished. The forearm rule (the paper's reward) uses elbow -> wrist as the
pointing ray. The eye-fingertip rule (how people actually point, Herbort & Kunde 2016) uses eye -> fingertip.
"""

from __future__ import annotations

import numpy as np

from deixis.body import SHOULDER_HEIGHT, Pose, humanoid
from deixis.transforms import angle_between

REWARD_VARIANTS = ("paper", "normalised")
RULES = ("forearm", "eye_fingertip")
#: Each rule's name for people (status lines, printed results), and the two points of its ray.
RULE_LABELS = {"forearm": "forearm", "eye_fingertip": "eye-fingertip"}
RULE_RAYS = {"forearm": "elbow -> wrist", "eye_fingertip": "eye -> fingertip"}
QUADRANTS = tuple(
    f"{fb}_{lr}_{tb}" for tb in ("top", "bottom") for fb in ("front", "back") for lr in ("left", "right")
)


def pointing_angle(origin: np.ndarray, tip: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Angle (rad, in [0, pi]) between the pointing ray origin->tip and the tip->target direction."""
    return angle_between(np.asarray(target) - np.asarray(tip), np.asarray(tip) - np.asarray(origin))


def theta_hat(angle: np.ndarray) -> np.ndarray:
    return 1.0 - np.asarray(angle) / np.pi


def pointing_reward(angle: np.ndarray, variant: str = "paper") -> np.ndarray:
    """r_pt from an angle. ``paper``: (e^theta_hat - 1)/e (max 0.632); ``normalised``: /(e - 1) (max 1)."""
    th = theta_hat(angle)
    if variant == "paper":
        return (np.exp(th) - 1.0) / np.e
    if variant == "normalised":
        return (np.exp(th) - 1.0) / (np.e - 1.0)
    raise ValueError(f"unknown pointing reward variant {variant!r}; choose one of {REWARD_VARIANTS}")


def rule_label(rule: str) -> str:
    """``rule``'s name for people: "forearm", "eye-fingertip"."""
    if rule not in RULE_LABELS:
        raise ValueError(f"unknown pointing rule {rule!r}; choose one of {RULES}")
    return RULE_LABELS[rule]


def angle_label(rule: str) -> str:
    """What the pointing angle under ``rule`` is called where it is shown: "forearm-target angle", ..."""
    return f"{rule_label(rule)}-target angle"


def rule_points(pose: Pose, hand: str, rule: str = "forearm") -> tuple[np.ndarray, np.ndarray]:
    """(origin, tip) world positions of the pointing ray of ``hand`` under ``rule``."""
    h = humanoid()
    if rule == "forearm":
        elbow, wrist = h.hand_bodies(hand)
        return pose.body_pos[..., elbow, :], pose.body_pos[..., wrist, :]
    if rule == "eye_fingertip":
        return pose.site_pos[..., h.site("eye"), :], pose.site_pos[..., h.site(f"{hand}_fingertip"), :]
    raise ValueError(f"unknown pointing rule {rule!r}; choose one of {RULES}")


def pose_pointing_angle(pose: Pose, hand: str, target: np.ndarray, rule: str = "forearm") -> np.ndarray:
    origin, tip = rule_points(pose, hand, rule)
    return pointing_angle(origin, tip, target)


def eye_ray_angle(pose: Pose, hand: str, target: np.ndarray) -> np.ndarray:
    """Angle at the eye between eye->fingertip and eye->target: 0 when fingertip lies on the eye-target line."""
    h = humanoid()
    eye = pose.site_pos[..., h.site("eye"), :]
    tip = pose.site_pos[..., h.site(f"{hand}_fingertip"), :]
    return angle_between(tip - eye, np.asarray(target) - eye)


def rest_eye() -> np.ndarray:
    """The pointer's eye (the cyclopean ``eye`` site) standing in the rest pose at the origin, facing +x."""
    h = humanoid()
    return h.fk(*h.standing_root(), h.rest_pose()).site_pos[h.site("eye")].copy()


#: Elevation bands (degrees from the rest eye, + up) of the sphere distribution's selections: lower edge
#: inclusive, upper exclusive; the outer bands are open.
ELEVATION_BANDS = {"below_-40": (-90.0, -40.0), "-40_to_-10": (-40.0, -10.0), "-10_to_20": (-10.0, 20.0),
                   "20_to_50": (20.0, 50.0), "above_50": (50.0, 90.1)}


def elevation_deg(points: np.ndarray) -> np.ndarray:
    """Elevation (degrees, + up) of each point (N, 3) seen from the rest pose's eye."""
    v = np.asarray(points, float).reshape(-1, 3) - rest_eye()
    return np.degrees(np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1])))


def elevation_band(target: np.ndarray) -> str:
    """Name of the elevation band (``ELEVATION_BANDS``) a target lies in."""
    el = float(elevation_deg(target)[0])
    for name, (lo, hi) in ELEVATION_BANDS.items():
        if lo <= el < hi:
            return name
    raise ValueError(f"elevation {el} outside every band")


#: The two sides ``side`` names.
SIDES = ("front", "back")


def side(target: np.ndarray) -> str:
    """"front" or "back": the sign of a target's x in the character's heading frame (x = 0 is front)."""
    return "front" if float(np.asarray(target, float)[0]) >= 0 else "back"


def quadrant(target: np.ndarray, shoulder_height: float = SHOULDER_HEIGHT) -> str:
    """Quadrant name of a target in the character's heading frame, e.g. ``front_left_top``: top is at or above
    the shoulders (``body.SHOULDER_HEIGHT``), bottom below them (``quadrant_height`` says it in words)."""
    x, y, z = np.asarray(target, float)
    fb = side(target)
    lr = "left" if y >= 0 else "right"
    tb = "top" if z >= shoulder_height else "bottom"
    return f"{fb}_{lr}_{tb}"


def quadrant_height(target: np.ndarray, shoulder_height: float = SHOULDER_HEIGHT) -> str:
    """Why ``quadrant`` calls a target top or bottom, for people: "z 1.30 m < shoulders 1.37 m"."""
    z = float(np.asarray(target, float)[2])
    return f"z {z:.2f} m {'>=' if z >= shoulder_height else '<'} shoulders {shoulder_height:.2f} m"
