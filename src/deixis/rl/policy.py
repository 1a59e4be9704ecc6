"""Policy files: a trained actor, its observation normaliser and what is needed to run it, without the trainer.

A policy file is a small torch file (weights-only loadable): format and version, the actor's layer sizes and
activation, its weights, the normaliser's mean and variance, and the experiment's name, sim config and
observation layout, so that evaluation can build a matching environment. ``load_policy(path).act(obs)``
maps raw observations (N, D) to actions (N, 28) in [-1, 1] (deterministic: the Gaussian's mean, clipped).
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import torch

from deixis.errors import DeixisError, FormatError
from deixis.fileio import atomic_path
from deixis.rl.networks import Actor
from deixis.rl.normalizer import RunningNormalizer

POLICY_FORMAT = "deixis-policy"
POLICY_VERSION = 1
#: The default policy, when it is bundled: it points at targets all around the character, behind it, above its
#: head and at the floor (design D58), where the other bundled policies point only in front or at the recordings'
#: heights. Without it the best held-out r_max picks the default.
DEFAULT_POLICY = "anywhere-sphere"
#: Torch threads of a policy's forward pass (a matrix product's rounding may depend on how it is split).
ACT_THREADS = 1


class HandMirror:
    """Runs one hand's rows as the mirror image of the other hand's (design D57): ``observations`` reflects
    those rows of raw observations (N, D) into the other hand's view, ``actions`` reflects the actor's actions
    for them back. The humanoid is left-right symmetric, so the reflected episode is one the actor knows."""

    def __init__(self, layout: dict[str, slice], hand: str) -> None:
        from deixis.body import HANDS, humanoid
        from deixis.sim.observations import mirror_map

        if hand not in HANDS:
            raise DeixisError(f"the mirrored hand must be one of {', '.join(HANDS)} (or none), got {hand!r}")
        if "hand" not in layout:
            raise DeixisError("it does not observe its pointing hand, so there is no hand to mirror")
        self.hand = hand
        self.column = layout["hand"].start + HANDS.index(hand)  # the hand's one-hot column: 1 in its rows
        self.obs_perm, self.obs_sign = mirror_map(layout)
        self.act_perm, self.act_sign = humanoid().joint_mirror_map

    def rows(self, obs: np.ndarray) -> np.ndarray:
        """Which rows of raw observations (N, D) are the mirrored hand's."""
        return np.asarray(obs)[:, self.column] > 0.5

    def observations(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """A copy of ``obs`` with ``rows`` reflected."""
        out = np.array(obs, dtype=np.float64, copy=True)
        out[rows] = out[rows][:, self.obs_perm] * self.obs_sign
        return out

    def actions(self, actions: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """A copy of ``actions`` (N, 28) with ``rows`` reflected."""
        out = np.array(actions, copy=True)
        out[rows] = out[rows][:, self.act_perm] * self.act_sign
        return out


class Policy:
    """A trained actor with its observation normaliser."""

    def __init__(self, actor: Actor, normalizer: RunningNormalizer, meta: dict[str, Any]):
        self.actor = actor.eval()
        self.normalizer = normalizer
        self.meta = meta
        self.source = ""  # "bundled", or the file it was loaded from
        self._mirror: HandMirror | None = None

    @property
    def name(self) -> str:
        return self.meta.get("experiment", "")

    @property
    def sim_config(self) -> dict[str, Any]:
        return dict(self.meta.get("sim_config", {}))

    @property
    def obs_layout(self) -> dict[str, slice]:
        return {k: slice(a, b) for k, (a, b) in self.meta.get("obs_layout", {}).items()}

    @property
    def obs_size(self) -> int:
        return self.normalizer.size

    @property
    def mirrored_hand(self) -> str | None:
        """The hand whose episodes this policy runs as the mirror image of the other hand's (``meta['mirror']``),
        or None: each hand runs on the actor as trained."""
        return self.meta.get("mirror")

    def mirrored(self, hand: str | None) -> "Policy":
        """A copy of this policy that runs ``hand``'s episodes as the mirror image of the other hand's: its
        observation is reflected (``sim.observations.mirror_map``), the actor acts for the other hand, and the
        action is reflected back (``Humanoid.mirror_joints``). ``None`` runs both hands as trained."""
        meta = {k: v for k, v in self.meta.items() if k != "mirror"}
        mirror = None
        if hand is not None:
            try:
                mirror = HandMirror(self.obs_layout, hand)  # refuses a bad hand, or a policy blind to its hand
            except DeixisError as err:
                raise DeixisError(f"policy {self.name!r}: {err}") from None
            meta["mirror"] = hand
        copy = Policy(self.actor, self.normalizer, meta)
        copy.source, copy._mirror = self.source, mirror
        return copy

    @property
    def mirror(self) -> HandMirror | None:
        """The reflection of the mirrored hand's rows, or None for a policy that runs both hands as trained."""
        if self.mirrored_hand is None:
            return None
        if self._mirror is None:
            self._mirror = HandMirror(self.obs_layout, self.mirrored_hand)
        return self._mirror

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool = True, rng: np.random.Generator | None = None) -> np.ndarray:
        """Actions for raw observations (N, D) or (D,). Stochastic actions add the training noise (std).

        The forward pass always runs on ``ACT_THREADS`` torch threads, whatever the caller set, so that an
        evaluation gives the same digits on a 2-core laptop and a 64-core server."""
        obs = np.asarray(obs, dtype=np.float64)
        single = obs.ndim == 1
        if obs.shape[-1] != self.obs_size:
            raise ValueError(f"policy {self.name!r} expects observations of size {self.obs_size}, got {obs.shape[-1]}")
        obs = np.atleast_2d(obs)
        mirror = self.mirror
        rows = mirror.rows(obs) if mirror is not None else np.zeros(len(obs), bool)
        if rows.any():
            obs = mirror.observations(obs, rows)
        threads = torch.get_num_threads()
        torch.set_num_threads(ACT_THREADS)
        try:
            mean = self.actor(torch.as_tensor(self.normalizer.normalize(obs))).numpy()
        finally:
            torch.set_num_threads(threads)
        if not deterministic:
            rng = rng or np.random.default_rng()
            mean = mean + rng.normal(size=mean.shape) * self.actor.log_std.exp().numpy()
        if rows.any():
            mean = mirror.actions(mean, rows)
        actions = np.clip(mean, -1.0, 1.0)
        return actions[0] if single else actions


def export_policy(path: str | Path, actor: Actor, normalizer: RunningNormalizer, hidden: list[int], activation: str,
                  experiment: str, sim_config: dict[str, Any], obs_layout: dict[str, slice], **extra: Any) -> None:
    """Write a policy file (atomically)."""
    state = {
        "format": POLICY_FORMAT, "version": POLICY_VERSION,
        "obs_size": int(normalizer.size), "act_size": int(actor.log_std.numel()),
        "hidden": [int(h) for h in hidden], "activation": activation,
        "actor": {k: v.detach().clone() for k, v in actor.state_dict().items()},
        "obs_mean": torch.as_tensor(normalizer.mean), "obs_var": torch.as_tensor(normalizer.var),
        "obs_clip": float(normalizer.clip), "obs_eps": float(normalizer.eps),
        "meta": {"experiment": experiment, "sim_config": _plain(sim_config),
                 "obs_layout": {k: [s.start, s.stop] for k, s in obs_layout.items()}, **_plain(extra)},
    }
    with atomic_path(path) as tmp:
        torch.save(state, tmp)


def load_policy(path: str | Path) -> Policy:
    """Load a policy file: a path, or the name of a bundled policy (``dm32``, ``amp-fr``; see ``bundled_policies``)."""
    path = _resolve(path)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:
        raise FormatError(path, f"not a deixis policy file ({_load_problem(err)}); give a policy.pt written by "
                                "`deixis train` or a bundled name") from None
    if not isinstance(state, dict) or state.get("format") != POLICY_FORMAT:
        raise FormatError(path, "not a deixis policy file (train one with `deixis train`, which writes policy.pt)")
    if state.get("version") != POLICY_VERSION:
        raise FormatError(path, f"policy version {state.get('version')} is not supported (reads {POLICY_VERSION})")
    try:
        actor = Actor(state["obs_size"], state["act_size"], state["hidden"], state["activation"])
        try:
            actor.load_state_dict(state["actor"])
        except RuntimeError as err:
            raise FormatError(path, "actor weights do not match the stored layer sizes: "
                                    + " ".join(str(err).split())[:200]) from None
        normalizer = RunningNormalizer(state["obs_size"], clip=state["obs_clip"], eps=state["obs_eps"])
        normalizer.mean = state["obs_mean"].numpy().astype(np.float64)
        normalizer.var = state["obs_var"].numpy().astype(np.float64)
        policy = Policy(actor, normalizer, state["meta"])
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        missing = f"missing {err}" if isinstance(err, KeyError) else type(err).__name__
        raise FormatError(path, f"a damaged deixis policy file ({missing}); train it again with `deixis train`") from None
    if "target_present" in policy.meta.get("obs_layout", {}):
        # the withdrawal cue of early round-three runs read 1 while the target stood; today's reads 1 once it is
        # withdrawn (design D31), so such a policy would see the opposite of what it learnt
        raise FormatError(path, "observes the withdrawal cue of an older deixis (1 while the target stands; it now "
                                "reads 1 once the target is withdrawn, design D31); train it again with `deixis train`")
    policy.source = "bundled" if path.resolve().parent == bundled_folder().resolve() else str(path)
    return policy


def write_mirrored_policy(source: str | Path, hand: str | None, out: str | Path) -> Policy:
    """Copy policy file ``source`` (a path or bundled name) to ``out`` (atomically) with its mirrored hand set
    to ``hand`` (``Policy.mirrored``; None: both hands as trained); the weights are the same tensors. Returns the
    copy as loaded."""
    policy = load_policy(source).mirrored(hand)  # checks the file and the hand first
    state = torch.load(_resolve(source), map_location="cpu", weights_only=True)
    state["meta"] = _plain(policy.meta)
    with atomic_path(Path(out)) as tmp:
        torch.save(state, tmp)
    return load_policy(out)


def _load_problem(err: Exception) -> str:
    """Why ``torch.load(weights_only=True)`` refused a file, in a few words (torch's own message is many lines
    and suggests ``weights_only=False``, which would run any code the file holds: never do that)."""
    import re

    text = re.sub(r"\x1b\[[0-9;]*m", "", str(err))
    if "WeightsUnpickler error:" in text:
        detail = next((line.strip() for line in text.split("WeightsUnpickler error:", 1)[1].splitlines()
                       if line.strip()), "")
        found = re.search(r"GLOBAL (\S+)", detail)
        if found:
            return f"it stores Python objects ({found.group(1)}), not only tensors"
        return "not a torch tensor file" + (f": {detail.rstrip('.')}" if detail else "")
    if isinstance(err, EOFError) or not text.strip():
        return "empty or truncated"
    first = next(line.strip() for line in text.splitlines() if line.strip())
    if "weights_only" in first:
        first = "unreadable"
    return f"not a torch file: {type(err).__name__}: {first[:120]}"


def bundled_folder() -> Path:
    """Where the package keeps its trained policies (``<name>.pt`` with a ``<name>.json`` summary)."""
    return Path(str(resources.files("deixis").joinpath("policies")))


def bundled_policies() -> list[str]:
    """Names of the trained policies shipped with the package."""
    folder = bundled_folder()
    if not folder.is_dir():
        return []
    return sorted(p.name[:-3] for p in folder.iterdir() if p.name.endswith(".pt"))


def bundled_name(name: str | Path) -> str | None:
    """``name`` as a bundled policy's name (case and ``_``/``-`` forgiven), or None if no such policy is bundled."""
    name = str(name).lower().replace("_", "-")
    return name if name in bundled_policies() else None


def bundled_summary_file(name: str) -> Path:
    """The training summary (``summary.json`` of its run) shipped beside bundled policy ``name``."""
    return bundled_folder() / f"{name}.json"


def bundled_seed_spread(name: str) -> dict | None:
    """The spread over seeds of bundled policy ``name``'s recipe (``policies/seed_spread.json``, written by
    ``benchmarks/seed_spread.py``), or None where only the bundled seed was trained."""
    import json

    path = bundled_folder() / "seed_spread.json"
    return json.loads(path.read_text()).get(name) if path.is_file() else None


def default_policy_name() -> str:
    """``DEFAULT_POLICY`` when it is bundled, else the bundled policy with the best held-out r_max in its
    training summary (``policies/<name>.json``)."""
    names = bundled_policies()
    if not names:
        raise DeixisError("no bundled policy is installed; train one with `deixis train dm32` and pass its policy.pt")
    if DEFAULT_POLICY in names:
        return DEFAULT_POLICY

    def heldout_r_max(name: str) -> float:
        try:
            return float(json.loads(bundled_summary_file(name).read_text())["heldout_r_max"][0])
        except (OSError, KeyError, ValueError, TypeError, IndexError):
            return float("-inf")

    return max(names, key=heldout_r_max)


def policy_path(path: str | Path) -> Path:
    """The file that a policy path or bundled name refers to (a clear error when there is none)."""
    return _resolve(path)


def _resolve(path: str | Path) -> Path:
    p = Path(path)
    if p.is_file():
        return p
    name = bundled_name(path)
    if name is not None:
        return bundled_folder() / f"{name}.pt"
    bundled = ", ".join(bundled_policies()) or "none"
    if p.is_dir():
        hint = " (a training run's is policy.pt inside it)" if (p / "policy.pt").is_file() else ""
        raise FormatError(p, f"is a folder, not a policy file; give the .pt file{hint} or a bundled name ({bundled})")
    raise FormatError(p, f"no such policy file (bundled policies: {bundled})")


def _plain(value: Any) -> Any:
    """Config values as plain Python types (weights-only loading accepts nothing else)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
