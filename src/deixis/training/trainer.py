"""The training loop: an experiment's environment, PPO (and AMP), logging, checkpoints, resume and Ctrl-C.

One iteration, in order:
  1. reset every env with a seed derived from (run seed, iteration): a checkpoint then needs no env state,
     and a resumed run continues exactly as if it had never stopped;
  2. collect ``steps_per_iteration`` steps from every env with the stochastic policy;
  3. AMP only: score the rollout's discriminator samples (style reward), add the style term (``w_style`` x
     style, ``deixis.sim.reward_terms``) to the env's sum of the other terms, then train the discriminator on
     those samples and the reference clips;
  4. PPO update; log reward terms (each one's value and weighted share, ``reward_share_<name>``), episode statistics and losses (TensorBoard, progress bar);
  5. every ``checkpoint_every`` iterations, write ``checkpoint.pt`` and ``policy.pt`` atomically.
After each deterministic check on a held-out split whose mean r_max beats every earlier check, the policy is
also written to ``policy_best.pt``: a checkpoint chosen on the validation split, never on a test split
(checks swing by 0.03-0.07 r_max, so the last one is not always the best).
A first Ctrl-C finishes the current iteration, saves and exits; a second one stops at once (the last
checkpoint stays valid). At the end ``summary.json`` is written.

The deterministic check (every ``eval_every`` iterations and at the end) is the ``evaluate`` callable the
trainer is given, ``policy -> dict`` of numbers: ``deixis train`` passes
``deixis.evaluation.training_check.TrainingCheck``. Without one the trainer only trains.
"""

from __future__ import annotations

import json
import os
import signal
import time
from collections import defaultdict
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import torch

from deixis.errors import DeixisError
from deixis.experiments import DataConfig, Experiment
from deixis.fileio import write_text_atomic
from deixis.motion.clip import MotionClip
from deixis.rl.amp import AMP
from deixis.rl.checkpoint import load_checkpoint, save_checkpoint
from deixis.rl.policy import HandMirror, Policy, export_policy
from deixis.rl.ppo import PPO, collect_rollout

CHECKPOINT_FILE = "checkpoint.pt"
POLICY_FILE = "policy.pt"
BEST_POLICY_FILE = "policy_best.pt"
SUMMARY_FILE = "summary.json"
#: Per-step info arrays averaged into the training log.
LOGGED_TERMS = ("reward_pose", "reward_velocity", "reward_end_effector", "reward_com", "reward_imitation",
                "reward_pointing", "pointing_angle", "reward_legibility", "reward_precision")


def reference_clips(data: DataConfig) -> list[MotionClip]:
    """The experiment's reference clips: a dataset selection, or the two built-in demo clips."""
    if data.source == "demo":
        from deixis.sim.demo_clips import pointing_clip

        return [pointing_clip("right"), pointing_clip("left")]
    from deixis.default_data import open_dataset

    clips = open_dataset(data.dataset).selection_clips(data.selection)
    if not clips:
        raise DeixisError(f"selection {data.selection!r} of the dataset has no movements to imitate")
    return clips


def training_record(exp: Experiment, clips: list[MotionClip], command: str | None = None,
                    eval_split: str | None = None) -> dict[str, Any]:
    """What it takes to make this run again: the command, the resolved config, the seed, the dataset (name,
    content hash, generator version, the reference movements), the split the periodic check looked at, and the
    code revision, software versions and CPU (``deixis.provenance``)."""
    from datetime import datetime, timezone

    from deixis.provenance import command_line, environment_record

    if exp.data.source == "dataset":
        from deixis.default_data import open_dataset

        ds = open_dataset(exp.data.dataset, progress=False)
        dataset = {"name": ds.name, "path": str(ds.root), "synthetic": ds.synthetic,
                   "generator": ds.info.get("generator"), "generator_version": ds.info.get("generator_version"),
                   "content_hash": ds.content_hash(), "selection": exp.data.selection}
    else:
        dataset = {"name": "demo clips", "selection": None}
    dataset["movements"] = [f"{c.meta['take']}#{c.meta['movement_index']}" for c in clips
                            if "take" in c.meta and "movement_index" in c.meta]
    return {"record_version": 1, "command": command or command_line(), "seed": exp.train.seed,
            "config": exp.to_dict(), "dataset": dataset, "eval_split": eval_split,
            "environment": environment_record(), "started": datetime.now(timezone.utc).isoformat(timespec="seconds")}


