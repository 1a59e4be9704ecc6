"""A run that starts from a trained policy (``train.init_policy``): its actor (its action std too where the std is
learnt; a fixed one is the experiment's ``ppo.init_std``) and observation statistics (frozen by default, so that
the policy's inputs mean what they meant: ``train.init_normalizer``), with
what the new experiment observes and the policy did not (a new observation, such as the target's withdrawal)
coming in at zero weight, so that the first iteration acts exactly as the policy did.

The critic and the discriminator start fresh: a policy file holds neither. The policy's training targets stay
training targets of the new run (evaluation refuses them as held out), and the run's record says where it
started (the policy's file hash and samples).
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
import torch

from deixis.errors import DeixisError
from deixis.rl.policy import load_policy, policy_path


def column_map(old_layout: dict[str, list[int]], new_layout: dict[str, slice], where: str) -> tuple[np.ndarray,
                                                                                                    np.ndarray]:
    """(old columns, new columns): where each of the policy's observation features sits in the new experiment's
    observation. Every feature the policy observed must be observed, at the same width; new ones may be added."""
    old_cols, new_cols = [], []
    for name, (start, stop) in old_layout.items():
        if name not in new_layout:
            raise DeixisError(f"{where}: the policy observes {name!r}, which this experiment does not; start from a "
                              "policy whose observations this experiment has (or add them to sim.observation)")
        new = new_layout[name]
        if new.stop - new.start != stop - start:
            raise DeixisError(f"{where}: the policy's {name!r} is {stop - start} wide, this experiment's "
                              f"{new.stop - new.start}; they must be the same feature")
        old_cols.extend(range(start, stop))
        new_cols.extend(range(new.start, new.stop))
    return np.array(old_cols, dtype=int), np.array(new_cols, dtype=int)


def warm_start(ppo, layout: dict[str, slice], source: str, init_normalizer: str = "freeze") -> dict[str, Any]:
    """Load policy ``source`` (a path or a bundled name) into ``ppo``'s actor and observation normaliser (in place),
    the normaliser frozen or going on updating (``init_normalizer``, ``train.init_normalizer``). Returns what the
    run's record keeps: the policy's name, file hash, samples and training targets."""
    where = f"train.init_policy {source}"
    first = "mean_net.0.weight"  # the layer that reads the observation: its width may differ
    policy = load_policy(source)
    state = policy.actor.state_dict()
    actor = ppo.actor.state_dict()
    shapes = {k: tuple(v.shape) for k, v in state.items() if k != first}
    if shapes != {k: tuple(v.shape) for k, v in actor.items() if k != first}:
        raise DeixisError(f"{where}: its network ({_layers(policy.actor)}) is not this experiment's "
                          f"({_layers(ppo.actor)}); set ppo.actor_hidden and ppo.activation to the policy's")
    if [type(m) for m in policy.actor.mean_net] != [type(m) for m in ppo.actor.mean_net]:
        raise DeixisError(f"{where}: its activation ({_layers(policy.actor)}) is not this experiment's "
                          f"({_layers(ppo.actor)}); set ppo.activation to the policy's")
    old_cols, new_cols = column_map(policy.meta["obs_layout"], layout, where)
    weights = torch.zeros_like(actor[first])  # a feature the policy did not see starts at weight 0
    weights[:, torch.as_tensor(new_cols)] = state[first][:, torch.as_tensor(old_cols)]
    # A fixed action std is a setting of the experiment (ppo.init_std), not something the policy learnt.
    log_std = state["log_std"] if ppo.config.learn_std else actor["log_std"]
    ppo.actor.load_state_dict({**state, first: weights, "log_std": log_std})
    norm = ppo.obs_normalizer
    mean, var = np.zeros(norm.size), np.ones(norm.size)
    mean[new_cols], var[new_cols] = policy.normalizer.mean[old_cols], policy.normalizer.var[old_cols]
    norm.mean, norm.var = mean, var
    # Frozen (train.init_normalizer "freeze"): the statistics stay the policy's, as if past
    # ppo.normalizer_max_samples. "continue": they count as the policy's samples and go on updating. A new
    # feature keeps mean 0 and variance 1 either way: it reads as it is.
    frozen = init_normalizer == "freeze"
    norm.count = max(float(policy.meta.get("samples", 0)), ppo.config.normalizer_max_samples if frozen else 0.0)
    path = policy_path(source)
    return {"policy": source, "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            "samples": int(policy.meta.get("samples", 0)), "experiment": policy.meta.get("experiment"),
            "train_targets": policy.meta.get("train_targets", [])}


def _layers(actor) -> str:
    """An actor's layers in a few words: "512-256 ELU, 28 actions"."""
    linear = [m for m in actor.mean_net if isinstance(m, torch.nn.Linear)]
    activation = next((type(m).__name__ for m in actor.mean_net if not isinstance(m, torch.nn.Linear)), "none")
    return f"{'-'.join(str(m.out_features) for m in linear[:-1])} {activation}, {linear[-1].out_features} actions"
