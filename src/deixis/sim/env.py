"""The pointing environment: N humanoids stepped together (``PointingVecEnv``) and a one-env gymnasium wrapper
(``PointingEnv``, registered as ``deixis/Pointing-v0``).

Hot path per ``step``: actions -> PD targets, one batched physics call, then observations, rewards and
terminations for all envs as numpy array operations. Only the resets of finished envs sample per env.

Context (``SimConfig.context.context_objects`` K > 0, off by default): each episode draws K distractors around its
target (``deixis.context``), observed in K slots after the goal and, with ``w_legibility`` > 0, rewarded
through the ``bayes`` observer's legibility of the target among them (``rewards.legibility_reward``'s number).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from deixis import transforms as tf
from deixis.body import HANDS, Pose, humanoid
from deixis.context import cluttered_scene, make_scene
from deixis.errors import DeixisError
from deixis.motion.clip import MotionClip
from deixis.motion.profiles import minimum_jerk
from deixis.pointing import pointing_angle, rest_eye
from deixis.sim import rewards as rw
from deixis.sim.amp import KEY_BODY_INDICES, amp_feature_dim, amp_features
from deixis.sim.config import SimConfig
from deixis.sim.reward_terms import reward_terms, total, weighted_terms
from deixis.sim.goals import sample_elevation_targets, sample_space_targets, side_hands
from deixis.sim.observations import (aim_observation, context_observation, end_effector_positions,
                                     goal_observation, joint_rotations, joint_velocity_vector, observation_dim,
                                     observation_layout, state_observation, to_frame)
from deixis.sim.physics import BatchPhysics, Physics
from deixis.sim.reference import END_EFFECTOR_INDICES, ReferenceBank

INIT_CHOICES = ("rsi", "start", "rest")
REWARD_TERMS = ("reward_pose", "reward_velocity", "reward_end_effector", "reward_com")
#: The unweighted values of the reward's terms that step reports (deixis.sim.reward_terms's RewardTerm.value).
LOGGED_VALUES = ("reward_imitation", "reward_pointing", "reward_legibility", "reward_precision", "reward_rest",
                 "reward_tempo", "reward_hold")
RESET_OPTIONS = ("init", "clip", "target", "hand", "duration", "context", "withdraw", "rise")


class Kinematics(NamedTuple):
    """World-frame body quantities of some envs after a physics call, and their heading frames."""

    body_pos: np.ndarray  # (n, 15, 3)
    body_rot: np.ndarray  # (n, 15, 3, 3)
    linvel: np.ndarray  # (n, 15, 3)
    angvel: np.ndarray  # (n, 15, 3)
    heading: np.ndarray  # (n, 3, 3): world -> heading frame


class ActionMap:
    """Actions in [-1, 1]^28 -> PD targets: clip(rest + a * half_width, lo - m, hi + m), m = widen * (hi - lo).

    half_width is half the widened range, so a = 0 holds the standing rest pose and every joint can reach
    both ends of its widened range from some action in [-1, 1] (clipping cuts the far side).
    """

    def __init__(self, widen: float) -> None:
        h = humanoid()
        lo, hi = h.joint_ranges[:, 0], h.joint_ranges[:, 1]
        margin = widen * (hi - lo)
        self.low, self.high = lo - margin, hi + margin
        self.half_width = 0.5 * (self.high - self.low)
        self.rest = h.rest_pose()

    def to_targets(self, actions: np.ndarray) -> np.ndarray:
        a = np.clip(np.asarray(actions, dtype=float), -1.0, 1.0)
        return np.clip(self.rest + a * self.half_width, self.low, self.high)

    def to_actions(self, targets: np.ndarray) -> np.ndarray:
        """The action whose PD targets are ``targets`` (clipped into [-1, 1])."""
        return np.clip((np.asarray(targets, dtype=float) - self.rest) / self.half_width, -1.0, 1.0)


def make_physics(n: int, config: SimConfig) -> Physics:
    """The batched physics of ``config.physics.backend``: MuJoCo's C engine, or MuJoCo Warp (``deixis.sim.warp_physics``)."""
    if config.physics.backend == "warp":
        from deixis.sim.warp_physics import WarpPhysics

        return WarpPhysics(n, config.physics.timestep, config.physics.substeps, config.physics.pd_unclamped_damping)
    return BatchPhysics(n, config.physics.timestep, config.physics.substeps, config.physics.nthread, config.physics.pd_unclamped_damping)


def _broadcast_rows(value: Any, n: int, width: int | None = None) -> np.ndarray:
    arr = np.asarray(value)
    shape = (n,) if width is None else (n, width)
    try:
        return np.broadcast_to(arr, shape).copy()
    except ValueError:
        raise DeixisError(f"reset option of shape {arr.shape} does not broadcast to {shape}") from None


