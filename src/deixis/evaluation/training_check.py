"""The trainer's deterministic check, periodic and at the end of training (the full protocol, tables and
plots are ``deixis.evaluation.runner``): judge the policy by its mean action, not by the noisy training
rollouts. ``TrainingCheck(exp, clips)`` is the callable that ``deixis train`` hands to the trainer.

Two parts:
  - imitation: every env starts at frame 0 of a reference clip and runs to the clip's end (or a fall);
    mean imitation reward r_I, mean pointing reward r_G and the fall rate;
  - held-out targets (when the dataset has a ``val`` selection): ``deixis.evaluation.protocol.run_policy``,
    the protocol of ``deixis evaluate`` (from the rest pose, to each recorded movement's end): r_max and
    r_mean, mean and sd over episodes (the paper's Table III numbers), and the fall rate;
  - for a policy that observes the target's withdrawal, its retraction toward the same targets: withdrawn
    ``RETRACT_WITHDRAW_S`` after the start, the share of movements whose pointing wrist is within
    ``REST_RADIUS_M`` of rest within ``RETRACT_WITHIN_S`` (issue "Move like a person"'s goal, as
    ``benchmarks/whole_gesture.py`` reads it), and the median closest approach. A retraction comes and goes
    over training while the pointing holds (design D31), so the trainer's best check is chosen on it first;
  - for a policy told its tempo, its landing and hold toward the same targets, asked for ``DEFAULT_RISE_S``:
    the median angle when the asked rise ends, and the median of each movement's largest angle over the
    ``HOLD_CHECK_S`` after it (landing late, short or drifting all raise it; design D42). The best check of
    such a policy is chosen on that, since r_max, read at the best moment, cannot tell a landing on time
    from a creep into the target.

The check looks at ``val``, never at ``test``: whatever is chosen while watching it (settings, checkpoints,
when to stop) is then chosen on validation movements, and ``test`` stays held out for ``deixis evaluate``.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from deixis.dataset.selections import TEST_SPLITS
from deixis.errors import DeixisError
from deixis.evaluation.protocol import (DEFAULT_RISE_S, REST_RADIUS_M, EvalEpisode, Policy, control_steps,
                                        episodes_from_clips, observes_tempo, observes_withdrawal, qpos_clip,
                                        rollout_from_rest, run_policy)
from deixis.experiments import Experiment
from deixis.motion.clip import MotionClip


class TrainedPolicy(Policy, Protocol):
    """What the check needs of a policy (``deixis.rl.policy.Policy``): the protocol's, and its observation
    layout, to drop the env's phase input when the policy was trained without one."""

    obs_layout: dict[str, slice]


def _policy_obs(obs: np.ndarray, env_layout: dict[str, slice], policy: TrainedPolicy) -> np.ndarray:
    """Drop the env's phase input when the policy was trained without one (AMP)."""
    if "phase" in env_layout and "phase" not in policy.obs_layout:
        return np.delete(obs, env_layout["phase"], axis=1)
    return obs


def _run(env, policy: TrainedPolicy, obs: np.ndarray, steps: int) -> dict[str, np.ndarray]:
    """Step until every env has ended once; per-step r_I, r_G (N, steps) and alive masks, and falls (N,)."""
    n = env.num_envs
    alive = np.ones(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    r_imit, r_point, mask = (np.zeros((steps, n)) for _ in range(3))
    for t in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.act(_policy_obs(obs, env.layout, policy)))
        mask[t] = alive
        r_imit[t] = info["reward_imitation"]
        r_point[t] = info["reward_pointing"]
        fell |= alive & np.asarray(info["fell"] | info["physics_failure"])
        alive &= ~(terminated | truncated)
        if not alive.any():
            return {"imitation": r_imit[: t + 1], "pointing": r_point[: t + 1], "mask": mask[: t + 1], "fell": fell}
    return {"imitation": r_imit, "pointing": r_point, "mask": mask, "fell": fell}


def _masked_mean(x: np.ndarray, mask: np.ndarray) -> float:
    return float((x * mask).sum() / max(mask.sum(), 1))


RETRACT_WITHDRAW_S = 1.5  # after the start: the policies' apex comes 0.5-1.3 s after it
RETRACT_WITHIN_S = 1.5


def _from_rest(policy: Policy, eps: list[EvalEpisode], seconds: float, **options):
    """A deterministic rollout of ``seconds`` from rest toward each episode's target with its hand (``options``:
    ``rollout_from_rest``'s, per episode where they are arrays)."""
    n = len(eps)
    return rollout_from_rest(policy, np.stack([ep.target for ep in eps]), [ep.hand for ep in eps],
                             np.full(n, seconds), np.full(n, control_steps(seconds)), **options)


def retraction_check(policy: Policy, heldout: list[MotionClip]) -> dict[str, float]:
    """The share of ``heldout``'s movements (from rest toward each one's target, the target withdrawn
    ``RETRACT_WITHDRAW_S`` in) whose pointing wrist is back within ``REST_RADIUS_M`` of rest within
    ``RETRACT_WITHIN_S`` of the withdrawal, and the median closest approach (m) after it."""
    from deixis.body import wrist_from_rest

    eps = episodes_from_clips(heldout)
    roll = _from_rest(policy, eps, RETRACT_WITHDRAW_S + RETRACT_WITHIN_S,
                      withdraw=np.full(len(eps), RETRACT_WITHDRAW_S))
    after = slice(control_steps(RETRACT_WITHDRAW_S) + 1, None)
    closest = np.array([wrist_from_rest(qpos_clip(roll.qpos[i]).joints[after], ep.hand).min()
                        for i, ep in enumerate(eps)])
    back = (closest <= REST_RADIUS_M) & ~roll.fell
    return {"heldout_retracted": round(float(back.mean()), 4),
            "heldout_rest_distance_m": round(float(np.median(closest)), 4)}


