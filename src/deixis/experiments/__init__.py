"""Named experiment configurations (YAML files beside this module) and their loader with validation.

An experiment has five sections; every key is optional and defaults to the dataclass field of the same name:
``data`` (``DataConfig``: which reference clips), ``sim`` (``deixis.sim.SimConfig``, nested by section: ``mode``,
``physics``, ``episode``, ``reward``, ``goal``, ``context``, ``observation``, ``amp``), ``ppo``
(``deixis.rl.ppo.PPOConfig``), ``amp`` (``deixis.rl.amp.AMPConfig``, used in sim mode ``amp``) and ``train``
(``TrainConfig``: envs, rollout length, sample budget, checkpoints, seed). ``load_experiment("dm32")`` reads a
bundled file; a path to any YAML file works too (the ablations in the repository's ``configs/ablations/``).

A file may start from another with ``base:`` (a bundled name, or a YAML path relative to the file): the base's
sections are deep-merged under the file's own (a list replaces a list), and only ``name`` and ``description`` are
not inherited (the name defaults to the file's). Errors name the file, the bad key and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

import yaml

from deixis.dataset.selections import TEST_SPLITS
from deixis.errors import DeixisError, FormatError, short_repr
from deixis.fileio import load_yaml, yaml_problem
from deixis.limits import check_size
from deixis.ranges import Range, at_least, check_choice, check_layers, check_ranges, check_value
from deixis.rl.amp import AMPConfig
from deixis.rl.ppo import PPOConfig
from deixis.sim.config import SimConfig, migrate

CLIP_SOURCES = ("dataset", "demo")
SECTIONS = ("name", "description", "data", "sim", "ppo", "amp", "train")
ALIASES = {"context-track": "context", "anywhere-aim": "anywhere"}  # the runs the bundled policies came from


@dataclass
class DataConfig:
    source: str = "dataset"         # "dataset": a selection of a dataset folder; "demo": two built-in test clips
    dataset: str | None = None      # dataset folder; None = the default (synthetic) dataset
    selection: str = "dm32"         # named selection whose movement clips are the references


@dataclass
class TrainConfig:
    num_envs: int = 64              # 32 per core on 2 cores
    steps_per_iteration: int = 64   # per env; every iteration starts from freshly reset episodes
    total_samples: int = 3_000_000
    checkpoint_every: int = 10      # iterations
    seed: int = 0
    torch_threads: int = 1          # torch threads while collecting (beside MuJoCo's)
    update_threads: int = 0         # torch threads for the PPO / AMP update, when MuJoCo idles (0 = all CPUs)
    eval_episodes: int = 16         # deterministic evaluation at the end of training
    eval_every: int = 0             # also every this many iterations (0 = only at the end)
    eval_split: str = "val"         # the held-out selection the periodic check looks at (val360 over the whole space)
    # Start from a trained policy (a path or a bundled name): its actor and observation statistics, new
    # observations at weight 0 (deixis.training.warm_start); None = from scratch.
    init_policy: str | None = None
    # The first this many iterations train the critic (and AMP's discriminator) only, the actor held: a warm
    # start's critic and discriminator start fresh, and a random critic's advantages move a trained actor
    # before the value is learnt (D44). 0 = the actor learns from the first iteration.
    critic_warmup_iterations: int = 0
    # A warm start's observation statistics: "freeze" keeps the policy's own (its actions are a function of
    # them, and statistics that go on updating move the policy with no gradient and no trust region: a stage at
    # a lower action noise shrank them by 13 % in 0.5 M samples, D50); "continue" updates them as a run from
    # scratch does, counting the policy's samples (how every warm start before D50 ran).
    init_normalizer: str = "freeze"
    INIT_NORMALIZERS: ClassVar[tuple[str, ...]] = ("freeze", "continue")
    # "left" or "right": that hand's episodes are seen and acted on as the mirror image of the other hand's, so
    # the actor learns one hand from both hands' episodes, and the policy file runs them so (D57). None = each
    # hand as itself.
    mirror_hand: str | None = None
    MIRROR_HANDS: ClassVar[tuple[str, ...]] = ("right", "left")

    # Valid values (deixis.ranges) of the whole-number fields.
    RANGES: ClassVar[dict[str, Range]] = {
        "num_envs": at_least(1), "steps_per_iteration": at_least(1), "total_samples": at_least(1),
        "checkpoint_every": at_least(1), "seed": Range(0, 2**32 - 1, integer=True),
        "torch_threads": Range(1, 256, integer=True), "update_threads": Range(0, 256, integer=True), "eval_episodes": at_least(1), "eval_every": at_least(0),
        "critic_warmup_iterations": at_least(0),
    }

    @property
    def samples_per_iteration(self) -> int:
        return self.num_envs * self.steps_per_iteration

    @property
    def iterations(self) -> int:
        return max(1, math.ceil(self.total_samples / self.samples_per_iteration))


@dataclass
class Experiment:
    name: str
    description: str
    data: DataConfig
    sim: SimConfig
    ppo: PPOConfig
    amp: AMPConfig
    train: TrainConfig

    @property
    def uses_amp(self) -> bool:
        return self.sim.mode == "amp"

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "data": asdict(self.data),
                "sim": self.sim.to_dict(), "ppo": asdict(self.ppo), "amp": asdict(self.amp),
                "train": asdict(self.train)}

    @classmethod
    def from_dict(cls, d: Any, where: str = "config", note_old_keys: bool = True) -> "Experiment":
        """Build and check; ``note_old_keys`` false reads old key names silently (a checkpoint's stored config)."""
        if not isinstance(d, dict):
            raise DeixisError(f"{where}: an experiment must be a mapping with keys {list(SECTIONS)}")
        unknown = sorted(set(d) - set(SECTIONS))
        if unknown:
            raise DeixisError(f"{where}: unknown key {unknown[0]!r}; allowed top-level keys: base, "
                              f"{', '.join(SECTIONS)}")
        for key in ("name", "description"):
            if key in d and not isinstance(d[key], str):
                raise DeixisError(f"{where}: {key} must be a string, got {short_repr(d[key])}")
        data = _section(DataConfig, d, "data", where)
        if data.source not in CLIP_SOURCES:
            raise DeixisError(f"{where}: data.source must be one of {CLIP_SOURCES}, got {short_repr(data.source)}")
        sim_dict = {} if d.get("sim") is None else d["sim"]
        if not isinstance(sim_dict, dict):
            raise DeixisError(f"{where}: section 'sim' must be a mapping")
        try:
            sim = SimConfig.from_dict(sim_dict, note_old_keys=note_old_keys, where=where)
        except DeixisError as err:
            raise DeixisError(f"{where}: {err}") from None
        except TypeError as err:
            raise DeixisError(f"{where}: sim: {err}") from None
        train = _section(TrainConfig, d, "train", where)
        ppo = _section(PPOConfig, d, "ppo", where)
        amp = _section(AMPConfig, d, "amp", where)
        exp = cls(name=d.get("name", "unnamed"), description=d.get("description", ""), data=data, sim=sim,
                  ppo=ppo, amp=amp, train=train)
        exp.check(where)
        return exp

    def check(self, where: str = "config") -> None:
        """Refuse any value outside the ``RANGES`` tables of the sections (run again after command-line
        overrides such as --seed; the sim section checks itself when built)."""
        try:
            check_ranges(self.train, TrainConfig.RANGES, "train")
            check_ranges(self.ppo, PPOConfig.RANGES, "ppo")
            check_ranges(self.amp, AMPConfig.RANGES, "amp")
            if self.train.eval_split in TEST_SPLITS:
                raise DeixisError(f"train.eval_split is {self.train.eval_split!r}, a test split that only `deixis "
                                  "evaluate` may look at; check training on 'val' or 'val360'")
            for section, config in (("ppo", self.ppo), ("amp", self.amp)):
                check_choice(f"{section}.activation", config.activation, config.ACTIVATIONS)
            check_choice("train.init_normalizer", self.train.init_normalizer, TrainConfig.INIT_NORMALIZERS)
            if self.train.mirror_hand is not None:
                check_choice("train.mirror_hand", self.train.mirror_hand, TrainConfig.MIRROR_HANDS)
            for name, value in (("ppo.actor_hidden", self.ppo.actor_hidden), ("ppo.critic_hidden", self.ppo.critic_hidden),
                                ("amp.hidden", self.amp.hidden)):
                check_layers(name, value)
            self.check_sizes()
        except DeixisError as err:
            raise DeixisError(f"{where}: {err}") from None


    def check_sizes(self) -> None:
        """The sizes the config implies (environments, samples, network parameters) within ``deixis.limits``."""
        t = self.train
        check_size("environments", t.num_envs, "train.num_envs")
        check_size("samples", t.num_envs * t.steps_per_iteration, "train.num_envs x train.steps_per_iteration")
        check_size("samples", t.num_envs * self.amp.steps_per_iteration, "train.num_envs x amp.steps_per_iteration")
        for name in ("ppo.minibatch_size", "amp.batch_size", "amp.replay_size"):
            section, key = name.split(".")
            check_size("samples", getattr(getattr(self, section), key), name)
        for name, hidden in (("ppo.actor_hidden", self.ppo.actor_hidden), ("ppo.critic_hidden", self.ppo.critic_hidden),
                             ("amp.hidden", self.amp.hidden)):
            check_size("network parameters", _parameters(hidden), name)


def _parameters(hidden: list[int], inputs: int = 256, outputs: int = 28) -> int:
    """About how many weights a network of these hidden layers has (observations are about 200 wide)."""
    sizes = [inputs, *hidden, outputs]
    return sum((a + 1) * b for a, b in zip(sizes, sizes[1:]))


def _section(cls: type, d: dict, key: str, where: str):
    """Build dataclass ``cls`` from ``d[key]``, checking key names and value types against the defaults."""
    values = {} if d.get(key) is None else d[key]
    if not isinstance(values, dict):
        raise DeixisError(f"{where}: section {key!r} must be a mapping")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    defaults = cls()
    ranges: dict[str, Range] = getattr(cls, "RANGES", {})
    for name, value in values.items():
        if name not in fields:
            raise DeixisError(f"{where}: unknown key {key}.{name}; allowed: {', '.join(fields)}")
        if name in ranges:  # type, finiteness and range in one check
            try:
                check_value(f"{key}.{name}", value, ranges[name])
            except DeixisError as err:
                raise DeixisError(f"{where}: {err}") from None
        else:
            _check_type(f"{key}.{name}", value, getattr(defaults, name), where)
    coerced = {n: int(v) if type(getattr(defaults, n)) is int and v is not None else v for n, v in values.items()}
    return cls(**coerced)


def _check_type(name: str, value: Any, default: Any, where: str) -> None:
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool) or (isinstance(value, float) and value.is_integer())
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif isinstance(default, list):
        ok = isinstance(value, list) and all(isinstance(v, int) and v > 0 for v in value)
    elif isinstance(default, str):
        ok = isinstance(value, str)
    elif default is None and name.endswith("desired_kl"):
        ok = value is None or isinstance(value, (int, float)) and not isinstance(value, bool)
    else:
        ok = value is None or isinstance(value, str)
    if not ok:
        raise DeixisError(f"{where}: {name} must be like {default!r} ({type(default).__name__}), got {short_repr(value)}")