class PointingVecEnv(VectorEnv):
    """``num_envs`` pointing humanoids in one MuJoCo batch (see the ``deixis.sim`` docstring for the API).

    Without ``clips`` every episode starts at the rest pose and has no reference (imitation terms 0): the setting
    of evaluation on held-out targets, in any mode, so that a policy sees the observation layout it trained on.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 16, clips: list[MotionClip] | None = None,
                 config: SimConfig | dict | None = None, *, autoreset: bool = True) -> None:
        cfg = config if isinstance(config, SimConfig) else SimConfig.from_dict(config)
        if num_envs < 1:
            raise DeixisError(f"num_envs must be at least 1, got {num_envs}")
        self.config = cfg
        self.reward_terms = reward_terms(cfg)  # the reward's named, weighted terms (style's value: the trainer's)
        self.num_envs = num_envs
        self.autoreset = autoreset
        self.with_phase = cfg.mode == "deepmimic"
        self.reference = ReferenceBank(list(clips)) if clips else None
        self.actions = ActionMap(cfg.physics.action_widen)
        self.physics = make_physics(num_envs, cfg)
        self.control_dt = cfg.control_dt
        self.n_context = cfg.context.context_objects
        obs_cfg = cfg.observation
        self.layout = observation_layout(self.with_phase, self.n_context, obs_cfg.observe_aim,
                                         obs_cfg.observe_withdrawal, obs_cfg.observe_tempo)
        dim = observation_dim(self.with_phase, self.n_context, obs_cfg.observe_aim, obs_cfg.observe_withdrawal,
                              obs_cfg.observe_tempo)
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (humanoid().joint_ranges.shape[0],), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        h = humanoid()
        self._elbow = np.array([h.hand_bodies(hand)[0] for hand in HANDS])
        self._wrist = np.array([h.hand_bodies(hand)[1] for hand in HANDS])
        self._eye = h.site("eye")
        self._fingertip = np.array([h.site(f"{hand}_fingertip") for hand in HANDS])
        self._rest_qpos = h.qpos(*h.standing_root(), h.rest_pose())
        rest = h.fk(*h.standing_root(), h.rest_pose())  # standing at the origin facing +x: world = heading frame
        self._rest_wrist = rest.body_pos[self._wrist] - rest.body_pos[0]  # (hands, 3) relative to the root
        self._rng = np.random.default_rng()
        self._rest_eye = rest_eye()  # where elevation-drawn targets are seen from
        n = num_envs
        self.clip_id = np.full(n, -1)  # reference clip per env, -1 = none
        self.ref_time = np.zeros(n)  # reference clock (s, clip time)
        self.elapsed = np.zeros(n)  # time since the episode's reset (s)
        # When, on the elapsed clock, the movement toward the current target began (s): at the reset, or for a
        # clip's own target at the clip's frame 0 (before the reset for an RSI start); sim.reward.task_onset_s counts
        # from it.
        self.movement_start = np.zeros(n)
        self.own_target = np.zeros(n, dtype=bool)  # the env points at its clip's own target (sim.reward.w_tracking pays)
        self.episode_len = np.ones(n)
        self.withdraw_at = np.full(n, np.inf)  # elapsed time (s) at which the target is withdrawn; inf = never
        # The tempo request (observation.observe_tempo): each episode's requested rise (s), the pointing angle
        # (rad) where its stroke began, and whether the stroke began in this episode (not in a clip before an
        # RSI start), which the tempo term needs.
        self.rise = np.ones(n)
        self.stroke_from = np.zeros(n)
        # The pointing ray's direction after the last step or reset: kept only where the hold reads its turn.
        self._tracks_ray = cfg.reward.w_hold > 0 and cfg.reward.hold_stillness == "ray"
        self._last_ray = np.tile([1.0, 0.0, 0.0], (n, 1))
        self.stroke_seen = np.zeros(n, dtype=bool)
        self.target = np.zeros((n, 3))  # world frame
        self.hand = np.zeros(n, dtype=int)  # index into HANDS
        # Context objects (distractors) of each env's episode, world frame, and which slots hold one.
        self.context = np.zeros((n, self.n_context, 3))
        self.context_mask = np.zeros((n, self.n_context), dtype=bool)
        self.context_separation = np.full(n, np.nan)  # degrees; NaN for clutter scenes or given objects
        self.physics_failures = 0  # blow-ups since construction
        self._episode_return = np.zeros(n)
        self._amp_history = np.zeros((n, cfg.amp.amp_frames, amp_feature_dim(cfg.amp.condition_on_target)))
        self._obs = np.zeros((n, dim), dtype=np.float32)

    # ----- gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset every env. ``options`` (all optional, applied to this reset only, broadcast over envs):

        ``init``: "rsi" (random phase of the clip), "start" (the clip's frame 0) or "rest" (standing rest pose;
        no reference unless ``clip`` is given); ``clip``: clip index (int or (N,)); ``target``: world position
        (3,) or (N, 3), used exactly (no jitter); ``hand``: "right"/"left" or a list; ``duration``: episode
        length (s) for envs without a reference, float or (N,); ``context`` (with ``context_objects`` K > 0):
        distractors' world positions (k, 3) or (N, k, 3), k <= K, used exactly (slots past k stay empty)
        instead of a drawn scene.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.physics_failures = 0
        self._reset_envs(np.arange(self.num_envs), options or {})
        return self._obs.copy(), self._reset_info()

    def step(self, actions: np.ndarray):
        cfg = self.config
        phys = self.physics
        failed = phys.step(self.actions.to_targets(actions))
        self.elapsed += self.control_dt
        self.ref_time += self.control_dt
        qpos, qvel = phys.qpos, phys.qvel
        blown = failed | ~np.isfinite(qpos).all(1) | ~np.isfinite(qvel).all(1)
        blown |= np.abs(np.nan_to_num(qvel, nan=np.inf)).max(1) > cfg.episode.max_joint_speed
        fell = (phys.non_foot_floor_contact(cfg.episode.contact_margin) | (qpos[:, 2] < cfg.episode.fall_height)) & ~blown

        with np.errstate(invalid="ignore", over="ignore"):  # NaN rows (blown up) are scrubbed below
            kin = self._kinematics()
            obs = self._observe(kin)
            info = self.evaluate_rewards(kin)
            if self._tracks_ray:  # where the next step's turn is read from
                self._last_ray = rw.ray_direction(*self._ray(kin))
        reward = info.pop("reward")
        reward[blown] = 0.0
        for key in info:
            if key in REWARD_TERMS or key in LOGGED_VALUES or key.startswith("reward_share_"):
                info[key][blown] = 0.0
        info["pointing_angle"][blown] = np.pi  # the angle of a zero pointing reward, so logs stay finite
        terminated = fell | blown
        truncated = (self.elapsed >= self.episode_len - 1e-9) & ~terminated
        done = terminated | truncated
        self.physics_failures += int(blown.sum())
        self._episode_return += reward
        info.update({
            "fell": fell, "physics_failure": blown, "physics_failures": self.physics_failures,
            "body_pos": np.nan_to_num(phys.body_pos) if blown.any() else phys.body_pos.copy(),
            "target": self.target.copy(), "target_present": self.target_present(),
            "hand": self.hand.copy(), "time": self.elapsed.copy(), **self._context_info(),
            "episode_return": self._episode_return.copy(),
            "episode_length": np.rint(self.elapsed / self.control_dt).astype(int),
            "final_obs": obs.copy(), "_final_obs": done,
        })
        if cfg.mode == "amp":
            self._push_amp_frame(np.arange(self.num_envs))
            info["amp_obs"] = self.amp_observation()
        if self.autoreset and done.any():
            self._reset_envs(np.flatnonzero(done), {})
        return self._obs.copy(), reward.astype(np.float32), terminated, truncated, info

    def close(self, **kwargs: Any) -> None:
        self.physics.close()

    # ----- helpers the trainer and the evaluation use --------------------------------------------
    def amp_observation(self) -> np.ndarray:
        """(N, amp_frames * amp_feature_dim): the last ``amp_frames`` control frames of each env, oldest first.

        In ``step``'s info this is taken before any autoreset, so it ends with the episode's final state.
        """
        return self._amp_history.reshape(self.num_envs, -1).copy()

    def current_amp_features(self, ids: np.ndarray | None = None) -> np.ndarray:
        ids = np.arange(self.num_envs) if ids is None else np.asarray(ids)
        phys = self.physics
        qpos, qvel = phys.qpos[ids], phys.qvel[ids]
        root_quat = qpos[:, 3:7]
        ang_world = tf.quat_rotate(root_quat, qvel[:, 3:6])
        target = self.target[ids] if self.config.amp.condition_on_target else None
        return amp_features(qpos[:, :3], root_quat, qpos[:, 7:], qvel[:, :3], ang_world, qvel[:, 6:],
                            phys.body_pos[ids][:, KEY_BODY_INDICES], target)

    def set_goal(self, target: np.ndarray, hand: str | None = None, ids: np.ndarray | None = None) -> np.ndarray:
        """Change the goal of the running episodes of envs ``ids`` (all when None) in place: world ``target``
        (3,) or (n, 3) and optionally ``hand`` ("right"/"left"). The state and the episode clock are kept; the
        observations are recomputed with the new goal and returned (all envs), for the next action.

        With context objects the scene is redrawn around the new target (from the env's RNG, measured from the
        current eye), as at a reset: a scene is defined relative to its target (distractors at a separation
        from it), so distractors kept from the old target would no longer mean what the config says."""
        ids = np.arange(self.num_envs) if ids is None else np.atleast_1d(np.asarray(ids, int))
        target = _broadcast_rows(np.asarray(target, float), len(ids), 3)
        if not np.isfinite(target).all():
            raise DeixisError("set_goal: the target must be finite")
        if hand is not None and hand not in HANDS:
            raise DeixisError(f"set_goal: hand must be one of {HANDS}, got {hand!r}")
        self.target[ids] = target
        self.movement_start[ids] = self.elapsed[ids]
        self.withdraw_at[ids] = np.inf  # a new target stands until it is withdrawn
        self.own_target[ids] = False  # the clip's recorded movement no longer goes to this target
        if hand is not None:
            self.hand[ids] = HANDS.index(hand)
        kin = self._kinematics(ids)
        self._start_strokes(ids, np.ones(len(ids), dtype=bool), kin)
        if self.n_context:
            self._draw_context(ids, {})
        self._observe(kin, ids)
        return self._obs.copy()

    def withdraw(self, ids: np.ndarray | None = None) -> np.ndarray:
        """Withdraw the target of envs ``ids`` (all when None) now: a policy that observes the withdrawal
        returns to rest. Returns the recomputed observations (all envs), for the next action."""
        if not self.config.observation.observe_withdrawal:
            raise DeixisError("withdraw: this environment does not observe the target's withdrawal "
                              "(sim.observation.observe_withdrawal is false), so a policy could not tell")
        ids = np.arange(self.num_envs) if ids is None else np.atleast_1d(np.asarray(ids, int))
        self.withdraw_at[ids] = np.minimum(self.withdraw_at[ids], self.elapsed[ids])
        self._observe(self._kinematics(ids), ids)
        return self._obs.copy()

    def stroke_clock(self) -> np.ndarray:
        """(N,) time since the movement toward the target began over the requested rise, at most 2."""
        return np.clip((self.elapsed - self.movement_start) / self.rise, 0.0, 2.0)

    def target_present(self) -> np.ndarray:
        """(N,) bool: whose target still stands (always true without ``observe_withdrawal``)."""
        return self.elapsed < self.withdraw_at - 1e-9

    def action_for_pose(self, joints: np.ndarray) -> np.ndarray:
        """The action that PD-tracks joint angles ``joints`` (the inverse of the action map)."""
        return self.actions.to_actions(joints)

    def reference_tracking_action(self) -> np.ndarray:
        """The action (N, 28) that PD-tracks each env's reference one control step ahead: plain tracking of the
        clips, no learning (the checks that the clips and the body agree)."""
        rows = self.reference.frames(self.clip_id, self.ref_time + self.control_dt)
        return self.action_for_pose(self.reference.qpos[rows, 7:])

    # ----- internals ------------------------------------------------------------------------------
    def _push_amp_frame(self, ids: np.ndarray) -> None:
        feats = self.current_amp_features(ids)
        self._amp_history[ids, :-1] = self._amp_history[ids, 1:]
        self._amp_history[ids, -1] = np.nan_to_num(feats)

    def _kinematics(self, ids: np.ndarray | None = None) -> Kinematics:
        phys = self.physics
        sel = slice(None) if ids is None else ids
        body_rot = phys.body_rot[sel]
        lin, ang = phys.body_velocities(sel)
        return Kinematics(phys.body_pos[sel], body_rot, lin, ang, tf.heading_mat_inv(body_rot[:, 0]))

    def _observe(self, kin: Kinematics, ids: np.ndarray | None = None) -> np.ndarray:
        """Compute (and store) the observations of rows ``ids`` (all when None) from their kinematics."""
        sel = slice(None) if ids is None else ids
        state = state_observation(kin.body_pos, kin.body_rot, kin.linvel, kin.angvel, kin.heading)
        goal = goal_observation(kin.body_pos[:, 0], kin.heading, self.target[sel], self.hand[sel])
        parts = [state]
        if self.with_phase:
            parts.append(self._phase()[sel, None])
        parts.append(goal)
        if self.n_context:
            parts.append(context_observation(kin.body_pos[:, 0], kin.heading, self.context[sel],
                                             self.context_mask[sel]))
        if self.config.observation.observe_aim:
            origin, tip = self._ray(kin, sel)
            parts.append(aim_observation(kin.heading, origin, tip, self.target[sel]))
        if self.config.observation.observe_withdrawal:
            parts.append(self.config.observation.withdrawn_cue * (~self.target_present()[sel, None]).astype(float))
        if self.config.observation.observe_tempo:
            tempo = np.stack([self.rise[sel], self.stroke_clock()[sel]], axis=1)
            parts.append(self.config.observation.tempo_scale * tempo)
        obs = np.concatenate(parts, axis=1)
        if not np.isfinite(obs).all():  # only a blown-up env; its episode ends this step
            np.nan_to_num(obs, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        self._obs[sel] = obs
        return self._obs[sel]

    def _ray(self, kin: Kinematics, sel: slice | np.ndarray = slice(None)) -> tuple[np.ndarray, np.ndarray]:
        """(origin, tip) world points of the pointing ray under the pointing rule, for rows ``sel`` (``kin`` holds
        those rows only)."""
        rows = np.arange(len(kin.body_pos))
        hand = self.hand[sel]
        if self.config.reward.pointing_rule == "forearm":
            return kin.body_pos[rows, self._elbow[hand]], kin.body_pos[rows, self._wrist[hand]]
        sites = self.physics.site_pos[sel]
        return sites[:, self._eye], sites[rows, self._fingertip[hand]]

    def _phase(self) -> np.ndarray:
        """Reference time over clip duration, or (without a reference) elapsed time over episode length."""
        has_ref = self.clip_id >= 0
        if self.reference is None:
            return np.clip(self.elapsed / self.episode_len, 0.0, 1.0)
        dur = self.reference.durations[np.maximum(self.clip_id, 0)]
        return np.clip(np.where(has_ref, self.ref_time / dur, self.elapsed / self.episode_len), 0.0, 1.0)

    def evaluate_rewards(self, kin: Kinematics | None = None) -> dict[str, np.ndarray]:
        """Reward terms of the current state against each env's current reference frame (what step reports)."""
        cfg, phys = self.config, self.physics
        kin = self._kinematics() if kin is None else kin
        n = self.num_envs
        origin, tip = self._ray(kin)
        r_task, angle = rw.pointing_task_reward(origin, tip, self.target, cfg.reward.pointing_variant)
        # the task pays from its onset on (1 or 0 per env); r_task itself is reported ungated
        paid = 1.0
        since = self.elapsed - self.movement_start
        if cfg.reward.task_onset_s > 0:
            paid = (since >= cfg.reward.task_onset_s - 1e-9).astype(float)
        stroke = None
        if cfg.observation.observe_tempo:  # the task pays from the requested rise on; the tempo term before it
            paid = np.where(self.stroke_seen, since >= self.rise - 1e-9, paid).astype(float)
            stroke = (self.stroke_seen & (since < self.rise - 1e-9)).astype(float)
        gone = None
        if cfg.observation.observe_withdrawal:  # once withdrawn, the task pays for the return to rest instead
            gone = ~self.target_present()
            paid = paid * ~gone
        terms = {key: np.zeros(n) for key in REWARD_TERMS}
        r_imit = np.zeros(n)
        has_ref = self.clip_id >= 0
        if cfg.mode == "deepmimic" and has_ref.any():
            terms, r_imit = self._imitation_terms(kin)
            for key in terms:
                terms[key] = np.where(has_ref, terms[key], 0.0)
            r_imit = np.where(has_ref, r_imit, 0.0)
        if cfg.mode == "amp" and cfg.tracking_weight > 0:
            tracked = has_ref & self.own_target
            if tracked.any():
                terms, r_imit = self._imitation_terms(kin)
                terms = {key: np.where(tracked, value, 0.0) for key, value in terms.items()}
                r_imit = np.where(tracked, r_imit, 0.0)
        extra = {}
        observer_precision = cfg.reward.w_precision > 0 and cfg.reward.precision_ray == "observer"
        if self.n_context or observer_precision:  # the reading ray's angles to target (column 0) and distractors
            pose = Pose(kin.body_pos, kin.body_rot, phys.site_pos, None)
            objects = self.target[:, None] if not self.n_context else np.concatenate(
                [self.target[:, None], self.context], axis=1)
            # one reading per eye weight the observer terms average over (the viewpoint's own when none given)
            readings = [rw.reading_angles(pose, self.hand, objects, cfg.context.context_viewpoint, w)
                        for w in (cfg.context.observer_eye_weights or (None,))]
        combine = np.min if cfg.context.observer_combine == "min" else np.mean  # over the readings
        if cfg.reward.w_precision > 0:
            precise = (combine([rw.precision_reward(r[:, 0], cfg.reward.precision_sd_deg) for r in readings], axis=0)
                       if observer_precision else rw.precision_reward(angle, cfg.reward.precision_sd_deg))
            extra["reward_precision"] = precise
        if self.n_context:  # legibility among the target and the distractors (logged even at weight 0)
            legible = combine([rw.legibility_from_angles(r, self.context_mask) for r in readings], axis=0)
            extra["reward_legibility"] = legible
        if cfg.reward.w_tempo > 0:
            scheduled = self.stroke_from * (1.0 - minimum_jerk(since / self.rise))
            extra["reward_tempo"] = rw.precision_reward(angle - scheduled, cfg.reward.tempo_sd_deg)
        if cfg.reward.w_hold > 0:
            if cfg.reward.hold_stillness == "ray":
                rate = rw.ray_turn_rate(self._last_ray, rw.ray_direction(origin, tip), self.control_dt)
                motion, motion_sd = rate, np.radians(cfg.reward.hold_ray_rate_sd_deg)
            else:
                motion = np.linalg.norm(kin.linvel[np.arange(n), self._wrist[self.hand]], axis=-1)
                motion_sd = cfg.reward.hold_speed_sd
            extra["reward_hold"] = rw.hold_reward(angle, motion, cfg.reward.hold_sd_deg, motion_sd)
        if gone is not None:
            wrist = kin.body_pos[np.arange(n), self._wrist[self.hand]] - kin.body_pos[:, 0]
            rel = to_frame(kin.heading, wrist[:, None])[:, 0]
            rest = rw.rest_reward(rel, self._rest_wrist[self.hand], cfg.reward.rest_scale)
            if cfg.reward.rest_fine_scale is not None:  # a wide kernel to start down, a narrow one to arrive
                rest = 0.5 * (rest + rw.rest_reward(rel, self._rest_wrist[self.hand], cfg.reward.rest_fine_scale))
            extra["reward_rest"] = rest
        values = {"reward_imitation": r_imit, "reward_pointing": r_task, **extra}
        shares = weighted_terms(self.reward_terms, values, {"onset": paid, "withdrawn": gone, "stroke": stroke})
        reward = total(shares, n)
        return {"reward": reward, **terms, **values, **{f"reward_share_{k}": v for k, v in shares.items()},
                "pointing_angle": angle, "phase": self._phase(), "has_reference": has_ref.copy()}

    def _imitation_terms(self, kin: Kinematics) -> tuple[dict[str, np.ndarray], np.ndarray]:
        cfg, phys, ref = self.config, self.physics, self.reference
        rows = ref.frames(np.maximum(self.clip_id, 0), self.ref_time)
        # The pelvis's world angular velocity is the free joint's (body-frame) one rotated into the world.
        sim_vel = joint_velocity_vector(kin.angvel[:, 0], phys.qvel[:, 6:])
        terms = {
            "reward_pose": rw.pose_reward(joint_rotations(kin.body_rot), ref.joint_rot[rows], cfg.reward.pose_scale),
            "reward_velocity": rw.velocity_reward(sim_vel, ref.joint_vel[rows], cfg.reward.velocity_scale),
            "reward_end_effector": rw.end_effector_reward(
                end_effector_positions(kin.body_pos, kin.heading, END_EFFECTOR_INDICES), ref.end_effectors[rows],
                cfg.reward.end_effector_scale),
            "reward_com": rw.com_reward(phys.com, ref.com[rows], cfg.reward.com_scale),
        }
        weights = {"reward_pose": cfg.reward.pose_weight, "reward_velocity": cfg.reward.velocity_weight,
                   "reward_end_effector": cfg.reward.end_effector_weight, "reward_com": cfg.reward.com_weight}
        return terms, rw.weighted_sum(terms, weights)

    def _reset_envs(self, ids: np.ndarray, options: dict[str, Any]) -> None:
        cfg, ref, rng = self.config, self.reference, self._rng
        n = len(ids)
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise DeixisError(f"unknown reset option(s) {sorted(unknown)}; known: {', '.join(RESET_OPTIONS)}")
        if "context" in options and not self.n_context:
            raise DeixisError("reset option context given, but sim.context.context_objects is 0 (no context slots)")
        init = options.get("init")
        if init is not None and init not in INIT_CHOICES:
            raise DeixisError(f"reset option init must be one of {INIT_CHOICES}, got {init!r}")
        uses_reference = ref is not None and cfg.mode != "task"
        if "clip" in options:
            if ref is None:
                raise DeixisError("reset option clip given, but the environment has no reference clips")
            clip = _broadcast_rows(options["clip"], n).astype(int)
            if np.any((clip < 0) | (clip >= len(ref))):
                raise DeixisError(f"reset option clip must index the {len(ref)} reference clips")
        elif uses_reference and init != "rest":
            clip = rng.integers(len(ref), size=n)
        else:
            clip = np.full(n, -1)
        # Start frame of the reference: random phase (RSI), frame 0, or none (rest start).
        start_time = np.zeros(n)
        has_ref = clip >= 0
        if init == "rest":
            from_ref = np.zeros(n, dtype=bool)
        else:
            from_ref = has_ref.copy()
            rsi = has_ref & ((init == "rsi") | ((init is None) & (rng.random(n) < cfg.episode.rsi_probability)))
            if rsi.any():
                last = ref.n_frames[clip[rsi]] - 2  # at least one step of reference remains
                start_time[rsi] = rng.integers(0, last + 1) / ref.fps[clip[rsi]]
        qpos = np.tile(self._rest_qpos, (n, 1))
        qvel = np.zeros((n, self.physics.model.nv))
        if from_ref.any():
            rows = ref.frames(clip[from_ref], start_time[from_ref])
            qpos[from_ref], qvel[from_ref] = ref.qpos[rows], ref.qvel[rows]
        self.physics.set_state(ids, qpos, qvel, qpos[:, 7:])
        kin = self._kinematics(ids)  # the start state's, for the stroke's start and the first observation

        # Episode clock and length.
        self.clip_id[ids] = clip
        self.ref_time[ids] = start_time
        self.elapsed[ids] = 0.0
        length = _broadcast_rows(np.asarray(options.get("duration", cfg.episode.episode_seconds), float), n)
        if has_ref.any():
            remaining = ref.durations[clip[has_ref]] - start_time[has_ref]
            if cfg.mode == "amp" and cfg.amp.amp_episode_seconds is not None:
                remaining = np.full(remaining.shape, cfg.amp.amp_episode_seconds)
            length[has_ref] = remaining
        self.episode_len[ids] = np.maximum(length, self.control_dt)
        self._episode_return[ids] = 0.0

        self.target[ids], self.hand[ids], own_target = self._sample_goal(clip, options)
        self.movement_start[ids] = np.where(own_target, -start_time, 0.0)
        self.own_target[ids] = own_target
        if cfg.observation.observe_tempo:  # drawn only here, so that other configs keep their random streams
            if "rise" in options:
                rise = _broadcast_rows(np.asarray(options["rise"], float), n)
                if not (np.isfinite(rise).all() and (rise > 0).all()):
                    raise DeixisError("reset option rise must be seconds > 0")
                self.rise[ids] = rise
            else:
                self.rise[ids] = rng.uniform(*cfg.goal.rise_s, size=n)
            self._start_strokes(ids, self.movement_start[ids] >= 0.0, kin)
        elif "rise" in options:
            raise DeixisError("reset option rise given, but sim.observation.observe_tempo is false (the policy is "
                              "not told a tempo)")
        if self.n_context:  # after the goal, so that the goals drawn per seed match a context-free env's
            self._draw_context(ids, options)
        self.withdraw_at[ids] = self._draw_withdrawal(ids, clip, start_time, own_target, options)
        if self._tracks_ray:
            self._last_ray[ids] = rw.ray_direction(*self._ray(kin, ids))
        self._observe(kin, ids)
        if cfg.mode == "amp":
            self._amp_history[ids] = np.nan_to_num(self.current_amp_features(ids))[:, None, :]

    def _sample_goal(self, clip: np.ndarray, options: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World targets (n, 3), hand indices (n,) and whether each target is its reference clip's own (n,), for
        envs being reset with reference clips ``clip``."""
        cfg, ref, rng = self.config, self.reference, self._rng
        n = len(clip)
        source = clip.copy()
        if ref is not None and cfg.goal.target_source == "clip":  # envs without a reference borrow a random clip's
            source[source < 0] = rng.integers(len(ref), size=int((source < 0).sum()))
        from_clip = np.zeros(n, dtype=bool)  # which envs took their clip's own target
        if "target" in options:
            target = _broadcast_rows(np.asarray(options["target"], float), n, 3)
        else:
            if cfg.goal.target_source == "space":  # only envs with a reference may take their clip's target
                if cfg.goal.target_elevation_deg:
                    target = sample_elevation_targets(rng, n, cfg.goal.target_azimuth_deg, cfg.goal.target_distance,
                                                      cfg.goal.target_elevation_deg, self._rest_eye)
                else:
                    target = sample_space_targets(rng, n, cfg.goal.target_azimuth_deg, cfg.goal.target_distance,
                                                  cfg.goal.target_height)
                if ref is not None:
                    from_clip = ref.has_target[source] & (clip >= 0) & (rng.random(n) < cfg.goal.clip_target_fraction)
            else:
                (x0, x1), (y0, y1), (z0, z1) = cfg.goal.target_region
                target = rng.uniform([x0, y0, z0], [x1, y1, z1], size=(n, 3))
                if cfg.goal.target_source == "clip" and ref is not None:
                    from_clip = ref.has_target[source]
            if from_clip.any():
                target[from_clip] = ref.targets[source[from_clip]]
            if cfg.goal.target_jitter > 0:  # every target, except the space source's own draws
                jitter = rng.uniform(-0.5, 0.5, size=(n, 3)) * cfg.goal.target_jitter
                target += jitter if cfg.goal.target_source != "space" else jitter * from_clip[:, None]
        if "hand" in options:
            names = _broadcast_rows(np.asarray(options["hand"], dtype=object), n)
            if any(h not in HANDS for h in names):
                raise DeixisError(f"reset option hand must be one of {HANDS}")
            hand = np.array([HANDS.index(h) for h in names])
        elif cfg.goal.hand in HANDS:
            hand = np.full(n, HANDS.index(cfg.goal.hand))
        elif cfg.goal.hand == "side":
            hand = side_hands(target)
            cross = rng.random(n) < cfg.goal.cross_hand_fraction
            hand = np.where(cross, 1 - hand, hand)
            if from_clip.any():  # a clip's own target keeps the clip's hand (where the clip has one)
                clip_hand = np.where(from_clip, ref.hand[np.maximum(source, 0)], -1)
                hand = np.where(clip_hand >= 0, clip_hand, hand)
        else:
            hand = rng.integers(len(HANDS), size=n)
            if cfg.goal.hand == "clip" and ref is not None:
                clip_hand = np.where(source >= 0, ref.hand[np.maximum(source, 0)], -1)
                hand = np.where(clip_hand >= 0, clip_hand, hand)
        return target, hand, from_clip & (clip >= 0)

    def _start_strokes(self, ids: np.ndarray, seen: np.ndarray, kin: Kinematics) -> None:
        """Note where the strokes of envs ``ids`` (their kinematics ``kin``) begin: the pointing angle now, and
        whether it is their start."""
        origin, tip = self._ray(kin, ids)
        self.stroke_from[ids] = pointing_angle(origin, tip, self.target[ids])
        self.stroke_seen[ids] = seen

    def _draw_withdrawal(self, ids: np.ndarray, clip: np.ndarray, start_time: np.ndarray, own_target: np.ndarray,
                         options: dict[str, Any]) -> np.ndarray:
        """When (elapsed s) the targets of envs ``ids`` being reset are withdrawn: the ``withdraw`` option, else
        for a fraction ``withdraw_fraction``: a clip's own target when its person retracted, any other
        ``withdraw_after_s`` after its movement began; inf = never. Draws nothing when the fraction is 0, so
        that configs without withdrawal see the random stream they always saw."""
        cfg, n = self.config, len(ids)
        if "withdraw" in options:
            if not cfg.observation.observe_withdrawal:
                raise DeixisError("reset option withdraw given, but sim.observation.observe_withdrawal is false")
            at = _broadcast_rows(np.asarray(options["withdraw"], float), n)
            if np.isnan(at).any() or (at < 0).any():
                raise DeixisError("reset option withdraw must be seconds >= 0 (inf = never)")
            return at
        if cfg.episode.withdraw_fraction <= 0:
            return np.full(n, np.inf)
        rng = self._rng
        chosen = rng.random(n) < cfg.episode.withdraw_fraction
        after = self.movement_start[ids] + rng.uniform(*cfg.episode.withdraw_after_s, size=n)
        if self.reference is not None:
            recorded = self.reference.retract_at[np.maximum(clip, 0)] - start_time
            after = np.where(own_target & np.isfinite(recorded), np.maximum(recorded, 0.0), after)
        return np.where(chosen, after, np.inf)

    def _draw_context(self, ids: np.ndarray, options: dict[str, Any]) -> None:
        """Distractors of envs ``ids`` around their (already set) targets: given by the ``context`` option, or
        a scene per env from ``deixis.context`` with a seed drawn from the env's RNG (reproducible per seed),
        separations measured from each env's current eye."""
        cfg, rng, k = self.config, self._rng, self.n_context
        n = len(ids)
        objects = np.zeros((n, k, 3))
        mask = np.zeros((n, k), dtype=bool)
        separation = np.full(n, np.nan)
        if "context" in options:
            given = np.asarray(options["context"], float)
            if given.ndim not in (2, 3) or given.shape[-1] != 3 or given.shape[-2] > k:
                raise DeixisError(f"reset option context must be (k, 3) or (N, k, 3) world positions with k <= "
                                  f"{k}, got shape {given.shape}")
            if not np.isfinite(given).all():
                raise DeixisError("reset option context must be finite")
            m = given.shape[-2]
            try:
                objects[:, :m] = np.broadcast_to(given, (n, m, 3))
            except ValueError:
                raise DeixisError(f"reset option context of shape {given.shape} does not broadcast to "
                                  f"({n}, {m}, 3)") from None
            mask[:, :m] = True
        else:
            seeds = rng.integers(2**63, size=n)
            if cfg.context.context_mode == "separation":
                separation = rng.choice(np.asarray(cfg.context.context_separation_deg), size=n)
            eyes = self.physics.site_pos[ids, self._eye]
            for i in range(n):
                target, eye, view = self.target[ids[i]], eyes[i], cfg.context.context_viewpoint
                hand = HANDS[self.hand[ids[i]]]
                if cfg.context.context_mode == "separation":
                    scene = make_scene(target, separation[i], k, int(seeds[i]), eye=eye, view=view, hand=hand)
                else:
                    scene = cluttered_scene(target, n=k, half_size=cfg.context.context_clutter_half_size,
                                            seed=int(seeds[i]), eye=eye, view=view, hand=hand)
                objects[i] = scene.distractors
            mask[:] = True
        self.context[ids], self.context_mask[ids], self.context_separation[ids] = objects, mask, separation

    def _context_info(self) -> dict[str, Any]:
        if not self.n_context:
            return {}
        return {"context_objects": self.context.copy(), "context_mask": self.context_mask.copy()}

    def _reset_info(self) -> dict[str, Any]:
        info = {"target": self.target.copy(), "hand": self.hand.copy(), "has_reference": self.clip_id >= 0,
                "phase": self._phase(), "body_pos": self.physics.body_pos.copy(), **self._context_info()}
        if self.n_context:
            info["context_separation"] = self.context_separation.copy()
        return info


class PointingEnv(gym.Env):
    """One pointing humanoid as a plain ``gymnasium.Env`` (no autoreset: call ``reset`` after an episode ends).

    Takes the same ``clips``, ``config`` and reset ``options`` as ``PointingVecEnv``; without clips or config it
    runs in ``task`` mode (start at rest, pointing reward only, targets from the configured region).
    """

    metadata = {"render_modes": []}

    def __init__(self, clips: list[MotionClip] | None = None, config: SimConfig | dict | None = None) -> None:
        if config is None and not clips:
            config = SimConfig(mode="task")
        self.vec = PointingVecEnv(1, clips, config, autoreset=False)
        self.observation_space = self.vec.single_observation_space
        self.action_space = self.vec.single_action_space

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        obs, info = self.vec.reset(seed=seed, options=options)
        return obs[0], _first(info)

    def step(self, action: np.ndarray):
        obs, reward, terminated, truncated, info = self.vec.step(np.asarray(action)[None])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), _first(info)

    def close(self) -> None:
        self.vec.close()


def _first(info: dict[str, Any]) -> dict[str, Any]:
    return {k: (v[0] if isinstance(v, np.ndarray) and v.ndim > 0 else v) for k, v in info.items()}
