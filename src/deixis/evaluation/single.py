"""One target, one policy: run a policy from rest toward a user-given target, report its precision, and
find the recorded movement nearest to that target (for a ghost in videos)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deixis.body import HANDS
from deixis.errors import DeixisError
from deixis.evaluation.protocol import Policy, Rollout, control_steps, policy_rule, rollout_from_rest
from deixis.motion.clip import MotionClip
from deixis.pointing import theta_hat
from deixis.sim.goals import side_hands

#: Episode length when the user gives none: the paper's mean single-target movement duration (Table II).
DEFAULT_DURATION_S = 2.4
#: Episode lengths ``--duration`` accepts (s): over the shortest that shows a movement, at most a minute.
DURATION_RANGE_S = (0.2, 60.0)


@dataclass
class PointResult:
    policy: str
    target: list[float]
    hand: str
    r_max: float
    angle_deg_at_best: float
    theta_hat_at_best: float
    time_of_best_s: float
    fell: bool
    #: the rule of ``angle_deg_at_best`` (and of the reward): the policy's own (``pointing.RULES``)
    pointing_rule: str = "forearm"

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def parse_target(values: list[float]) -> np.ndarray:
    target = np.asarray(values, float)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise DeixisError("--target needs three finite numbers X Y Z in metres (x forward, y left, z up)")
    if np.linalg.norm(target[:2]) < 0.3:
        raise DeixisError(f"--target {values} is inside the character; give a point at least 0.3 m away from it")
    if np.linalg.norm(target) > 20:
        raise DeixisError(f"--target {values} is over 20 m away: targets are in metres, not millimetres")
    return target


def parse_duration(value: float | None) -> float:
    """``--duration`` in seconds (None: the default), refused outside ``DURATION_RANGE_S``."""
    if value is None:
        return DEFAULT_DURATION_S
    low, high = DURATION_RANGE_S
    if not low < value <= high:
        raise DeixisError(f"--duration must be over {low:g} s and at most {high:g} s, got {value:g}")
    return float(value)


def default_hand(target: np.ndarray) -> str:
    """The hand on the target's side (the character's left is +y): the rule training's ``side`` hands follow."""
    return HANDS[int(side_hands(np.asarray(target, float)[None])[0])]


def point(policy: Policy, target: np.ndarray, hand: str, duration: float = DEFAULT_DURATION_S) -> tuple[PointResult, Rollout]:
    steps = control_steps(duration)
    roll = rollout_from_rest(policy, target[None], [hand], np.array([duration]), np.array([steps]))
    rewards = roll.rewards[0]
    best = int(np.nanargmax(rewards))
    angle = float(roll.angles[0, best])
    result = PointResult(policy.name, [float(v) for v in target], hand, float(rewards[best]),
                         float(np.degrees(angle)), float(theta_hat(angle)), best * roll.dt, bool(roll.fell[0]),
                         policy_rule(policy))
    return result, roll


def nearest_recorded_movement(target: np.ndarray, hand: str, dataset=None) -> MotionClip | None:
    """The dataset's movement with the same hand whose target is nearest to ``target`` (None if no dataset)."""
    from deixis.default_data import open_dataset

    ds = open_dataset(dataset)
    best, best_dist = None, np.inf
    for ref in ds.movements():
        if ds.task(ref.take) != "single" or ds.movement(ref).hand != hand:
            continue
        dist = float(np.linalg.norm(ds.movement_target(ref).position - target))
        if dist < best_dist:
            best, best_dist = ref, dist
    return None if best is None else ds.movement_clip(best, phase="full")