def iteration_seed(seed: int, iteration: int) -> int:
    return int(np.random.SeedSequence([seed, iteration]).generate_state(1)[0])


class StepRecorder:
    """Accumulates per-step info of one rollout into means and episode statistics."""

    def __init__(self) -> None:
        self.sums: dict[str, float] = defaultdict(float)
        self.steps = 0
        self.episodes = 0
        self.falls = 0
        self.lengths: list[int] = []
        self.returns: list[float] = []
        self.amp_obs: list[np.ndarray] = []

    def __call__(self, info: dict, reward: np.ndarray, terminated: np.ndarray, truncated: np.ndarray) -> None:
        n = len(reward)
        self.steps += n
        self.sums["reward_env"] += float(reward.sum())
        shares = [key for key in info if key.startswith("reward_share_")]  # each term's share of the reward
        for key in (*LOGGED_TERMS, *shares):
            if key in info:
                self.sums[key] += float(np.sum(info[key]))
        done = terminated | truncated
        self.episodes += int(done.sum())
        self.falls += int(np.sum(info.get("fell", terminated) & done))
        self.lengths += list(np.asarray(info["episode_length"])[done]) if "episode_length" in info else []
        if "amp_obs" in info:
            self.amp_obs.append(np.asarray(info["amp_obs"], dtype=np.float32))

    def means(self) -> dict[str, float]:
        out = {k: v / max(self.steps, 1) for k, v in self.sums.items()}
        out["episodes"] = float(self.episodes)
        if self.episodes:
            out["fall_rate"] = self.falls / self.episodes
            out["episode_length"] = float(np.mean(self.lengths)) if self.lengths else 0.0
        return out


@dataclass
class Counters:
    iteration: int = 0
    samples: int = 0
    wall_seconds: float = 0.0
    history: list[dict[str, float]] = field(default_factory=list)  # a few numbers per iteration
    evaluations: list[dict[str, Any]] = field(default_factory=list)  # periodic deterministic evaluations


