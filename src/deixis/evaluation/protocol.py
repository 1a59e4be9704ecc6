"""The held-out evaluation protocol (docs/design.md, "Evaluation protocol"): every policy starts from the same
idle (rest) pose with a held-out target and its recorded hand, runs deterministically at the control rate,
and its pointing-reward curve is compared with the recorded (ground-truth) movement's curve."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from deixis.body import KEY_BODIES, humanoid
from deixis.dataset import Dataset, MovementRef
from deixis.errors import DeixisError
from deixis.evaluation.metrics import curve_metrics, summarize
from deixis.evaluation.report import GROUND_TRUTH
from deixis.motion.clip import MotionClip
from deixis.pointing import (QUADRANTS, RULES, pointing_angle, pointing_reward, pose_pointing_angle, quadrant,
                             rest_eye, rule_label)
from deixis.sim import SimConfig
from deixis.sim.config import CONTROL_HZ, GoalConfig, recorded  # CONTROL_HZ: the one source of the control rate
from deixis.sim.goals import in_elevation_space, in_space
from deixis.stats import mean_sd, robust_stats

HORIZONS = ("peak", "full")
DEFAULT_HORIZON = "peak"
#: Two targets closer than this are the same target for the held-out guard.
SAME_TARGET_M = 0.01
#: A wrist within this distance of its rest position is back at rest: where `generate --hold` ends a file, and
#: the retraction goal of the trainer's check and `benchmarks/whole_gesture.py` (m).
REST_RADIUS_M = 0.05
#: The rise (s) a policy told its tempo is asked for unless told otherwise: the default data's recorded movements
#: rise in 0.74 s (median, `test`), the paper's in 0.71 s (mean, Table II).
DEFAULT_RISE_S = 0.75


class Policy(Protocol):
    """What evaluation needs of a policy (``deixis.rl.policy.Policy``): a name, its env config, metadata
    (``meta["train_targets"]``: the targets it trained on, for the held-out guard) and actions."""

    name: str
    sim_config: dict
    meta: dict

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray: ...


def control_steps(seconds: float) -> int:
    """Control steps in an episode of ``seconds`` (at least 4, for a third derivative of its reward curve)."""
    return max(4, int(round(seconds * CONTROL_HZ)))


@dataclass
class EvalEpisode:
    """One held-out episode: the target, hand and recorded movement (ground truth) that defines it."""

    label: str
    target: np.ndarray
    hand: str
    reference: MotionClip  # the recorded movement, starting at rest at t = 0
    peak_time: float  # when the recorded movement's pointing reward (forearm rule, the paper's) peaks (s)
    # ... and under every rule: the forearm reward can peak mid-rise, well before the eye-fingertip one
    rule_peak_times: dict[str, float] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.reference.duration

    def steps(self, horizon: str, dt: float, rule: str = "forearm") -> int:
        """Number of control steps in the episode (at least 4, for a third derivative); the "peak" horizon ends
        where the recorded movement's reward under ``rule`` peaks."""
        end = self.rule_peak_times.get(rule, self.peak_time) if horizon == "peak" else self.duration
        return max(4, int(round(end / dt)))


@dataclass
class PolicyResult:
    name: str
    curves: list[np.ndarray]
    per_episode: list[dict[str, float]]
    summary: dict[str, dict[str, float]] = field(default_factory=dict)


def reference_reward_curves(clip: MotionClip, hand: str, target: np.ndarray, dt: float,
                            rules: tuple[str, ...] = RULES) -> dict[str, np.ndarray]:
    """Pointing reward (paper variant) under each of ``rules`` of a recorded clip sampled every ``dt`` s
    (one forward-kinematics pass for all of them)."""
    times = np.arange(int(np.floor(clip.duration / dt + 1e-9)) + 1) * dt
    pose = humanoid().fk(*clip.sample(times))
    return {rule: pointing_reward(pose_pointing_angle(pose, hand, target, rule)) for rule in rules}


def reference_reward_curve(clip: MotionClip, hand: str, target: np.ndarray, dt: float,
                           rule: str = "forearm") -> np.ndarray:
    """Pointing reward (paper variant; the forearm rule unless given) of a recorded clip sampled every ``dt`` s."""
    return reference_reward_curves(clip, hand, target, dt, (rule,))[rule]


