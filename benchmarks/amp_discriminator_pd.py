"""Can AMP's discriminator tell plain PD tracking of the references from the references themselves, with and
without the amp-fr experiment's instance noise (``amp.input_noise``)?

Simulated side: every clip of the ``amp-fr`` experiment (selection ``amp_fr``, raising phase, default synthetic
dataset) is PD-tracked from its frame 0 (action = the reference's joint angles one control step ahead,
``env.action_for_pose``, as benchmarks/pd_tracking.py does) in the experiment's AMP env (1/240 s x 8), and the
env's discriminator samples (``info["amp_obs"]``, ``amp_frames`` = 2 frames) of every step up to the clip's end
are kept. Reference side: ``AMPReferenceSampler`` samples of the same clips, as the trainer draws them.

The clips are split into a training part and a held-out part (every ``--holdout-every``-th clip held out), and
two classifiers are trained on the training clips' samples (reference = 1, PD tracking = 0), each without and
with instance noise (Gaussian, ``input_noise`` x each feature's physical scale, on both sides, fresh per batch,
as ``AMP.update`` adds it):

- the AMP discriminator: ``deixis.rl.amp.AMP`` with the amp-fr config (1024x512, LSGAN + gradient penalty,
  its normaliser and replay buffer), ``--iterations`` calls of ``AMP.update`` (8 steps each);
- a linear classifier: logistic regression on standardised features (torch, full batch, Adam, 500 steps, the
  two classes weighted equally).

Accuracy is balanced ((reference right + PD tracking right) / 2) on the held-out clips' samples, on clean
inputs and on noisy ones (the discriminator's training view); for the discriminator also the mean style reward
it gives the held-out PD tracking (what a perfect imitator would be paid; 1 = looks like reference, 0 = not).
Seeded (``--seed``); one torch thread. About 2 minutes on one core.

    .venv/bin/python benchmarks/amp_discriminator_pd.py [--iterations 50] [--holdout-every 4] [--seed 0]
        [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def pd_tracking_features(clips: list, sim_config) -> list[np.ndarray]:
    """Per clip, (steps, dim) discriminator samples of PD tracking it from frame 0 to the clip's end."""
    from deixis.sim import PointingVecEnv

    n = len(clips)
    env = PointingVecEnv(n, clips, sim_config.with_updates(nthread=1), autoreset=False)
    env.reset(seed=0, options={"clip": list(range(n)), "init": "start"})
    durations = env.reference.durations[env.clip_id]
    alive = np.ones(n, dtype=bool)
    out: list[list[np.ndarray]] = [[] for _ in range(n)]
    fell = np.zeros(n, dtype=bool)
    while alive.any():
        *_, terminated, truncated, info = env.step(env.reference_tracking_action())
        inside = alive & (env.ref_time <= durations + 1e-9)
        for i in np.flatnonzero(inside):
            out[i].append(info["amp_obs"][i])
        fell |= alive & terminated
        alive &= inside & ~(terminated | truncated)
    env.close()
    if fell.any():
        print(f"note: {int(fell.sum())} of {n} PD-tracked clips fell before their end (kept up to the fall)")
    return [np.array(o, dtype=np.float32) for o in out]


def balanced_accuracy(score_ref: np.ndarray, score_sim: np.ndarray, threshold: float = 0.0) -> float:
    return float(0.5 * ((score_ref > threshold).mean() + (score_sim <= threshold).mean()))


class FixedSampler:
    """An ``AMPReferenceSampler`` look-alike over a fixed array of reference samples."""

    def __init__(self, data: np.ndarray):
        self.data = data

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.data[rng.integers(len(self.data), size=n)]


def train_discriminator(exp, dim: int, scale: np.ndarray, ref_train: np.ndarray, sim_train: np.ndarray,
                        noise: float, iterations: int, seed: int):
    import torch

    from deixis.rl.amp import AMP

    torch.manual_seed(seed)
    config = type(exp.amp)(**{**exp.amp.to_dict(), "input_noise": noise})
    amp = AMP(dim, config, scale)
    rng = np.random.default_rng(seed)
    reference = FixedSampler(ref_train)
    log = {}
    for _ in range(iterations):
        log = amp.update(sim_train, reference, rng)
    return amp, log


def discriminator_scores(amp, x: np.ndarray) -> np.ndarray:
    import torch

    with torch.no_grad():
        return amp.logits(torch.as_tensor(amp.normalizer.normalize(x))).numpy()