class Trainer:
    """Trains one experiment into ``out_dir`` (checkpoint.pt, policy.pt, tb/, experiment.json, summary.json)."""

    def __init__(self, experiment: Experiment, out_dir: str | Path, clips: list[MotionClip] | None = None,
                 progress: bool = True, tensorboard: bool = True,
                 evaluate: Callable[[Policy], dict[str, Any]] | None = None, record: dict[str, Any] | None = None):
        from deixis.sim import AMPReferenceSampler, PointingVecEnv
        from deixis.sim.reward_terms import style_term

        self.exp = experiment
        self.out = Path(out_dir)
        self.progress = progress
        self.tensorboard = tensorboard
        torch.set_num_threads(experiment.train.torch_threads)
        torch.manual_seed(experiment.train.seed)
        np.random.seed(experiment.train.seed % 2**32)
        self.rng = np.random.default_rng(experiment.train.seed)  # AMP batches
        self.clips = clips if clips is not None else reference_clips(experiment.data)
        t = experiment.train
        self.env = PointingVecEnv(t.num_envs, self.clips, experiment.sim)
        obs_size = self.env.single_observation_space.shape[0]
        act_size = self.env.single_action_space.shape[0]
        self.ppo = PPO(obs_size, act_size, experiment.ppo)
        self._mirror = HandMirror(self.env.layout, t.mirror_hand) if t.mirror_hand else None
        self.amp = self.reference = None
        if experiment.uses_amp:
            self.reference = AMPReferenceSampler(self.clips, self.env.control_dt, experiment.sim.amp.amp_frames,
                                                 experiment.sim.amp.condition_on_target)
            self.amp = AMP(self.reference.dim, experiment.amp, self.reference.feature_scale)
            self.style = style_term(self.env.reward_terms)  # the reward's one term that the env cannot know
        self.counters = Counters()
        self._stop_requested = False
        self._check = evaluate
        # How this run was made (command, config, dataset, code, machine): policy files and the summary carry it.
        self.record = record if record is not None else training_record(experiment, self.clips)

    # ----- state ----------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {"experiment": self.exp.to_dict(), "record": self.record, "counters": asdict(self.counters),
                "ppo": self.ppo.state_dict(),
                "amp": self.amp.state_dict() if self.amp else None,
                "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(),
                        "trainer": self.rng.bit_generator.state}}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state.get("record"):  # the run's first record stays; each resume adds how it was continued
            resumed = {**{k: self.record.get(k) for k in ("command", "environment", "started")},
                       "total_samples": self.exp.train.total_samples}
            self.record = {**state["record"], "resumed": [*state["record"].get("resumed", []), resumed]}
        self.counters = Counters(**state["counters"])
        self.ppo.load_state_dict(state["ppo"])
        if self.amp is not None:
            self.amp.load_state_dict(state["amp"])
        torch.set_rng_state(state["rng"]["torch"])
        np.random.set_state(state["rng"]["numpy"])
        self.rng.bit_generator.state = state["rng"]["trainer"]

    def save(self) -> None:
        save_checkpoint(self.out / CHECKPOINT_FILE, self.state_dict())
        self.export_policy(self.out / POLICY_FILE)

    def export_policy(self, path: str | Path) -> None:
        c = self.exp.ppo
        export_policy(path, self.ppo.actor, self.ppo.obs_normalizer, c.actor_hidden, c.activation, self.exp.name,
                      self.exp.sim.to_dict(), self.env.layout, samples=self.counters.samples,
                      iterations=self.counters.iteration, seed=self.exp.train.seed,
                      wall_seconds=round(self.counters.wall_seconds, 1), train_targets=self._train_targets(),
                      training=self.record, **self._mirror_meta())

    def _mirror_meta(self) -> dict[str, str]:
        """The policy's mirrored hand, for its file and its checks alike: it is checked as its file runs."""
        return {"mirror": self.exp.train.mirror_hand} if self.exp.train.mirror_hand else {}

    def _train_targets(self) -> list[list[float]]:
        """The reference clips' targets: evaluation refuses to call them held out."""
        from deixis.sim.reference import clip_target

        targets = [clip_target(c) for c in self.clips]
        own = [[round(float(v), 6) for v in t] for t in targets if t is not None]
        inherited = self.record.get("init_policy", {}).get("train_targets", [])  # the starting policy's
        return own + [t for t in inherited if t not in own]

    def resume(self) -> None:
        state = load_checkpoint(self.out / CHECKPOINT_FILE)
        # Resolved through Experiment, so that an option added since the run started reads as its default (the
        # behaviour the run had), not as a difference.
        stored = _comparable(Experiment.from_dict(state["experiment"], str(self.out / CHECKPOINT_FILE),
                                                  note_old_keys=False))
        current = _comparable(self.exp)
        if stored != current:
            changed = sorted(k for k in stored if stored[k] != current.get(k))
            raise DeixisError(f"{self.out / CHECKPOINT_FILE} was trained with a different configuration "
                              f"(sections differ: {', '.join(changed)}); resume with the same config and seed, "
                              "or train into a new --out folder")
        self.load_state_dict(state)

    # ----- the loop -------------------------------------------------------------------------------
    def iterate(self) -> dict[str, float]:
        """One training iteration (see the module docstring). Returns its log entries."""
        t, c = self.exp.train, self.counters
        start = time.perf_counter()
        obs, _ = self.env.reset(seed=iteration_seed(t.seed, c.iteration))
        recorder = StepRecorder()
        rollout, _ = collect_rollout(self.env, self.ppo, obs, t.steps_per_iteration, on_step=recorder,
                                     mirror=self._mirror)
        log = recorder.means()
        # The update runs while MuJoCo's threads idle, so it may use every core; the rollout keeps torch to
        # one thread beside MuJoCo's (more threads there fight over the cores and slow both).
        torch.set_num_threads(t.update_threads or os.cpu_count() or 1)
        if self.amp is not None:
            features = np.concatenate(recorder.amp_obs)
            style = self.amp.style_reward(features)
            term = self.style
            rollout.rewards = rollout.rewards + term.weight * torch.as_tensor(
                style.reshape(rollout.rewards.shape), dtype=torch.float32)
            log[term.value] = float(style.mean())
            log[f"reward_share_{term.name}"] = term.weight * log[term.value]
            log.update(self.amp.update(features, self.reference, self.rng))
        log.update(self.ppo.update(rollout, actor_frozen=c.iteration < t.critic_warmup_iterations))
        torch.set_num_threads(t.torch_threads)
        log["reward_total"] = float(rollout.rewards.mean())
        c.iteration += 1
        c.samples += rollout.num_samples
        elapsed = time.perf_counter() - start
        c.wall_seconds += elapsed
        log["samples_per_second"] = rollout.num_samples / elapsed
        c.history.append({k: log[k] for k in ("reward_total", "reward_imitation", "reward_pointing", "fall_rate")
                          if k in log})
        return log

    def train(self, resume: bool = False, max_minutes: float | None = None) -> dict[str, Any]:
        """Run (or continue) the experiment to its sample budget, or until ``max_minutes`` of training (resumed
        time included) have passed. Returns the summary."""
        from tqdm import tqdm

        t = self.exp.train
        if resume:
            self.resume()
        elif (self.out / CHECKPOINT_FILE).exists():
            raise DeixisError(f"{self.out} already holds a run; use --resume to continue it or choose another --out")
        elif t.init_policy:  # a resumed run has it in its checkpoint; a bad one stops before the folder exists
            from deixis.training.warm_start import warm_start

            start = warm_start(self.ppo, self.env.layout, t.init_policy, t.init_normalizer)
            self.record = {**self.record, "init_policy": start}
        self.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(self.out / "experiment.json", json.dumps(self.exp.to_dict(), indent=2))
        writer = self._writer()
        bar = tqdm(total=t.iterations, initial=self.counters.iteration, disable=not self.progress,
                   desc=self.exp.name, unit="it", dynamic_ncols=True)
        interrupted = False
        with self._graceful_interrupt():
            while self.counters.iteration < t.iterations:
                log = self.iterate()
                if self._check is not None and t.eval_every and self.counters.iteration % t.eval_every == 0:
                    evaluation = self.evaluate()
                    if _beats_every_check(evaluation, self.counters.evaluations):
                        self.export_policy(self.out / BEST_POLICY_FILE)
                    self.counters.evaluations.append({"iteration": self.counters.iteration,
                                                      "samples": self.counters.samples,
                                                      "wall_seconds": round(self.counters.wall_seconds, 1),
                                                      **evaluation})
                    log.update({f"eval_{k.removeprefix('eval_')}": v if not isinstance(v, list) else v[0]
                                for k, v in evaluation.items()
                                if not k.endswith(("episodes", "split")) and v is not None})
                self._log(writer, log)
                bar.update(1)
                bar.set_postfix_str(_postfix(log))
                out_of_time = max_minutes is not None and self.counters.wall_seconds >= 60.0 * max_minutes
                stopping = self._stop_requested or out_of_time
                if stopping or self.counters.iteration % t.checkpoint_every == 0 or self.counters.iteration == t.iterations:
                    self.save()
                if stopping:
                    interrupted = self._stop_requested
                    break
        bar.close()
        if writer is not None:
            writer.close()
        if interrupted:
            print(f"deixis: interrupted; saved iteration {self.counters.iteration} to {self.out / CHECKPOINT_FILE}"
                  " (continue with --resume)")
            return {"interrupted": True, "iteration": self.counters.iteration}
        summary = self.summary()
        if self.counters.iteration < t.iterations:
            summary["stopped_by"] = f"time budget of {max_minutes:g} min"
        write_text_atomic(self.out / SUMMARY_FILE, json.dumps(summary, indent=2))
        return summary

    def evaluate(self) -> dict[str, Any]:
        """The deterministic check of the current policy (it must touch no training RNG); {} without one."""
        if self._check is None:
            return {}
        meta = {"experiment": self.exp.name, "sim_config": self.exp.sim.to_dict(),
                "obs_layout": {k: [v.start, v.stop] for k, v in self.env.layout.items()}, **self._mirror_meta()}
        policy = Policy(self.ppo.actor, self.ppo.obs_normalizer, meta)
        try:
            return self._check(policy)
        finally:
            self.ppo.actor.train()

    def summary(self) -> dict[str, Any]:
        result = {"experiment": self.exp.name, "iterations": self.counters.iteration, "samples": self.counters.samples,
                  "wall_seconds": round(self.counters.wall_seconds, 1), "seed": self.exp.train.seed}
        result.update(self.evaluate())
        result["eval_history"] = self.counters.evaluations
        best = _best_check(self.counters.evaluations)
        if best is not None:
            result["best_check"] = {k: best.get(k) for k in ("iteration", "samples", "wall_seconds",
                                                             "heldout_r_max", "heldout_split")}
            for key in ("heldout_retracted", "heldout_hold_angle_deg"):  # what it was chosen on first
                if key in best:
                    result["best_check"][key] = best[key]
        result["training"] = self.record
        return result

    # ----- helpers ---------------------------------------------------------------------------------
    def _writer(self):
        if not self.tensorboard:
            return None
        from torch.utils.tensorboard import SummaryWriter

        return SummaryWriter(str(self.out / "tb"), purge_step=self.counters.samples or None)

    def _log(self, writer, log: dict[str, float]) -> None:
        if writer is None:
            return
        for key, value in log.items():
            group = ("eval" if key.startswith(("eval_", "heldout_")) else "reward" if key.startswith("reward") else "disc" if key.startswith("disc")
                     else "episode" if key in ("episodes", "fall_rate", "episode_length", "pointing_angle")
                     else "perf" if key == "samples_per_second" else "loss")
            writer.add_scalar(f"{group}/{key}", value, self.counters.samples)

    @contextmanager
    def _graceful_interrupt(self) -> Iterator[None]:
        """First Ctrl-C: finish the iteration, save, stop. Second: stop now (KeyboardInterrupt)."""
        def handler(signum, frame):
            if self._stop_requested:
                raise KeyboardInterrupt
            self._stop_requested = True
            print("\ndeixis: Ctrl-C: finishing this iteration and saving (Ctrl-C again to stop at once)")

        try:
            previous = signal.signal(signal.SIGINT, handler)
        except ValueError:  # not the main thread: no handler, a KeyboardInterrupt stops as usual
            yield
            return
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)