def heldout_episodes(ds: Dataset, selection: str = "test", dt: float = 1.0 / CONTROL_HZ) -> list[EvalEpisode]:
    """The held-out episodes of a dataset: one per movement of ``selection``."""
    refs: list[MovementRef] = ds.movements(selection)
    if not refs:
        raise DeixisError(f"dataset {ds.root}: selection {selection!r} has no movements to evaluate on")
    clips = [ds.movement_clip(ref, phase="full") for ref in refs]
    return episodes_from_clips(clips, [f"{ref.take}#{ref.index}" for ref in refs], dt)


def episodes_from_clips(clips: list[MotionClip], labels: list[str] | None = None,
                        dt: float = 1.0 / CONTROL_HZ) -> list[EvalEpisode]:
    """Episodes from single-movement clips (``Dataset.movement_clip``): each clip's target, hand and timing."""
    episodes = []
    for i, clip in enumerate(clips):
        movement, target = clip.movements[0], clip.targets[0]
        curves = reference_reward_curves(clip, movement.hand, target.position, dt)
        peaks = {rule: float(np.argmax(curve)) * dt for rule, curve in curves.items()}
        label = f"{labels[i] if labels else f'clip {i}'} ({movement.hand})"
        episodes.append(EvalEpisode(label, target.position, movement.hand, clip, peak_time=peaks["forearm"],
                                    rule_peak_times=peaks))
    return episodes


SPACE_KEYS = ("target_azimuth_deg", "target_distance", "target_height", "target_elevation_deg")
TRAINED_ON, IN_REGION, NEVER_SEEN, UNKNOWN = "trained on", "inside the training region", "never seen", "unknown"


@dataclass
class HeldoutStatus:
    """What a policy's training record says about the evaluation targets: per episode, whether the policy
    trained on that target, sampled targets in a region (or jitter cube) that holds it, or never saw it;
    ``unknown`` for every episode when the policy carries no training record."""

    per_episode: list[str]
    reason: str = ""

    def counts(self) -> dict[str, int]:
        return {kind: self.per_episode.count(kind) for kind in (NEVER_SEEN, IN_REGION, TRAINED_ON, UNKNOWN)
                if kind in self.per_episode}

    def label(self) -> str:
        """Short text for a table cell, e.g. "12 never seen" or "12 unknown (no training record: ...)"."""
        text = ", ".join(f"{n} {kind}" for kind, n in self.counts().items())
        return f"{text} ({self.reason})" if self.reason else text

    def to_dict(self) -> dict:
        return {"status": self.label(), "counts": self.counts(), "per_episode": self.per_episode,
                **({"reason": self.reason} if self.reason else {})}


def train_targets(policy: Policy) -> np.ndarray:
    """The targets of the reference clips ``policy`` trained on (``meta["train_targets"]``), (N, 3); (0, 3)
    when its file lists none."""
    return np.asarray(getattr(policy, "meta", {}).get("train_targets", []), float).reshape(-1, 3)