def train_linear(ref_train: np.ndarray, sim_train: np.ndarray, noise_sd: np.ndarray | None, seed: int,
                 steps: int = 500):
    """Logistic regression on standardised features, the two classes weighted equally; noise (if any) drawn
    afresh every step, as the discriminator's."""
    import torch

    from deixis.rl.amp import with_instance_noise

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    x = np.concatenate([ref_train, sim_train])
    y = torch.as_tensor(np.concatenate([np.ones(len(ref_train)), np.zeros(len(sim_train))]), dtype=torch.float32)
    w = torch.as_tensor(np.concatenate([np.full(len(ref_train), 0.5 / len(ref_train)),
                                        np.full(len(sim_train), 0.5 / len(sim_train))]), dtype=torch.float32)
    mean, std = x.mean(0), x.std(0) + 1e-3
    if noise_sd is not None:  # standardise with the noisy inputs' spread
        std = np.sqrt(x.var(0) + noise_sd ** 2) + 1e-3
    lin = torch.nn.Linear(x.shape[1], 1)
    opt = torch.optim.Adam(lin.parameters(), lr=1e-2)
    for _ in range(steps):
        xb = x if noise_sd is None else with_instance_noise(x, noise_sd, rng)
        logits = lin(torch.as_tensor((xb - mean) / std, dtype=torch.float32)).squeeze(-1)
        loss = torch.nn.functional.binary_cross_entropy_with_logits(logits, y, weight=w, reduction="sum")
        opt.zero_grad()
        loss.backward()
        opt.step()

    def score(z: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return lin(torch.as_tensor((z - mean) / std, dtype=torch.float32)).squeeze(-1).numpy()

    return score


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=50,
                        help="AMP.update calls per discriminator (amp-fr: 8 steps of 512 + 512 samples each)")
    parser.add_argument("--holdout-every", type=int, default=4, help="hold out every k-th clip (default 4)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "amp_discriminator_pd.json"),
                        help="JSON result file (default: benchmarks/results/amp_discriminator_pd.json)")
    args = parser.parse_args()

    import torch

    torch.set_num_threads(1)
    from deixis.experiments import load_experiment
    from deixis.rl.amp import with_instance_noise
    from deixis.sim import AMPReferenceSampler
    from deixis.training.trainer import reference_clips

    start = time.perf_counter()
    exp = load_experiment("amp-fr")
    clips = reference_clips(exp.data)
    control_dt = exp.sim.physics.timestep * exp.sim.physics.substeps
    sim = pd_tracking_features(clips, exp.sim)
    held = [i for i in range(len(clips)) if i % args.holdout_every == args.holdout_every - 1]
    train = [i for i in range(len(clips)) if i not in held]
    rng = np.random.default_rng(args.seed)

    def reference_samples(ids: list[int], n: int) -> np.ndarray:
        sampler = AMPReferenceSampler([clips[i] for i in ids], control_dt, exp.sim.amp.amp_frames)
        return sampler.sample(n, rng).astype(np.float32)

    sim_train = np.concatenate([sim[i] for i in train])
    sim_test = np.concatenate([sim[i] for i in held])
    ref_train = reference_samples(train, 20_000)
    ref_test = reference_samples(held, len(sim_test))
    scale = AMPReferenceSampler(clips[:1], control_dt, exp.sim.amp.amp_frames).feature_scale
    dim = sim_train.shape[1]
    noise = exp.amp.input_noise

    rows = []
    for level in (0.0, noise):
        sd = (level * scale).astype(np.float32)
        eval_rng = np.random.default_rng(args.seed + 1)
        ref_noisy = with_instance_noise(ref_test, sd, eval_rng)
        sim_noisy = with_instance_noise(sim_test, sd, eval_rng)

        amp, log = train_discriminator(exp, dim, scale, ref_train, sim_train, level, args.iterations, args.seed)
        d_ref, d_sim = discriminator_scores(amp, ref_test), discriminator_scores(amp, sim_test)
        d_ref_n, d_sim_n = discriminator_scores(amp, ref_noisy), discriminator_scores(amp, sim_noisy)
        style = amp.style_reward(sim_test)
        rows.append({"classifier": "AMP discriminator", "input_noise": level,
                     "held_out_accuracy_clean": round(balanced_accuracy(d_ref, d_sim), 4),
                     "held_out_accuracy_noisy": round(balanced_accuracy(d_ref_n, d_sim_n), 4) if level else None,
                     "last_training_batch_accuracy": round(log["disc_accuracy"], 4),
                     "held_out_pd_style_reward": round(float(style.mean()), 4),
                     "held_out_reference_style_reward": round(float(amp.style_reward(ref_test).mean()), 4)})

        score = train_linear(ref_train, sim_train, sd if level else None, args.seed)
        rows.append({"classifier": "linear (logistic regression)", "input_noise": level,
                     "held_out_accuracy_clean": round(balanced_accuracy(score(ref_test), score(sim_test)), 4),
                     "held_out_accuracy_noisy":
                         round(balanced_accuracy(score(ref_noisy), score(sim_noisy)), 4) if level else None,
                     "last_training_batch_accuracy": None, "held_out_pd_style_reward": None,
                     "held_out_reference_style_reward": None})

    print(f"{len(clips)} amp-fr clips ({len(train)} training, {len(held)} held out); PD-tracking samples "
          f"{len(sim_train)} / {len(sim_test)}, reference samples {len(ref_train)} / {len(ref_test)}")
    print(f"{'classifier':<30} {'noise':>5} {'held-out acc.':>13} {'(noisy in)':>10} {'train batch':>11} "
          f"{'PD style r':>10} {'ref style r':>11}")
    fmt = lambda v, spec: "-" if v is None else format(v, spec)  # noqa: E731
    for r in rows:
        print(f"{r['classifier']:<30} {r['input_noise']:>5.2f} {fmt(r['held_out_accuracy_clean'], '.1%'):>13} "
              f"{fmt(r['held_out_accuracy_noisy'], '.1%'):>10} {fmt(r['last_training_batch_accuracy'], '.1%'):>11} "
              f"{fmt(r['held_out_pd_style_reward'], '.3f'):>10} {fmt(r['held_out_reference_style_reward'], '.3f'):>11}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"experiment": "amp-fr", "selection": exp.data.selection, "clips": len(clips),
            "held_out_clips": held, "discriminator_updates": args.iterations,
            "discriminator_steps": args.iterations * exp.amp.steps_per_iteration,
            "input_noise": noise, "pd_samples": [len(sim_train), len(sim_test)],
            "reference_samples": [len(ref_train), len(ref_test)], "seed": args.seed,
            "seconds": round(time.perf_counter() - start, 1), "cpu_count": os.cpu_count(),
            "machine": platform.machine(), "python": platform.python_version()}
    out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