def _comparable(exp: Experiment) -> dict[str, Any]:
    """An experiment's dict without what a resumed run may change (budget, evaluation, thread count), and with
    each weight as it acts (``w_tracking`` None reads as its value by mode)."""
    d = exp.to_dict()
    train = {k: v for k, v in d["train"].items() if k not in ("total_samples", "eval_episodes", "eval_every")}
    sim = d["sim"]
    sim["physics"] = {k: v for k, v in sim["physics"].items() if k != "nthread"}  # results do not depend on it
    sim["reward"]["w_tracking"] = exp.sim.tracking_weight
    return {**d, "train": train, "sim": sim}


def _postfix(log: dict[str, float]) -> str:
    parts = [f"{log['samples_per_second']:.0f} samples/s"]
    for key, short in (("reward_imitation", "r_I"), ("reward_style", "r_S"), ("reward_pointing", "r_G"),
                       ("fall_rate", "falls")):
        if key in log:
            parts.append(f"{short} {log[key]:.3f}")
    return " ".join(parts)


def _check_rank(evaluation: dict[str, Any]) -> tuple[float, float, float]:
    """What makes a check better: a retracting policy's share of held-out movements back at rest first (it comes
    and goes over training while the pointing holds, design D31), then a tempo policy's largest angle through
    the hold (lower is better; r_max cannot tell a landing on time from a creep, D42), then the held-out mean
    r_max."""
    return (evaluation.get("heldout_retracted", 0.0), -evaluation.get("heldout_hold_angle_deg", 0.0),
            evaluation["heldout_r_max"][0])


def _best_check(evaluations: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The first check with the highest rank (``_check_rank``), or None without held-out checks."""
    held = [e for e in evaluations if e.get("heldout_r_max")]
    return max(held, key=_check_rank) if held else None


def _beats_every_check(evaluation: dict[str, Any], earlier: list[dict[str, Any]]) -> bool:
    """Whether a check ranks above every earlier one (the first one always does)."""
    if not evaluation.get("heldout_r_max"):
        return False
    best = _best_check(earlier)
    return best is None or _check_rank(evaluation) > _check_rank(best)