def heldout_status(policy: Policy, episodes: list[EvalEpisode]) -> HeldoutStatus:
    """Classify each episode's target against what ``policy`` saw in training (``meta["train_targets"]`` and the
    goal settings of ``meta["sim_config"]``: ``target_source`` "region" with its ``target_region`` box, or
    "space" with its azimuth x distance x height (``deixis.sim.goals``), and ``target_jitter``, the side of the cube each clip target was jittered in)."""
    meta, sim = policy.meta, recorded(policy.meta.get("sim_config", {}))
    missing = [k for k in ("train_targets",) if k not in meta] + [
        k for k in ("target_source", "target_region", "target_jitter") if k not in sim]
    train = train_targets(policy)
    jitter = float(sim.get("target_jitter", 0.0))
    region = np.asarray(sim["target_region"], float) if sim.get("target_source") == "region" else None
    space = None
    if sim.get("target_source") == "space":
        cfg = SimConfig().with_updates(**{k: sim[k] for k in SPACE_KEYS if k in sim})  # defaults where not recorded
        space = (cfg.goal.target_azimuth_deg, cfg.goal.target_distance, cfg.goal.target_height)
        elevation = cfg.goal.target_elevation_deg  # drawn by elevation from the rest eye, not by height
    status = []
    for ep in episodes:
        offsets = np.abs(train - ep.target)
        if len(train) and np.min(np.linalg.norm(offsets, axis=1)) < SAME_TARGET_M:
            status.append(TRAINED_ON)  # known whenever the targets are, even without the goal settings
        elif missing:
            status.append(UNKNOWN)
        elif (jitter > 0 and len(train) and np.any(np.all(offsets <= jitter / 2, axis=1))) or (
                region is not None and np.all((ep.target >= region[:, 0]) & (ep.target <= region[:, 1]))) or (
                space is not None and _in_training_space(ep.target, space, elevation)):
            status.append(IN_REGION)
        else:
            status.append(NEVER_SEEN)
    return HeldoutStatus(status, f"no training record: {', '.join(missing)} missing" if missing else "")


def _in_training_space(target: np.ndarray, space: tuple, elevation: tuple[float, ...]) -> bool:
    """Whether a ``space`` goal drew ``target``: by height, or (``elevation`` given) by elevation from the eye."""
    if elevation:
        return bool(in_elevation_space(target, space[0], space[1], elevation, rest_eye())[0])
    return bool(in_space(target, *space)[0])


def check_heldout(policy: Policy, episodes: list[EvalEpisode], allow_train_targets: bool) -> HeldoutStatus:
    """Refuse to evaluate on targets the policy trained on: held-out numbers must stay honest. Returns the
    status of every target, which the tables print beside the policy (``unknown`` is shown, never passed)."""
    status = heldout_status(policy, episodes)
    seen = [ep.label for ep, kind in zip(episodes, status.per_episode) if kind == TRAINED_ON]
    if seen and not allow_train_targets:
        raise DeixisError(
            f"policy {policy.name!r} was trained on {len(seen)} of the evaluation targets ({', '.join(seen[:3])}"
            f"{', ...' if len(seen) > 3 else ''}); evaluate on held-out targets, or pass --allow-train-targets"
        )
    return status


def ground_truth_name(rule: str = "forearm") -> str:
    """The ground truth's row: "ground truth" under the paper's forearm rule, the rule named otherwise."""
    return GROUND_TRUTH if rule == "forearm" else f"{GROUND_TRUTH} ({rule_label(rule)} rule)"


def ground_truth_result(episodes: list[EvalEpisode], horizon: str, dt: float = 1.0 / CONTROL_HZ,
                        rule: str = "forearm") -> PolicyResult:
    """The recorded movements through the same metrics, their pointing reward under ``rule``; the "peak"
    horizon ends at that rule's reward peak."""
    curves, per_episode = [], []
    for ep in episodes:
        curve = reference_reward_curve(ep.reference, ep.hand, ep.target, dt, rule)[: ep.steps(horizon, dt, rule) + 1]
        curves.append(curve)
        per_episode.append({**curve_metrics(curve, dt), "fell": 0.0, "imitation_error_m": 0.0,
                            "imitation_error_aligned_m": 0.0,
                            **reference_angles(ep, len(curve), dt, rule)})
    return PolicyResult(ground_truth_name(rule), curves, per_episode, _summary(per_episode))


def reference_angles(ep: EvalEpisode, n: int, dt: float, rule: str = "forearm") -> dict[str, float]:
    """The recorded movement's angles (degrees) at its best moment under ``rule`` (the paper's forearm rule
    unless given): ``angle_deg`` under that rule, and every rule's angle at that moment."""
    pose = humanoid().fk(*ep.reference.sample(np.arange(n) * dt))
    angles = {r: pose_pointing_angle(pose, ep.hand, ep.target, r) for r in RULES}
    best = int(np.argmin(angles[rule]))
    return {"angle_deg": float(np.degrees(angles[rule][best])),
            **{f"angle_{r}_deg": float(np.degrees(a[best])) for r, a in angles.items()}}


