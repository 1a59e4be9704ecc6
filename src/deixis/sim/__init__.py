"""The batched MuJoCo pointing environment: physics, observations, imitation / task rewards, termination,
reference-state initialisation and AMP features.

API (stable):

``PointingVecEnv(num_envs, clips=None, config=None, autoreset=True)`` -- a gymnasium ``VectorEnv``.
  ``clips`` is a plain ``list[MotionClip]`` (reference clips, e.g. ``Dataset.selection_clips("dm16")``);
  ``config`` a ``SimConfig`` or a dict of its ``mode`` and sections (``physics``, ``episode``, ``reward``, ``goal``,
  ``context``, ``observation``, ``amp``). Spaces: ``single_action_space`` Box[-1, 1]^28,
  ``single_observation_space`` Box(D,) float32 (``layout`` names its slices).
  ``reset(seed=None, options=None) -> (obs (N, D), info)``; ``step(actions (N, 28)) -> (obs, reward (N,),
  terminated (N,), truncated (N,), info)``.

  Actions are PD targets: ``target = clip(rest + a * half_width, lo - m, hi + m)`` with ``m = action_widen *
  (hi - lo)`` and half_width half the widened range, so ``a = 0`` is the standing rest pose.
  ``env.action_for_pose(joints)`` inverts the map (PD-tracking a reference).

  Autoreset: gymnasium's SAME_STEP convention (``metadata["autoreset_mode"]``). An env that ends is reset
  inside ``step``; the returned obs row is the new episode's first observation, and ``info["final_obs"]``
  (N, D) holds every env's observation *before* any reset (use it to bootstrap truncated episodes;
  ``info["_final_obs"]`` marks the envs that ended). ``terminated``: a fall (any geom not on a foot touches the
  floor, or the pelvis drops below ``fall_height``) or a physics blow-up (MuJoCo error/warning, NaN, speed over
  ``max_joint_speed``); ``truncated``: the clip's end (deepmimic) or the episode length.

  ``info`` (arrays over envs, taken before autoreset): ``reward_pose``, ``reward_velocity``,
  ``reward_end_effector``, ``reward_com``, ``reward_imitation`` (r_I), ``reward_pointing`` (r_G),
  ``pointing_angle`` (rad), ``phase``, ``has_reference``, ``fell``, ``physics_failure`` (this step),
  ``physics_failures`` (count since reset()), ``body_pos`` (N, 15, 3) world, ``target`` (N, 3) world,
  ``hand`` (index into ``HANDS``), ``time``, ``episode_return``, ``episode_length``, ``final_obs``; in amp
  mode also ``amp_obs`` (N, amp_frames * 84).

  Reward: the sum of ``deixis.sim.reward_terms``'s named, weighted terms (``env.reward_terms``), in order
  ``w_tracking * r_I`` (DeepMimic's imitation reward; in amp mode only in episodes at their clip's own target)
  + ``w_task * g * r_G`` (task mode: weight 1) + ``w_precision * g * r_P`` + ``w_legibility * g * r_L`` +
  ``w_rest * r_rest`` once the target is withdrawn (with ``observe_withdrawal``; w_rest defaults to w_task +
  w_precision), where g is 1 from the task's onset (``task_onset_s``) until the target's withdrawal, else 0; in amp mode the
  trainer adds the last term, ``w_style`` times the discriminator's style reward. ``info["reward_share_<term>"]``
  is each term's weighted share. A blown-up step gives 0.

  Reset options (this reset only; autoresets sample from the config): ``init`` "rsi" | "start" | "rest",
  ``clip`` index, ``target`` world (3,) or (N, 3), ``hand`` "right"/"left" (or one per env), ``duration`` (s,
  float or (N,)). Evaluation: ``PointingVecEnv(n, None, config, autoreset=False)`` then
  ``reset(options={"init": "rest", "target": p, "hand": "right", "duration": T})`` starts every env from the
  rest pose with that goal and no reference (imitation terms 0; phase = elapsed / duration), in any mode, so a
  policy sees the observation layout it was trained on. ``evaluate_rewards()`` gives the terms of the current
  state (e.g. the pointing reward right after reset).

``PointingEnv(clips=None, config=None)`` -- the same for one env, a ``gymnasium.Env`` registered as
  ``deixis/Pointing-v0`` (no autoreset).

``AMPReferenceSampler(clips, control_dt, amp_frames, condition_on_target=False).sample(n, rng)`` --
  discriminator samples from reference clips, made by the same ``amp_features`` function that builds
  ``info["amp_obs"]`` (told the target, it appends the target's direction).

Same seed (``reset(seed=s)``) and same actions give identical trajectories at any thread count.
"""

from __future__ import annotations

from deixis.registration import ENV_ID, register_env
from deixis.sim.amp import AMP_FEATURE_DIM, AMPReferenceSampler, amp_features
from deixis.sim.config import SimConfig
from deixis.sim.env import ActionMap, PointingEnv, PointingVecEnv
from deixis.sim.reward_terms import RewardTerm, reward_terms

register_env()  # already done when gymnasium was imported after deixis; this covers any other order

__all__ = ["AMP_FEATURE_DIM", "AMPReferenceSampler", "ActionMap", "ENV_ID", "PointingEnv", "PointingVecEnv",
           "RewardTerm", "SimConfig", "amp_features", "reward_terms"]