def experiment_names() -> list[str]:
    """The bundled experiments, by name (aliases, ``ALIASES``, not included)."""
    return sorted(p.name[:-5] for p in resources.files(__name__).iterdir() if p.name.endswith(".yaml"))


@dataclass(frozen=True)
class _Source:
    """One experiment file: how errors call it, the name it gives, and its text's location."""
    where: str
    name: str
    path: Path


def _source(name_or_path: str | Path, folder: Path | None = None, where: str = "") -> _Source:
    """A bundled name (``_`` and ``-`` alike, aliases too) or a YAML path (relative to ``folder`` if given)."""
    text_name = str(name_or_path)
    path = Path(text_name)
    if path.suffix in (".yaml", ".yml") or (folder is None and path.exists()):
        path = folder / path if folder is not None else path
        if not path.is_file():
            raise DeixisError(f"{where}experiment file {path} does not exist")
        return _Source(str(path), path.stem, path)
    key = text_name.lower().replace("_", "-")
    file = ALIASES.get(key, key)
    if file not in experiment_names():
        hint = Path("configs", "ablations", f"{key}.yaml")
        raise DeixisError(f"{where}unknown experiment {text_name!r}; " + (
            f"it is an ablation: give its path, {hint}" if hint.is_file() else
            f"bundled: {', '.join(experiment_names())} (or give a path to a YAML file)"))
    return _Source(f"experiment {key}", key, Path(str(resources.files(__name__).joinpath(f"{file}.yaml"))))


