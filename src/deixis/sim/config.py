"""SimConfig: every number the pointing environment uses, in one dataclass (built from YAML-like dicts).

Defaults follow docs/design.md ("Simulation and learning"): 30 Hz control, 1/240 s physics with 8 substeps, DeepMimic's imitation weights and
scales, the paper's pointing reward on the forearm rule, and w_I / w_G = 0.7 / 0.3. (1/120 s x 4 is stable and
twice as fast, but DM-32 did not learn to balance on it: docs/training.md "Simulation"; torque-saturation chatter, which
grows with the step, is why it tracks noisy actions worse: see pd_unclamped_damping.)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar

from deixis.errors import DeixisError, DeprecatedKeyWarning, short_repr
from deixis.observer import VIEWPOINTS
from deixis.pointing import REWARD_VARIANTS, RULES
from deixis.ranges import Range, at_least, check_choice, check_ranges, fraction, non_negative, positive

MODES = ("deepmimic", "amp", "task")
TARGET_SOURCES = ("clip", "region", "space")
HAND_CHOICES = ("clip", "right", "left", "random", "side")
CONTEXT_MODES = ("separation", "clutter")
PRECISION_RAYS = ("rule", "observer")
BACKENDS = ("c", "warp")
MAX_CONTEXT_OBJECTS = 16
#: The control rate (Hz): a policy acts every 1 / CONTROL_HZ s; evaluation, generated motion and exports use it.
CONTROL_HZ = 30.0
PHYSICS_SUBSTEPS = 8  # physics steps per control step (1/240 s each)
DEEPMIMIC_TRACKING_WEIGHT = 0.7  # w_I of the paper's eq. 1 (w_G = 0.3)


@dataclass(frozen=True)
class SimConfig:
    """Configuration of ``PointingVecEnv``.

    mode: ``deepmimic`` (reference clip per env, phase input, imitation reward), ``amp`` (no phase; the trainer
    adds the discriminator's style reward) or ``task`` (no reference at all: start at rest, pointing reward only).
    """

    mode: str = "deepmimic"
    # ----- physics --------------------------------------------------------------------------------
    timestep: float = 1.0 / (CONTROL_HZ * PHYSICS_SUBSTEPS)
    substeps: int = PHYSICS_SUBSTEPS  # control period = timestep * substeps (1 / CONTROL_HZ by default)
    nthread: int = 1  # threads of MuJoCo's batch pool (0 = all CPUs)
    # "c": MuJoCo's C engine on the CPU (mujoco.batch); "warp": MuJoCo Warp (mujoco-warp, float32) on Warp's
    # default device, a GPU where there is one, else the CPU. Observations, rewards and resets are the same code.
    backend: str = "c"
    # Fraction of each PD actuator's damping kv moved out of its torque limit into the joint's passive damping:
    # the torque becomes clip(kp e - (1 - f) kv v, +-limit) - f kv v, the same as today (f = 0) until a joint
    # saturates. Why: MuJoCo's implicit integrators drop a saturated actuator's kv from the implicit step, so a
    # saturated joint is integrated explicitly and its torque flips between the limits every physics step
    # (velocity chatter of about dt * limit / inertia). That chatter grows with the timestep and is why
    # 1/120 s x 4 tracks noisy actions worse (docs/training.md "Simulation"); f = 0.5 keeps half of kv implicit through
    # saturation, which removes it at every step tried (1/480 to 1/60 s; benchmarks/physics_candidates.py).
    pd_unclamped_damping: float = 0.0
    # ----- actions: target = clip(rest + a * half_width, lo - m, hi + m), m = action_widen * (hi - lo) ------
    action_widen: float = 0.1
    # ----- episodes -------------------------------------------------------------------------------
    rsi_probability: float = 0.9  # reference-state init at a random phase; otherwise the clip's frame 0
    episode_seconds: float = 4.0  # length of episodes without a reference clip (task mode, amp, rest starts)
    amp_episode_seconds: float | None = None  # amp mode: None = the clip's duration
    # ----- termination ----------------------------------------------------------------------------
    fall_height: float = 0.55  # root (pelvis) height below which the character has fallen (m)
    contact_margin: float = 0.005  # a non-foot geom this close to the floor touches it (m)
    max_joint_speed: float = 100.0  # |qvel| beyond this (rad/s or m/s) is a physics blow-up
    # ----- rewards: the weighted terms of deixis.sim.reward_terms ----------------------------------
    # w_tracking weighs DeepMimic's imitation reward r_I (the weighted pose, velocity, end-effector and
    # centre-of-mass terms below) against the episode's clip; None = by mode (tracking_weight): 0.7 in deepmimic,
    # 0 (off) in amp, where it pays only in episodes that point at their clip's own target (docs/design.md D29).
    # Task mode has no reference: no tracking term.
    w_tracking: float | None = None
    w_task: float = 0.3  # the pointing reward r_G (task mode: weight 1, this is ignored)
    w_style: float = 0.7  # amp mode: the discriminator's style reward (the trainer supplies its value)
    pose_weight: float = 0.65
    velocity_weight: float = 0.1
    end_effector_weight: float = 0.15
    com_weight: float = 0.1
    pose_scale: float = 2.0
    velocity_scale: float = 0.1
    end_effector_scale: float = 40.0
    com_scale: float = 10.0
    pointing_variant: str = "paper"
    pointing_rule: str = "forearm"
    # A sharp precision term beside r_pt, off by default: w_precision * exp(-(angle / precision_sd_deg)^2 / 2).
    # Why: the paper's r_pt falls only 0.0055 per degree near the target (0.632 on it, 0.542 at 17 deg), too
    # little against the style reward's noise for a policy to learn the last 15 degrees; at sd 10 deg this term
    # falls 0.03-0.06 per degree from 3 to 20 deg off. precision_ray names the angle: "rule" (the pointing
    # rule's ray, the angle r_pt uses) or "observer" (the bayes observer's reading ray from context_viewpoint,
    # the line an observer extrapolates; deixis.observer).
    w_precision: float = 0.0
    precision_sd_deg: float = 10.0
    precision_ray: str = "rule"
    # The task's rewards (pointing, precision, legibility) pay only from task_onset_s after the movement toward
    # the current target began (the clip's frame 0 for a clip's own target, else the reset or set_goal); 0 = always.
    # Why: with gamma 0.95 a policy paid from the first step raised its arm in 0.25 s, three times faster than
    # the recordings, and the style reward did not hold it back; with no pay before onset, when to arrive is
    # left to the style reward (docs/design.md D26). Evaluation measures the ungated pointing reward.
    task_onset_s: float = 0.0
    # ----- goal -----------------------------------------------------------------------------------
    # "clip": the clip's Target; "region": uniform in target_region; "space": anywhere around the character
    # (deixis.sim.goals): a fraction clip_target_fraction of the envs with a reference take their clip's
    # target, the others one drawn in target_azimuth_deg x target_distance x target_height.
    target_source: str = "clip"
    # Box in the world frame around the origin, where every episode starts (x ahead, y left; z above the floor), m.
    target_region: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = (
        (0.6, 2.5), (-1.5, 1.5), (0.5, 2.2))
    # The "space" source: azimuth (degrees, 0 = +x ahead, 90 = left) uniform, horizontal distance from the
    # origin (m) log-uniform (near targets change direction fastest), height above the floor (m) uniform.
    target_azimuth_deg: tuple[float, float] = (-180.0, 180.0)
    target_distance: tuple[float, float] = (0.4, 6.0)
    target_height: tuple[float, float] = (0.0, 3.0)
    clip_target_fraction: float = 0.5
    target_jitter: float = 0.0  # side of a cube (m) the target is jittered in, uniformly (0.2 in Deichler 2023)
    # "clip" (the clip's pointing hand), "right", "left", "random" or "side": the clip's hand for a clip's target,
    # otherwise the hand on the target's side (+y = left), except a fraction cross_hand_fraction of the other hand
    # (0.2: how often our recordings point across the body).
    hand: str = "clip"
    cross_hand_fraction: float = 0.2
    # ----- context: distractors around the target, and the legibility reward (all off by default) ---------
    # K distractor objects drawn per episode around the target; each adds 4 numbers to the observation (its
    # position relative to the root in the heading frame, and a mask bit), under the layout name "context".
    context_objects: int = 0
    # "separation": deixis.context.make_scene, every distractor at one separation (degrees, as seen from the
    # eye at reset) drawn per episode from context_separation_deg; "clutter": deixis.context.cluttered_scene,
    # K objects uniform in the cube of half-side context_clutter_half_size (m) around the target.
    context_mode: str = "separation"
    context_separation_deg: tuple[float, ...] = (5.0, 10.0, 20.0, 40.0)
    context_clutter_half_size: float = 0.5
    # Reward w_legibility * the bayes observer's posterior of the target among target + distractors, read
    # from context_viewpoint ("facing", "beside" or "behind"; deixis.observer.VIEWPOINTS).
    w_legibility: float = 0.0
    context_viewpoint: str = "facing"
    # The bayes observer's eye weights (deixis.observer) that the legibility reward and the observer precision
    # term average over; empty = the viewpoint's own weight alone (0.5 facing, a placeholder). Why: trained
    # against 0.5 alone, context was read right at 10 deg 0.96 of the time by that observer and 0.07 by one who
    # reads the eye line (w = 1); paid over a range, a gesture must put its arm line onto its eye line to be
    # read by all of them (docs/design.md 8.1, D29).
    observer_eye_weights: tuple[float, ...] = ()
    # ----- observation ----------------------------------------------------------------------------
    # Also observe the aim (deixis.sim.observations): the pointing ray's unit direction and tip -> target's,
    # in the heading frame. Why: the pointing angle is a nonlinear function of several bodies (eye, fingertip
    # or elbow, wrist) that the policy would otherwise have to compute from positions to the degree.
    observe_aim: bool = False
    # ----- the target's withdrawal: a whole gesture (raise, hold, retraction); all off by default ---------
    # With observe_withdrawal the observation gains one number, 1 while the target stands and 0 once it is
    # withdrawn, and after the withdrawal the task pays for the pointing hand's return to rest instead of for
    # pointing: rest_reward = exp(-rest_scale * |wrist - rest wrist|^2), the wrist relative to the root in the
    # heading frame, weighted by w_task (and w_precision, so the pay's scale does not drop at the withdrawal). A
    # fraction withdraw_fraction of training episodes withdraw their target: a clip's own target when the
    # clip's person retracted (the end of its hold), any other withdraw_after_s (s, uniform) after the
    # movement toward it began. Why: a gesture that never retracts is not a whole gesture (docs/design.md D31).
    observe_withdrawal: bool = False
    withdraw_fraction: float = 0.0
    withdraw_after_s: tuple[float, float] = (1.5, 3.0)
    rest_scale: float = 40.0
    # ----- AMP ------------------------------------------------------------------------------------
    amp_frames: int = 2  # consecutive control-rate frames per discriminator sample

    # Valid values of every number above (deixis.ranges; NaN, infinity and text are refused everywhere).
    RANGES: ClassVar[dict[str, Range]] = {
        "timestep": Range(0.0, 0.05, low_open=True), "substeps": at_least(1), "nthread": at_least(0),
        "pd_unclamped_damping": fraction(),
        "action_widen": non_negative(), "rsi_probability": fraction(), "episode_seconds": positive(),
        "amp_episode_seconds": positive(optional=True), "fall_height": positive(), "contact_margin": non_negative(),
        "max_joint_speed": positive(),
        "w_tracking": non_negative(optional=True), "w_task": non_negative(), "w_style": non_negative(),
        "pose_weight": non_negative(),
        "velocity_weight": non_negative(), "end_effector_weight": non_negative(), "com_weight": non_negative(),
        "pose_scale": non_negative(), "velocity_scale": non_negative(), "end_effector_scale": non_negative(),
        "com_scale": non_negative(), "target_jitter": non_negative(), "amp_frames": at_least(1),
        "context_objects": Range(0.0, float(MAX_CONTEXT_OBJECTS), integer=True),
        "context_clutter_half_size": positive(), "w_legibility": non_negative(),
        "w_precision": non_negative(), "task_onset_s": Range(0.0, 10.0), "precision_sd_deg": Range(0.0, 90.0, low_open=True),
        "clip_target_fraction": fraction(), "cross_hand_fraction": fraction(),
        "withdraw_fraction": fraction(), "rest_scale": positive(),
    }
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {
        "mode": MODES, "target_source": TARGET_SOURCES, "hand": HAND_CHOICES, "pointing_variant": REWARD_VARIANTS,
        "pointing_rule": RULES, "context_mode": CONTEXT_MODES, "precision_ray": PRECISION_RAYS, "context_viewpoint": tuple(VIEWPOINTS),
        "backend": BACKENDS}

    def __post_init__(self) -> None:
        for name, allowed in self.CHOICES.items():
            check_choice(f"sim.{name}", getattr(self, name), tuple(allowed))
        check_ranges(self, self.RANGES, "sim")
        for flag in ("observe_aim", "observe_withdrawal"):
            if not isinstance(getattr(self, flag), bool):
                raise DeixisError(f"sim.{flag} must be true or false, got {short_repr(getattr(self, flag))}")
        after = _number_list(self.withdraw_after_s, lambda v: 0.0 <= v <= 60.0, allow_empty=False)
        if after is None or len(after) != 2 or after[0] > after[1]:
            raise DeixisError(f"sim.withdraw_after_s must be a [low, high] pair of seconds in [0, 60] with low <= "
                              f"high, got {short_repr(self.withdraw_after_s)}")
        object.__setattr__(self, "withdraw_after_s", after)
        if self.withdraw_fraction > 0 and not self.observe_withdrawal:
            raise DeixisError(f"sim.withdraw_fraction = {self.withdraw_fraction:g} needs sim.observe_withdrawal: "
                              "true (a policy cannot retract on a cue it does not see)")
        for name, spec in self.RANGES.items():
            if spec.integer:
                object.__setattr__(self, name, int(getattr(self, name)))
        region = self.target_region
        if (not isinstance(region, (list, tuple)) or len(region) != 3
                or any(not isinstance(r, (list, tuple)) or len(r) != 2 for r in region)
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                       for r in region for v in r)
                or any(r[0] > r[1] for r in region)):
            raise DeixisError(f"sim.target_region must be three [low, high] pairs of finite numbers (m) for x, y, z, "
                              f"low <= high, got {short_repr(region)}")
        object.__setattr__(self, "target_region", tuple(tuple(float(v) for v in r) for r in region))
        for name, low, high in (("target_azimuth_deg", -180.0, 180.0), ("target_distance", 0.0, math.inf),
                                ("target_height", 0.0, math.inf)):
            pair = getattr(self, name)
            if (not isinstance(pair, (list, tuple)) or len(pair) != 2
                    or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in pair)
                    or not low <= pair[0] <= pair[1] <= high or (name == "target_distance" and pair[0] <= 0)):
                raise DeixisError(f"sim.{name} must be a [low, high] pair of finite numbers with {low:g} "
                                  f"{'<' if name == 'target_distance' else '<='} low <= high <= {high:g}, got {short_repr(pair)}")
            object.__setattr__(self, name, (float(pair[0]), float(pair[1])))
        seps = _number_list(self.context_separation_deg, lambda v: 0 < v < 180, allow_empty=False)
        if seps is None:
            raise DeixisError(f"sim.context_separation_deg must be a non-empty list of angles in (0, 180) degrees, "
                              f"got {short_repr(self.context_separation_deg)}")
        object.__setattr__(self, "context_separation_deg", seps)
        weights = _number_list(self.observer_eye_weights, lambda v: 0.0 <= v <= 1.0, allow_empty=True)
        if weights is None:
            raise DeixisError(f"sim.observer_eye_weights must be a list of weights in [0, 1] (empty: the "
                              f"viewpoint's own), got {short_repr(self.observer_eye_weights)}")
        object.__setattr__(self, "observer_eye_weights", weights)
        if self.w_legibility > 0 and self.context_objects == 0:
            raise DeixisError(f"sim.w_legibility = {self.w_legibility:g} needs sim.context_objects > 0 "
                              "(no distractors to be legible among)")

    @property
    def tracking_weight(self) -> float:
        """``w_tracking``, or where it is None its default by mode: 0.7 in deepmimic, 0 in amp and task."""
        if self.w_tracking is not None:
            return self.w_tracking
        return DEEPMIMIC_TRACKING_WEIGHT if self.mode == "deepmimic" else 0.0

    @property
    def control_dt(self) -> float:
        return self.timestep * self.substeps

    def with_updates(self, **changes: Any) -> "SimConfig":
        return SimConfig.from_dict({**asdict(self), **changes})

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_stored(cls, d: dict[str, Any] | None) -> "SimConfig":
        """The config a policy file or checkpoint recorded: old key names are read silently (its owner cannot
        edit it, and it loads as it was trained)."""
        return cls.from_dict(d, note_old_keys=False)

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None, *, note_old_keys: bool = True, where: str = "") -> "SimConfig":
        """Build from a mapping of fields. Old key names are read as their new ones (``migrate``), with a
        one-line ``DeprecatedKeyWarning`` naming the new key unless ``note_old_keys`` is false (files the user
        cannot edit: policy files and checkpoints, which embed the config they were trained with)."""
        d = migrate(d, note_old_keys, where)
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise DeixisError(f"unknown key sim.{unknown[0]}; allowed: {', '.join(sorted(known))}")
        return cls(**d)


def migrate(d: dict[str, Any] | None, note: bool = True, where: str = "", mode: str | None = None) -> dict[str, Any]:
    """``d`` with its old key names replaced by today's: ``w_imitation`` weighed the style reward in amp mode
    (now ``w_style``) and the imitation reward otherwise (now ``w_tracking``; task mode did not use it).
    ``mode``: the sim mode the keys belong to where ``d`` does not say (a file whose base sets it)."""
    d = dict(d or {})
    if "w_imitation" not in d:
        return d
    mode = d.get("mode", mode or "deepmimic")
    value = d.pop("w_imitation")
    new = {"amp": "w_style", "deepmimic": "w_tracking"}.get(mode)
    prefix = f"{where}: " if where else ""
    if new in d and not (new == "w_tracking" and d[new] in (0, 0.0)):  # old files store w_tracking 0 beside it
        raise DeixisError(f"{prefix}sim.w_imitation and sim.{new} are both given; w_imitation is the old name "
                          f"of {new}: keep only {new}")
    if note:
        what = f"sim.w_imitation is read as sim.{new}" if new else "sim.w_imitation is not used in task mode"
        warnings.warn(f"{prefix}{what}; rename it (the old key is deprecated)", DeprecatedKeyWarning, stacklevel=3)
    if new is not None:
        d[new] = value
    return d


def _number_list(value: Any, accept, allow_empty: bool) -> tuple[float, ...] | None:
    """``value`` as a tuple of floats if it is a list of plain numbers (not booleans) that ``accept`` takes, and
    not empty unless ``allow_empty``; otherwise None (NaN and infinities fail any bounded ``accept``)."""
    if not isinstance(value, (list, tuple)) or not (value or allow_empty):
        return None
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not accept(v) for v in value):
        return None
    return tuple(float(v) for v in value)


__all__ = ["SimConfig", "migrate", "CONTROL_HZ", "PHYSICS_SUBSTEPS", "BACKENDS", "MODES", "TARGET_SOURCES", "HAND_CHOICES", "CONTEXT_MODES", "MAX_CONTEXT_OBJECTS"]
