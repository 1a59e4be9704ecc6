"""One target, one policy: run a policy from rest toward a user-given target, report its precision (and, for a
policy that observes distractors, how legible its gesture is among them), and find the recorded movement
nearest to that target (for a ghost in videos)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deixis.body import HANDS, humanoid
from deixis.errors import DeixisError
from deixis.evaluation.protocol import (Policy, Rollout, apex_index, context_slots, control_steps, policy_rule,
                                        rollout_from_rest)
from deixis.motion.clip import MotionClip
from deixis.pointing import theta_hat
from deixis.sim.goals import side_hands

#: Episode length when the user gives none: the paper's mean single-target movement duration (Table II).
DEFAULT_DURATION_S = 2.4
#: Episode lengths ``--duration`` accepts (s): over the shortest that shows a movement, at most a minute.
DURATION_RANGE_S = (0.2, 60.0)
#: The scene a policy that observes distractors points in when the user names none: 4 distractors 10 degrees
#: from the target as seen from the eye (seed 0), the separation where legibility starts to matter.
DEFAULT_SCENE_SEPARATION_DEG = 10.0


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
    #: the distractors in the policy's view (world, m), None for a policy blind to them; with them, the ``bayes``
    #: observer's (facing) posterior of the target at the gesture's apex, and whether it picks the target
    distractors: list[list[float]] | None = None
    legibility: float | None = None
    observer_picks_target: bool | None = None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


#: Where an object to point at (a target, a distractor) may be: within this many metres of the character...
MAX_OBJECT_DISTANCE_M = 20.0
#: ...and at least this far from its vertical axis (closer is inside the body).
MIN_OBJECT_RADIUS_M = 0.3
#: Two objects closer than this are one: an observer could not tell them apart.
MIN_OBJECT_SEPARATION_M = 0.05


def object_problem(point: np.ndarray) -> str | None:
    """Why ``point`` cannot be an object to point at, or None: not finite, below the floor, inside the
    character, or farther than ``MAX_OBJECT_DISTANCE_M`` (millimetres given as metres)."""
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        return "is not three finite numbers"
    if point[2] < 0:
        return "is below the floor (z is the height above it, in metres)"
    if np.linalg.norm(point[:2]) < MIN_OBJECT_RADIUS_M:
        return f"is inside the character; give a point at least {MIN_OBJECT_RADIUS_M:g} m away from it"
    if np.linalg.norm(point) > MAX_OBJECT_DISTANCE_M:
        return f"is over {MAX_OBJECT_DISTANCE_M:g} m away: positions are in metres, not millimetres"
    return None


def parse_target(values: list[float]) -> np.ndarray:
    target = np.asarray(values, float)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise DeixisError("--target needs three finite numbers X Y Z in metres (x forward, y left, z up)")
    problem = object_problem(target)
    if problem:
        raise DeixisError(f"--target {' '.join(f'{v:g}' for v in target)} {problem}")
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


def parse_distractors(values: list[list[float]] | None, policy: Policy, target: np.ndarray, hand: str
                      ) -> np.ndarray | None:
    """The distractors (k, 3) ``policy`` points among: the given ones, else for a policy that observes distractors
    the default scene around ``target``; None for a policy blind to them (refused if some are given)."""
    from deixis.context import DEFAULT_DISTRACTORS, make_scene

    slots = context_slots(policy)
    if values:
        if slots == 0:
            raise DeixisError(f"policy {policy.name!r} does not observe distractors (it trained without them); "
                              "drop --distractor, or use a policy trained with sim.context.context_objects, e.g. context")
        objects = np.asarray(values, float)
        if not np.all(np.isfinite(objects)):
            raise DeixisError("--distractor needs three finite numbers X Y Z in metres")
        for obj in objects:
            where = f"--distractor {' '.join(f'{v:g}' for v in obj)}"
            problem = object_problem(obj)
            if problem:
                raise DeixisError(f"{where} {problem}")
            if np.linalg.norm(obj - target) < MIN_OBJECT_SEPARATION_M:
                raise DeixisError(f"{where} is on the target (within {MIN_OBJECT_SEPARATION_M * 100:g} cm); place it "
                                  "apart")
        if len(objects) > slots:
            raise DeixisError(f"policy {policy.name!r} observes at most {slots} distractors, got {len(objects)}")
        return objects
    if slots == 0:
        return None
    return make_scene(target, DEFAULT_SCENE_SEPARATION_DEG, min(DEFAULT_DISTRACTORS, slots), seed=0,
                      hand=hand).distractors


def point(policy: Policy, target: np.ndarray, hand: str, duration: float = DEFAULT_DURATION_S,
          distractors: np.ndarray | None = None) -> tuple[PointResult, Rollout]:
    """Run ``policy`` from rest toward ``target`` (among ``distractors`` (k, 3), for a policy that observes them)."""
    steps = control_steps(duration)
    roll = rollout_from_rest(policy, target[None], [hand], np.array([duration]), np.array([steps]),
                             context=None if distractors is None else distractors[None])
    rewards = roll.rewards[0]
    best = int(np.nanargmax(rewards))
    angle = float(roll.angles[0, best])
    result = PointResult(policy.name, [float(v) for v in target], hand, float(rewards[best]),
                         float(np.degrees(angle)), float(theta_hat(angle)), best * roll.dt, bool(roll.fell[0]),
                         policy_rule(policy))
    if distractors is not None:
        result.distractors = np.asarray(distractors, float).tolist()
        result.legibility, result.observer_picks_target = apex_legibility(roll, target, hand, distractors)
    return result, roll


def apex_legibility(roll: Rollout, target: np.ndarray, hand: str, distractors: np.ndarray) -> tuple[float, bool]:
    """The ``bayes`` observer's (facing) posterior of the target among target + distractors at the gesture's
    apex (the step the fingertip is farthest from where it started), and whether that is its choice."""
    from deixis.observer import choice, observe

    h = humanoid()
    q = roll.qpos[0]
    every = h.fk(q[:, 0:3], q[:, 3:7], q[:, 7:])
    i = apex_index(every.site_pos[:, h.site(f"{hand}_fingertip")])
    posterior = observe(every[i : i + 1], hand, np.vstack([target[None], distractors]), "bayes")
    return float(posterior[0, 0]), bool(choice(posterior)[0] == 0)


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