def _read(source: _Source) -> Any:
    try:
        text = source.path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise FormatError(source.where, f"cannot be read as a YAML text file "
                                        f"({getattr(err, 'strerror', None) or err})") from None
    try:
        return load_yaml(text)  # a key given twice is refused, not silently the last
    except yaml.YAMLError as err:
        raise FormatError(source.where, yaml_problem(err)) from None


def _merged(base: dict, over: dict) -> dict:
    """``over`` deep-merged onto ``base``: mappings merge key by key, an empty section (``ppo:``) changes
    nothing, anything else replaces."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(out.get(key), dict) and (value is None or isinstance(value, dict)):
            out[key] = _merged(out[key], value or {})
        else:
            out[key] = value
    return out


def _resolved(source: _Source, chain: tuple[_Source, ...] = ()) -> dict:
    """The file's mapping with its ``base:`` chain merged in; every base is checked as an experiment of its own."""
    if any(s.path.resolve() == source.path.resolve() for s in chain):
        names = " -> ".join(s.name for s in (*chain, source))
        raise DeixisError(f"{chain[0].where}: base cycle {names}; remove one of these base: keys")
    d = _read(source)
    if not isinstance(d, dict) or "base" not in d:
        return _renamed(d, None, source.where)
    d = dict(d)
    base_name = d.pop("base")
    if not isinstance(base_name, str) or not base_name:
        raise DeixisError(f"{source.where}: base must be a bundled experiment's name or a YAML path relative to "
                          f"this file, got {base_name!r}")
    base = _source(base_name, source.path.parent, f"{source.where}: base: ")
    base_dict = _resolved(base, (*chain, source))
    Experiment.from_dict(base_dict, base.where)  # a bad base is named as itself, not as this file
    inherited = {k: v for k, v in base_dict.items() if k not in ("name", "description")}
    return _merged(inherited, _renamed(d, base_dict, source.where))


def _renamed(d: Any, base: dict | None, where: str) -> Any:
    """The file's own sim keys under today's names (with a note for each old one), read in the mode the file or
    its base sets, before the base is merged in (an old key must override its base's new one)."""
    if not isinstance(d, dict) or not isinstance(d.get("sim"), dict):
        return d
    base_sim = (base or {}).get("sim") or {}
    return {**d, "sim": migrate(d["sim"], where=where, mode=base_sim.get("mode"))}


def load_experiment(name_or_path: str | Path) -> Experiment:
    """A bundled experiment by name (``dm32``, ``amp-fr``; ``_`` and ``-`` alike) or a YAML file by path."""
    source = _source(name_or_path)
    exp = Experiment.from_dict(_resolved(source), source.where)
    if exp.name == "unnamed":
        exp.name = source.name
    return exp


__all__ = ["ALIASES", "CLIP_SOURCES", "DataConfig", "Experiment", "TrainConfig", "experiment_names", "load_experiment"]
