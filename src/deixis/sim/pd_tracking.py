"""Plain PD tracking of reference clips (no learning): every control step each env gets as action the
reference's joint angles one control step ahead (``PointingVecEnv.reference_tracking_action``), optionally with
seeded Gaussian action noise. Whether the simulated body completes its clips upright, and with what imitation
reward, is the yardstick of a physics setting (benchmarks/pd_tracking.py, benchmarks/physics_candidates.py)."""

from __future__ import annotations

import numpy as np

from deixis.motion.clip import MotionClip
from deixis.sim.config import SimConfig
from deixis.sim.env import PointingVecEnv


def track(clips: list[MotionClip], config: SimConfig, noise: float = 0.0, episodes: int = 1, seed: int = 0,
          init: str = "start") -> dict:
    """Run ``episodes`` PD-tracking episodes of every clip (all in one batch) under ``config``, from frame 0
    (``init="start"``) or from a random frame of the clip in its reference state (``init="rsi"``), to the clip's
    end, with Gaussian action noise of std ``noise`` (normalised action units, seeded by ``seed``). Falls,
    blow-ups, episode lengths and the imitation reward, per episode and per clip."""
    n_clips = len(clips)
    n = n_clips * episodes
    env = PointingVecEnv(n, clips, config, autoreset=False)
    clip_of = np.tile(np.arange(n_clips), episodes)
    env.reset(seed=seed, options={"clip": clip_of, "init": init})
    start_time = env.ref_time.copy()
    survived = np.zeros(n)  # s of the clip each episode ran before it ended
    rng = np.random.default_rng(seed)
    alive = np.ones(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    blown = np.zeros(n, dtype=bool)
    imitation, velocity_term, joint_speed_sq = [], [], []
    for _ in range(10_000):
        action = env.reference_tracking_action()
        if noise:
            action = action + noise * rng.standard_normal(action.shape)
        *_, terminated, truncated, info = env.step(action)
        imitation.append(np.where(alive, info["reward_imitation"], np.nan))
        velocity_term.append(np.where(alive, info["reward_velocity"], np.nan))
        joint_speed_sq.append(np.where(alive[:, None], env.physics.qvel[:, 6:] ** 2, np.nan))
        fell |= alive & info["fell"]
        blown |= alive & info["physics_failure"]
        ended = alive & (terminated | truncated)
        survived[ended] = env.ref_time[ended] - start_time[ended]
        alive &= ~ended
        if not alive.any():
            break
    env.close()
    per_episode = np.nanmean(np.array(imitation), axis=0)  # mean imitation reward over each episode's steps
    per_clip = per_episode.reshape(episodes, n_clips).mean(0)
    failed = fell | blown
    return {"episodes": int(n), "fell": int(fell.sum()), "physics_failures": int(blown.sum()),
            "completed": int((~failed).sum()), "fall_fraction": round(float(failed.mean()), 4),
            "mean_episode_s": round(float(survived.mean()), 3),
            "mean_time_to_fall_s": round(float(survived[failed].mean()), 3) if failed.any() else None,
            "mean_imitation": round(float(per_clip.mean()), 4), "min_imitation": round(float(per_clip.min()), 4),
            # The imitation reward's joint-velocity term and the RMS joint speed (rad/s) over the steps run:
            # torque-saturation chatter shows in both.
            "mean_velocity_term": round(float(np.nanmean(velocity_term)), 4),
            "joint_speed_rms": round(float(np.sqrt(np.nanmean(joint_speed_sq))), 3),
            "failed_clip_index": sorted({int(i) for i in clip_of[failed]}),
            "per_clip_imitation": [round(float(v), 4) for v in per_clip]}