HOLD_CHECK_S = 1.0  # the hold: 1 s after the apex


def hold_check(policy: Policy, heldout: list[MotionClip]) -> dict[str, float]:
    """A policy told its tempo, from rest toward each of ``heldout``'s targets, asked for ``DEFAULT_RISE_S``:
    ``hold_angles`` of its pointing angles (the policy's rule)."""
    roll = _from_rest(policy, episodes_from_clips(heldout), DEFAULT_RISE_S + HOLD_CHECK_S)
    return hold_angles(np.degrees(roll.angles), control_steps(DEFAULT_RISE_S), roll.fell)


def hold_angles(angles_deg: np.ndarray, at_rise: int, fell: np.ndarray) -> dict[str, float]:
    """From pointing angles (N, T+1; degrees, NaN after an episode ended): the median angle at step ``at_rise``
    (the asked rise's end) and the median of each episode's largest angle from that step on (a fall counts as
    180: it ended the hold)."""
    worst = np.nanmax(np.where(np.isnan(angles_deg[:, at_rise:]), -np.inf, angles_deg[:, at_rise:]), axis=1)
    worst = np.where(np.asarray(fell, bool) | ~np.isfinite(worst), 180.0, worst)
    at = angles_deg[:, at_rise]
    return {"heldout_angle_at_rise_deg": round(float(np.median(np.where(np.isnan(at), 180.0, at))), 3),
            "heldout_hold_angle_deg": round(float(np.median(worst)), 3)}


def evaluate_policy(policy: TrainedPolicy, clips: list[MotionClip], exp: Experiment, episodes: int = 16,
                    heldout: list[MotionClip] | None = None) -> dict[str, Any]:
    from deixis.sim import PointingVecEnv

    sim = exp.sim.with_updates(mode="deepmimic", target_jitter=0.0)  # r_I and r_G are read, not the weighted sum
    n = max(1, min(episodes, 64))
    env = PointingVecEnv(n, clips, sim, autoreset=False)
    obs, _ = env.reset(seed=12345, options={"init": "start", "clip": np.arange(n) % len(clips)})
    steps = int(np.ceil(max(c.duration for c in clips) / env.control_dt)) + 1
    run = _run(env, policy, obs, steps)
    env.close()
    result: dict[str, Any] = {
        "eval_imitation_reward": round(_masked_mean(run["imitation"], run["mask"]), 4),
        "eval_pointing_reward": round(_masked_mean(run["pointing"], run["mask"]), 4),
        "eval_fall_rate": round(float(run["fell"].mean()), 4),
        "eval_episodes": n,
    }
    if heldout:  # the same protocol as `deixis evaluate`, to each recorded movement's end
        summary = run_policy(policy, episodes_from_clips(heldout), horizon="full").summary
        result.update({
            "heldout_r_max": [round(summary["r_max"]["mean"], 4), round(summary["r_max"]["sd"], 4)],
            "heldout_r_mean": [round(summary["r_mean"]["mean"], 4), round(summary["r_mean"]["sd"], 4)],
            "heldout_fall_rate": round(summary["fall_rate"]["mean"], 4),
            "heldout_episodes": len(heldout),
        })
        if observes_withdrawal(policy):
            result.update(retraction_check(policy, heldout))
        if observes_tempo(policy):
            result.update(hold_check(policy, heldout))
    return result


VALIDATION_SPLIT = "val"


def validation_clips(exp: Experiment, split: str = VALIDATION_SPLIT) -> list[MotionClip] | None:
    """The experiment dataset's validation movements (None for demo clips or a dataset without the split)."""
    if split in TEST_SPLITS:
        raise DeixisError(f"the trainer's check never looks at the {split} split; validate on 'val' or 'val360' "
                          f"(train.eval_split; {split} stays held out for `deixis evaluate`)")
    if exp.data.source != "dataset":
        return None
    from deixis.default_data import open_dataset

    ds = open_dataset(exp.data.dataset, progress=False)
    return ds.selection_clips(split) if split in ds.selections else None


class TrainingCheck:
    """``evaluate_policy`` of an experiment's reference clips and validation movements, as a callable of the
    policy alone (what ``deixis.training.trainer.Trainer`` takes). The validation clips are loaded on the
    first call and kept; ``split`` is None when the dataset has none (the check then covers imitation only)."""

    def __init__(self, exp: Experiment, clips: list[MotionClip], split: str = VALIDATION_SPLIT):
        self.exp = exp
        self.clips = clips
        self._heldout = validation_clips(exp, split) or []
        self.split = split if self._heldout else None

    def __call__(self, policy: TrainedPolicy) -> dict[str, Any]:
        result = evaluate_policy(policy, self.clips, self.exp, self.exp.train.eval_episodes, self._heldout)
        return {**result, "heldout_split": self.split}