def _summary(per_episode: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    out = summarize(per_episode)
    out.update(summarize(per_episode, ("imitation_error_m", "imitation_error_aligned_m")))
    out["fall_rate"] = mean_sd([ep["fell"] for ep in per_episode])
    return out


def qpos_clip(qpos: np.ndarray, fps: float = CONTROL_HZ) -> MotionClip:
    """A MotionClip of simulated qpos (T, 35): root position, root quaternion (w x y z), 28 joint angles."""
    qpos = np.asarray(qpos, float)
    return MotionClip(fps, qpos[:, :3], qpos[:, 3:7], qpos[:, 7:])


def with_rest(motion: MotionClip, frames: int, after: int = 0) -> MotionClip:
    """``motion`` after ``frames`` frames of its first pose (the rest pose), held, and before ``after`` frames of
    its last pose, held (annotations are dropped)."""
    idx = np.concatenate([np.zeros(frames, int), np.arange(motion.n_frames), np.full(after, motion.n_frames - 1)])
    return MotionClip(motion.fps, motion.root_pos[idx], motion.root_quat[idx], motion.joints[idx])


@dataclass
class Rollout:
    """What a deterministic rollout from rest recorded, per env: pointing rewards and angles (N, T+1), NaN
    after an episode ended, qpos (N, T+1, 35), body positions (N, T+1, 15, 3), and whether each env fell."""

    rewards: np.ndarray
    angles: np.ndarray
    qpos: np.ndarray
    body_pos: np.ndarray
    fell: np.ndarray
    dt: float
    #: the pointing angle (rad, N x T+1, NaN after an episode ended) under each rule, whatever the policy's own
    rule_angles: dict[str, np.ndarray] = field(default_factory=dict)


def apex_index(fingertip: np.ndarray) -> int:
    """The hold: the step at which the fingertip (T, 3) is farthest from where it started (the stroke's apex)."""
    return int(np.argmax(np.linalg.norm(fingertip - fingertip[0], axis=-1)))


def context_slots(policy: Policy) -> int:
    """How many distractors ``policy`` observes (0: it never sees the scene)."""
    return int(recorded(policy.sim_config).get("context_objects", 0) or 0)


def policy_rule(policy: Policy) -> str:
    """The pointing rule ``policy`` trained under, and is measured and drawn under (one of ``pointing.RULES``);
    a policy file from before rules were chosen trained under the forearm rule."""
    return recorded(policy.sim_config).get("pointing_rule", "forearm")


def policy_env(policy: Policy, num_envs: int, nthread: int = 1):
    """A reference-free ``PointingVecEnv`` with the physics and observations ``policy`` was trained with. Its
    targets stand until they are withdrawn on request (``withdraw``): training's random withdrawals are not
    drawn, so an evaluation measures pointing, and asks for a retraction only where it means to. A policy told
    its tempo is asked for ``DEFAULT_RISE_S`` in every episode unless a reset asks otherwise, never a random one."""
    from deixis.sim import PointingVecEnv, SimConfig

    config = SimConfig.from_stored(policy.sim_config).with_updates(nthread=nthread, withdraw_fraction=0.0)
    if config.observation.observe_tempo:
        config = config.with_updates(rise_s=(DEFAULT_RISE_S, DEFAULT_RISE_S))
    return PointingVecEnv(num_envs=num_envs, clips=None, config=config, autoreset=False)


def reset_at_rest(env, targets: np.ndarray, hands: list[str], durations: np.ndarray,
                  context: np.ndarray | None = None, withdraw: np.ndarray | None = None,
                  rise: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
    """Start every env of ``env`` from the rest pose, env i pointing at targets[i] with hands[i] for durations[i] s;
    ``context`` (N, k, 3): the distractors each env's policy observes (envs with context slots only);
    ``withdraw`` (N,): when each target is withdrawn, s after the start (inf = never; policies that observe the
    withdrawal only); ``rise`` (N,): the rise (s) asked of each (policies told their tempo only)."""
    options = {"init": "rest", "target": np.asarray(targets, float), "hand": np.array(hands, dtype=object),
               "duration": np.asarray(durations, float)}
    if context is not None:
        options["context"] = np.asarray(context, float)
    if withdraw is not None:
        options["withdraw"] = np.asarray(withdraw, float)
    if rise is not None:
        options["rise"] = np.asarray(rise, float)
    return env.reset(seed=0, options=options)


def observes_withdrawal(policy: Policy) -> bool:
    """Whether ``policy`` sees the target's withdrawal (and so can be asked to retract)."""
    return bool(recorded(policy.sim_config).get("observe_withdrawal", False))


def observes_tempo(policy: Policy) -> bool:
    """Whether ``policy`` is told the rise asked of it (``sim.observation.observe_tempo``: a tempo request)."""
    return bool(recorded(policy.sim_config).get("observe_tempo", False))


def trained_rise_s(policy: Policy) -> tuple[float, float]:
    """The requested rises (s) a policy told its tempo trained on (``sim.goal.rise_s``)."""
    low, high = recorded(policy.sim_config).get("rise_s", GoalConfig.rise_s)  # the default where not recorded
    return float(low), float(high)


def _rule_angles(env, body_pos: np.ndarray, targets: np.ndarray, hands: list[str]) -> dict[str, np.ndarray]:
    """The pointing angle of every env under both rules (forearm: elbow -> wrist; eye_fingertip)."""
    h = humanoid()
    n = np.arange(len(hands))
    elbow, wrist = (np.array([h.hand_bodies(hand)[k] for hand in hands]) for k in (0, 1))
    tip = np.array([h.site(f"{hand}_fingertip") for hand in hands])
    sites = env.physics.site_pos
    return {"forearm": pointing_angle(body_pos[n, elbow], body_pos[n, wrist], targets),
            "eye_fingertip": pointing_angle(sites[:, h.site("eye")], sites[n, tip], targets)}


def rollout_from_rest(policy: Policy, targets: np.ndarray, hands: list[str], durations: np.ndarray,
                      steps: np.ndarray, nthread: int = 1, context: np.ndarray | None = None,
                      withdraw: np.ndarray | None = None, rise: np.ndarray | None = None) -> Rollout:
    """Run ``policy`` deterministically from the rest pose, env i with targets[i], hands[i] for steps[i] steps
    (and, for a policy with context slots, the distractors ``context[i]`` in view; for a policy that observes
    the withdrawal, each target withdrawn ``withdraw[i]`` s after the start; for a policy told its tempo, the
    rise ``rise[i]`` s asked of each, ``DEFAULT_RISE_S`` when None)."""
    n = len(targets)
    if rise is not None and not observes_tempo(policy):
        raise DeixisError(f"policy {policy.name!r} takes no tempo request (it was not trained to observe a "
                          "requested rise, sim.observation.observe_tempo); leave out the rise")
    env = policy_env(policy, n, nthread)
    steps = np.asarray(steps, int)
    n_steps = int(steps.max())
    try:
        obs, info = reset_at_rest(env, targets, hands, durations, context, withdraw, rise)
        rewards = np.full((n, n_steps + 1), np.nan)
        angles = np.full((n, n_steps + 1), np.nan)
        rule_angles = {rule: np.full((n, n_steps + 1), np.nan) for rule in RULES}
        targets = np.asarray(targets, float)
        qpos = np.zeros((n, n_steps + 1, env.physics.model.nq))
        body_pos = np.zeros((n, n_steps + 1) + info["body_pos"].shape[1:])
        start = env.evaluate_rewards()
        rewards[:, 0], angles[:, 0] = start["reward_pointing"], start["pointing_angle"]
        qpos[:, 0], body_pos[:, 0] = env.physics.qpos, info["body_pos"]
        for rule, a in _rule_angles(env, info["body_pos"], targets, hands).items():
            rule_angles[rule][:, 0] = a
        alive = np.ones(n, dtype=bool)
        fell = np.zeros(n, dtype=bool)
        for t in range(n_steps):
            obs, _, terminated, truncated, info = env.step(policy.act(obs, deterministic=True))
            live = alive & (t < steps)
            rewards[live, t + 1] = info["reward_pointing"][live]
            angles[live, t + 1] = info["pointing_angle"][live]
            for rule, a in _rule_angles(env, info["body_pos"], targets, hands).items():
                rule_angles[rule][live, t + 1] = a[live]
            qpos[:, t + 1] = np.where(live[:, None], env.physics.qpos, qpos[:, t])
            body_pos[:, t + 1] = np.where(live[:, None, None], info["body_pos"], body_pos[:, t])
            fell |= live & terminated
            alive &= ~(terminated | truncated)
    finally:
        env.close()
    return Rollout(rewards, angles, qpos, body_pos, fell, env.control_dt, rule_angles)


def rollout_episodes(policy: Policy, episodes: list[EvalEpisode], horizon: str = DEFAULT_HORIZON,
                     nthread: int = 1) -> tuple[Rollout, np.ndarray]:
    """Run ``policy`` from rest on all episodes at once (one env each), each for its horizon's steps under the
    policy's rule: the rollout and those steps."""
    if horizon not in HORIZONS:
        raise DeixisError(f"horizon must be one of {HORIZONS}, got {horizon!r}")
    dt = 1.0 / CONTROL_HZ
    steps = np.array([ep.steps(horizon, dt, policy_rule(policy)) for ep in episodes])
    roll = rollout_from_rest(policy, np.stack([ep.target for ep in episodes]), [ep.hand for ep in episodes],
                             np.array([ep.duration for ep in episodes]), steps, nthread)
    return roll, steps


def run_policy(policy: Policy, episodes: list[EvalEpisode], horizon: str = DEFAULT_HORIZON,
               nthread: int = 1) -> PolicyResult:
    """Run ``policy`` on all episodes at once (one env each) and measure its reward curves."""
    roll, steps = rollout_episodes(policy, episodes, horizon, nthread)
    h = humanoid()
    key = [h.body(name) for name in KEY_BODIES]
    curves, per_episode = [], []
    for i, ep in enumerate(episodes):
        curve = roll.rewards[i, : steps[i] + 1]
        curve = curve[np.isfinite(curve)]
        live = len(curve)
        if live < 4:  # fell at once: keep the metrics defined; the fall is counted
            curve = np.pad(curve, (0, 4 - live), mode="edge")
        ref_body = h.fk(*ep.reference.sample(np.arange(live) * roll.dt)).body_pos
        ref_pos, sim_pos = ref_body[:, key], roll.body_pos[i, :live][:, key]
        error = np.linalg.norm(sim_pos - ref_pos, axis=-1).mean()
        wrist = h.body(f"{ep.hand}_wrist")
        aligned = aligned_style_distance(sim_pos, ref_pos, movement_onset(roll.body_pos[i, :live, wrist]),
                                         movement_onset(ref_body[:, wrist]))
        curves.append(curve)
        per_episode.append({**curve_metrics(curve, roll.dt), "fell": float(roll.fell[i]),
                            "imitation_error_m": float(error), "imitation_error_aligned_m": aligned,
                            **best_moment_angles(roll, i, live, policy_rule(policy))})
    return PolicyResult(policy.name, curves, per_episode, _summary(per_episode))


#: How far (m) the pointing wrist must travel from where it started for a movement to have begun.
ONSET_TRAVEL_M = 0.03


def movement_onset(wrist: np.ndarray, travel: float = ONSET_TRAVEL_M) -> int:
    """The first step at which ``wrist`` (T, 3) is more than ``travel`` from where it started; T if never."""
    moved = np.linalg.norm(wrist - wrist[0], axis=-1) > travel
    return int(np.argmax(moved)) if moved.any() else len(wrist)


def aligned_style_distance(sim: np.ndarray, ref: np.ndarray, sim_onset: int, ref_onset: int) -> float:
    """The mean key-body distance (m) between ``sim`` and ``ref`` (T, B, 3), each from its own movement onset on:
    ref's steps from ``ref_onset`` to its end against sim's as many steps from ``sim_onset`` (held at sim's last
    step past its end). Why: the recorded clips start 0.25 s before the movement, so the plain distance charges
    a policy that moves at once for that wait (docs/design.md D29). A reference that never moves is compared
    unshifted."""
    if ref_onset >= len(ref):
        ref_onset = sim_onset = 0
    steps = np.arange(len(ref) - ref_onset)
    sim_rows = np.minimum(sim_onset + steps, len(sim) - 1)
    return float(np.linalg.norm(sim[sim_rows] - ref[ref_onset + steps], axis=-1).mean())


def best_moment_angles(roll: Rollout, i: int, live: int, rule: str) -> dict[str, float]:
    """Env i's angles (degrees) at its best moment, the step of its smallest angle under ``rule`` (the policy's
    own): ``angle_deg`` under that rule, ``angle_forearm_deg`` and ``angle_eye_fingertip_deg`` at that step."""
    own = roll.rule_angles[rule][i, :live]
    best = int(np.nanargmin(own))
    out = {"angle_deg": float(np.degrees(own[best]))}
    for r in RULES:
        out[f"angle_{r}_deg"] = float(np.degrees(roll.rule_angles[r][i, best]))
    return out


#: The metrics reported per quadrant (``results.<policy>.per_quadrant``) and over all episodes (``overall``).
SPACE_METRICS = ("angle_deg", "angle_forearm_deg", "angle_eye_fingertip_deg", "r_max", "r_mean", "jerk_r",
                 "style_distance_m", "style_distance_aligned_m", "fall_rate")
_SOURCE = {"style_distance_m": "imitation_error_m", "style_distance_aligned_m": "imitation_error_aligned_m",
           "fall_rate": "fell"}


def seed_stats(values) -> dict:
    """``robust_stats`` of a metric over runs (seeds), with the Student-t 95% interval of its mean (``ci95``;
    None for a single run): with 3-5 seeds a normal or bootstrap interval would be too narrow."""
    from scipy import stats

    out: dict = robust_stats(values)
    n = out["n"]
    half = stats.t.ppf(0.975, n - 1) * out["sd"] / np.sqrt(n) if n > 1 else None
    out["ci95"] = None if half is None else [out["mean"] - float(half), out["mean"] + float(half)]
    return out


def seed_difference(new, old) -> dict:
    """How far recipe ``new``'s mean over its seeds lies from recipe ``old``'s (new - old), with Welch's 95%
    interval (unequal variances, Welch-Satterthwaite degrees of freedom): ``{"difference", "ci95", "df", "n"}``.
    Why Welch: two recipes' seeds need not spread alike, and the pooled interval would be too narrow then."""
    from scipy import stats

    a, b = np.asarray(new, float), np.asarray(old, float)
    if len(a) < 2 or len(b) < 2:
        raise DeixisError(f"a comparison of recipes needs at least 2 seeds of each, got {len(a)} and {len(b)}")
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    difference = float(a.mean() - b.mean())
    if va + vb == 0.0:  # every seed alike on both sides: the difference is exact
        return {"difference": difference, "ci95": [difference, difference], "df": None, "n": [len(a), len(b)]}
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = float(stats.t.ppf(0.975, df) * np.sqrt(va + vb))
    return {"difference": difference, "ci95": [difference - half, difference + half], "df": float(df),
            "n": [len(a), len(b)]}


def spans_space(episodes: list[EvalEpisode]) -> bool:
    """Whether some episode's target is outside the front quadrants (then evaluation reports per quadrant)."""
    return any(not quadrant(ep.target).startswith("front") for ep in episodes)


def space_summary(per_episode: list[dict[str, float]], episodes: list[EvalEpisode]) -> dict[str, dict]:
    """``{"per_quadrant": {quadrant: {metric: stats}}, "overall": {metric: stats}}`` over the episodes."""
    def stats(rows):
        out = {}
        for key in SPACE_METRICS:
            values = [row[_SOURCE.get(key, key)] for row in rows if _SOURCE.get(key, key) in row]
            if values:
                out[key] = robust_stats(values)
        return out

    quads = [quadrant(ep.target) for ep in episodes]
    per_quadrant = {q: stats([row for row, qq in zip(per_episode, quads) if qq == q]) for q in QUADRANTS if q in quads}
    return {"per_quadrant": per_quadrant, "overall": stats(per_episode)}
