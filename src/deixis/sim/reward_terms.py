"""The reward as one list of named, weighted terms, built once from a ``SimConfig``: r = sum_k w_k g_k r_k
(the weights are ``sim.reward``'s fields).

Each ``RewardTerm`` names what it weighs, its weight, the info key of its unweighted value r_k (what the
env reports each step) and its gate g_k (0 or 1 per env). In summing order:

  ``tracking``   ``w_tracking`` x r_I, DeepMimic's imitation reward against the episode's clip (deepmimic: every
                 episode with a reference; amp: only those that point at their clip's own target);
  ``task``       ``w_task`` x r_G, the pointing reward (task mode: weight 1), from the task's onset on;
  ``precision``  ``w_precision`` x the precision term, from the onset on;
  ``legibility`` ``w_legibility`` x the observer's posterior of the target among the distractors, from the onset;
  ``tempo``      ``w_tempo`` x the tempo term (the pointing angle on a minimum-jerk schedule), through the
                 requested rise of a stroke that began in the episode;
  ``hold``       ``w_hold`` x on target and still (the pointing wrist's speed, or the ray's rate of turn),
                 while the task pays (D42, D48);
  ``rest``       ``w_rest`` (default ``w_task`` + ``w_precision``) x the return to rest, once the target is withdrawn;
  ``style``      ``w_style`` x the discriminator's style reward (amp mode): the trainer supplies its value at
                 update time, so the env's reward holds every term but this one.

A term of weight 0 adds nothing and is not computed where it needs work of its own (precision, tempo,
hold, tracking in amp).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deixis.sim.config import SimConfig

#: Gates: "onset" pays from the task's onset on and not after the target's withdrawal; "withdrawn" only after it;
#: "stroke" through the requested rise (a policy that observes its tempo).
GATES = ("onset", "withdrawn", "stroke")


@dataclass(frozen=True)
class RewardTerm:
    name: str
    weight: float
    value: str  # the info key of the unweighted value (env.step's info; the trainer's log for style)
    gate: str | None = None  # one of GATES, or None: always paid
    by_trainer: bool = False  # the value is known only at update time (the discriminator's style reward)


def reward_terms(config: SimConfig) -> tuple[RewardTerm, ...]:
    """The reward's terms under ``config``, in summing order (the order fixes the floating-point sum)."""
    c = config
    terms = []
    if c.mode != "task":
        terms.append(RewardTerm("tracking", c.tracking_weight, "reward_imitation"))
    terms += [RewardTerm("task", 1.0 if c.mode == "task" else c.reward.w_task, "reward_pointing", "onset"),
              RewardTerm("precision", c.reward.w_precision, "reward_precision", "onset"),
              RewardTerm("legibility", c.reward.w_legibility, "reward_legibility", "onset")]
    if c.observation.observe_tempo:
        terms.append(RewardTerm("tempo", c.reward.w_tempo, "reward_tempo", "stroke"))
    terms.append(RewardTerm("hold", c.reward.w_hold, "reward_hold", "onset"))
    if c.observation.observe_withdrawal:
        terms.append(RewardTerm("rest", c.rest_weight, "reward_rest", "withdrawn"))
    if c.mode == "amp":
        terms.append(RewardTerm("style", c.reward.w_style, "reward_style", by_trainer=True))
    return tuple(terms)


def weighted_terms(terms: tuple[RewardTerm, ...], values: dict[str, np.ndarray],
                   gates: dict[str, np.ndarray | float]) -> dict[str, np.ndarray]:
    """Each paid term's share w_k g_k r_k of the reward, by name, in summing order: the terms of weight > 0 whose
    value is in ``values`` (keyed by ``RewardTerm.value``); ``gates`` maps each gate to 0 / 1 per env."""
    shares = {}
    for term in terms:
        if term.weight > 0 and term.value in values:
            value = values[term.value]
            shares[term.name] = term.weight * (value if term.gate is None else gates[term.gate] * value)
    return shares


def total(shares: dict[str, np.ndarray], n: int) -> np.ndarray:
    """The sum of the shares in their order (zeros when none is paid)."""
    out = None
    for share in shares.values():
        out = share if out is None else out + share
    return np.zeros(n) if out is None else out


def style_term(terms: tuple[RewardTerm, ...]) -> RewardTerm | None:
    """The term whose value the trainer supplies (amp mode's style), if any."""
    return next((t for t in terms if t.by_trainer), None)


__all__ = ["GATES", "RewardTerm", "reward_terms", "style_term", "total", "weighted_terms"]
