"""SimConfig: every number the pointing environment uses, nested by section (built from YAML-like dicts).

Sections: ``physics`` (integration and actuation), ``episode`` (starts, length, termination, withdrawals),
``reward`` (the terms' weights and scales: ``deixis.sim.reward_terms``), ``goal`` (targets and hands),
``context`` (distractors and the observer that reads them), ``observation`` (optional inputs) and ``amp``
(discriminator samples). Each section's ``RANGES`` / ``CHOICES`` hold its fields' valid values. Field names are
unique across sections, so ``with_updates(w_task=0.5)`` finds the field's section.

Defaults follow docs/design.md ("Simulation and learning"): 30 Hz control, 1/240 s physics with 8 substeps,
DeepMimic's imitation weights and scales, the paper's pointing reward on the forearm rule, and w_I / w_G =
0.7 / 0.3. The history of each choice is docs/design.md's decision log.

Old files: the flat form (every field at the top of ``sim``) and the old key ``w_imitation`` are still read,
with a one-line ``DeprecatedKeyWarning`` naming the new place; policy files and checkpoints, which embed the
config they trained with, load them silently (``SimConfig.from_stored``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Callable, ClassVar

from deixis.errors import DeixisError, DeprecatedKeyWarning, short_repr
from deixis.observer import VIEWPOINTS
from deixis.pointing import REWARD_VARIANTS, RULES
from deixis.ranges import Range, at_least, check_choice, check_ranges, fraction, non_negative, positive

MODES = ("deepmimic", "amp", "task")
TARGET_SOURCES = ("clip", "region", "space")
HAND_CHOICES = ("clip", "right", "left", "random", "side")
CONTEXT_MODES = ("separation", "clutter")
#: How legibility and observer precision combine the readings at several eye weights: their mean, or the worst.
OBSERVER_COMBINES = ("mean", "min")
PRECISION_RAYS = ("rule", "observer")
#: What the hold term's "still" reads: the pointing wrist's speed, or the pointing ray's rate of turn.
HOLD_STILLNESS = ("wrist", "ray")
BACKENDS = ("c", "warp")
MAX_CONTEXT_OBJECTS = 16
#: The control rate (Hz): a policy acts every 1 / CONTROL_HZ s; evaluation, generated motion and exports use it.
CONTROL_HZ = 30.0
PHYSICS_SUBSTEPS = 8  # physics steps per control step (1/240 s each)
DEEPMIMIC_TRACKING_WEIGHT = 0.7  # w_I of the paper's eq. 1 (w_G = 0.3)


@dataclass(frozen=True)
class NumberList:
    """A field that is a list of plain numbers, each taken by ``accept`` (the whole list also by ``whole``), not
    empty unless ``allow_empty``; refused as "must be ``what``"."""

    what: str
    accept: Callable[[float], bool]
    allow_empty: bool = False
    whole: Callable[[tuple[float, ...]], bool] = lambda values: True


class _Section:
    """Shared checks of a section: its RANGES, CHOICES and LISTS, booleans, and whole numbers made ints."""

    KEY: ClassVar[str] = ""  # the section's key in SimConfig
    RANGES: ClassVar[dict[str, Range]] = {}
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {}
    LISTS: ClassVar[dict[str, NumberList]] = {}  # made tuples of floats
    FLAGS: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        self.check(f"sim.{self.KEY}")

    def check(self, where: str) -> None:
        for name, allowed in self.CHOICES.items():
            check_choice(f"{where}.{name}", getattr(self, name), tuple(allowed))
        check_ranges(self, self.RANGES, where)
        for flag in self.FLAGS:
            if not isinstance(getattr(self, flag), bool):
                raise DeixisError(f"{where}.{flag} must be true or false, got {short_repr(getattr(self, flag))}")
        for name, spec in self.RANGES.items():
            if spec.integer:
                object.__setattr__(self, name, int(getattr(self, name)))
        for name, spec in self.LISTS.items():
            given = getattr(self, name)
            values = _number_list(given, spec.accept, spec.allow_empty)
            if values is None or not spec.whole(values):
                raise DeixisError(f"{where}.{name} must be {spec.what}, got {short_repr(given)}")
            object.__setattr__(self, name, values)


@dataclass(frozen=True)
class PhysicsConfig(_Section):
    KEY: ClassVar[str] = "physics"

    timestep: float = 1.0 / (CONTROL_HZ * PHYSICS_SUBSTEPS)
    substeps: int = PHYSICS_SUBSTEPS  # control period = timestep * substeps (1 / CONTROL_HZ by default)
    nthread: int = 1  # threads of MuJoCo's batch pool (0 = all CPUs)
    # "c": MuJoCo's C engine on the CPU (mujoco.batch); "warp": MuJoCo Warp (float32) on Warp's default device.
    backend: str = "c"
    # Share f of each PD actuator's damping kv moved out of its torque limit into passive damping (decision D37):
    # torque = clip(kp e - (1 - f) kv v, +-limit) - f kv v.
    pd_unclamped_damping: float = 0.0
    # Actions: target = clip(rest + a * half_width, lo - m, hi + m), m = action_widen * (hi - lo).
    action_widen: float = 0.1

    RANGES: ClassVar[dict[str, Range]] = {
        "timestep": Range(0.0, 0.05, low_open=True), "substeps": at_least(1), "nthread": at_least(0),
        "pd_unclamped_damping": fraction(), "action_widen": non_negative()}
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"backend": BACKENDS}


@dataclass(frozen=True)
class EpisodeConfig(_Section):
    KEY: ClassVar[str] = "episode"

    rsi_probability: float = 0.9  # reference-state init at a random phase; otherwise the clip's frame 0
    episode_seconds: float = 4.0  # length of episodes without a reference clip (task mode, amp, rest starts)
    fall_height: float = 0.55  # root (pelvis) height below which the character has fallen (m)
    contact_margin: float = 0.005  # a non-foot geom this close to the floor touches it (m)
    max_joint_speed: float = 100.0  # |qvel| beyond this (rad/s or m/s) is a physics blow-up
    # The target's withdrawal (a whole gesture, D31): this share of training episodes withdraw their target, a
    # clip's own when its person retracted, any other withdraw_after_s (s, uniform) after the movement began.
    withdraw_fraction: float = 0.0
    withdraw_after_s: tuple[float, float] = (1.5, 3.0)

    RANGES: ClassVar[dict[str, Range]] = {
        "rsi_probability": fraction(), "episode_seconds": positive(), "fall_height": positive(),
        "contact_margin": non_negative(), "max_joint_speed": positive(), "withdraw_fraction": fraction()}
    LISTS: ClassVar[dict[str, NumberList]] = {"withdraw_after_s": NumberList(
        "a [low, high] pair of seconds in [0, 60] with low <= high", lambda v: 0.0 <= v <= 60.0,
        whole=lambda pair: len(pair) == 2 and pair[0] <= pair[1])}


@dataclass(frozen=True)
class RewardConfig(_Section):
    KEY: ClassVar[str] = "reward"

    # The weights of deixis.sim.reward_terms's terms. w_tracking: DeepMimic's imitation reward r_I; None = by
    # mode (SimConfig.tracking_weight): 0.7 in deepmimic, 0 in amp (there only at a clip's own target, D29).
    w_tracking: float | None = None
    w_task: float = 0.3  # the pointing reward r_G (task mode: weight 1, this is ignored)
    w_style: float = 0.7  # amp mode: the discriminator's style reward (the trainer supplies its value)
    # r_I = sum of weight * exp(-scale * squared error) over pose, velocity, end effectors and centre of mass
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
    # Precision: w_precision * exp(-(angle / precision_sd_deg)^2 / 2) of the rule's ray or the observer's
    # reading ray (precision_ray "rule" / "observer"; D25).
    w_precision: float = 0.0
    precision_sd_deg: float = 10.0
    precision_ray: str = "rule"
    # The task's terms pay from task_onset_s after the movement toward the target began; 0 = always (D26).
    task_onset_s: float = 0.0
    # Legibility: w_legibility * the observer's posterior of the target among the distractors (context section).
    w_legibility: float = 0.0
    # The tempo term (a policy that observes its tempo): w_tempo * exp(-((angle - angle_ref) / tempo_sd_deg)^2 / 2)
    # through the requested rise, angle_ref the angle at the movement's start brought to 0 on a minimum-jerk
    # schedule over the requested rise (D41).
    w_tempo: float = 0.0
    tempo_sd_deg: float = 10.0
    # The hold term: w_hold * exp(-(angle / hold_sd_deg)^2 / 2) * exp(-(stillness / its sd)^2 / 2), paid
    # while the task pays (from the requested rise on for a policy told its tempo): on target and still, so that
    # a stroke that lands short and creeps in earns less than one that arrives on time and stays (D42).
    w_hold: float = 0.0
    hold_sd_deg: float = 5.0
    hold_speed_sd: float = 0.05  # m/s of the pointing wrist
    # What "still" reads: "wrist", the pointing wrist's speed (hold_speed_sd); "ray", the pointing ray's own rate
    # of turn (hold_ray_rate_sd_deg, deg/s), which also sees the eye moving under a held arm (D48).
    hold_stillness: str = "wrist"
    hold_ray_rate_sd_deg: float = 3.0
    # After a withdrawal the task pays w_rest * exp(-rest_scale * |wrist - rest wrist|^2) instead; w_rest None =
    # w_task + w_precision, what pointing pays at most (D31: so much that resting outbid pointing).
    rest_scale: float = 40.0
    w_rest: float | None = None
    # With rest_fine_scale, the rest term is the mean of the kernels at rest_scale and rest_fine_scale: a wide
    # kernel pays an arm starting down from a point (0.23 at 0.7 m for 3), but hardly tells 8 cm from 5 cm
    # (0.981 and 0.993), which a narrow one does (0.77 and 0.90 for 40) (D31).
    rest_fine_scale: float | None = None

    RANGES: ClassVar[dict[str, Range]] = {
        "w_tracking": non_negative(optional=True), "w_task": non_negative(), "w_style": non_negative(),
        "pose_weight": non_negative(), "velocity_weight": non_negative(), "end_effector_weight": non_negative(),
        "com_weight": non_negative(), "pose_scale": non_negative(), "velocity_scale": non_negative(),
        "end_effector_scale": non_negative(), "com_scale": non_negative(), "w_precision": non_negative(),
        "precision_sd_deg": Range(0.0, 90.0, low_open=True), "task_onset_s": Range(0.0, 10.0),
        "w_legibility": non_negative(), "w_tempo": non_negative(),
        "tempo_sd_deg": Range(0.0, 90.0, low_open=True), "w_hold": non_negative(),
        "hold_sd_deg": Range(0.0, 90.0, low_open=True), "hold_speed_sd": positive(),
        "hold_ray_rate_sd_deg": positive(), "rest_scale": positive(), "w_rest": non_negative(optional=True),
        "rest_fine_scale": positive(optional=True)}
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {
        "pointing_variant": REWARD_VARIANTS, "pointing_rule": RULES, "precision_ray": PRECISION_RAYS,
        "hold_stillness": HOLD_STILLNESS}


@dataclass(frozen=True)
class GoalConfig(_Section):
    KEY: ClassVar[str] = "goal"

    # "clip": the clip's Target; "region": uniform in target_region; "space": anywhere around the character
    # (deixis.sim.goals): clip_target_fraction of the envs with a reference take their clip's target, the
    # others one drawn in target_azimuth_deg x target_distance (log-uniform) x target_height.
    target_source: str = "clip"
    # Box in the world frame around the origin, where every episode starts (x ahead, y left; z up), m.
    target_region: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = (
        (0.6, 2.5), (-1.5, 1.5), (0.5, 2.2))
    target_azimuth_deg: tuple[float, float] = (-180.0, 180.0)  # 0 = +x ahead, 90 = left
    target_distance: tuple[float, float] = (0.4, 6.0)  # horizontal, from the origin (m)
    target_height: tuple[float, float] = (0.0, 3.0)  # above the floor (m)
    # "space" only: [low, high] degrees from the rest eye (+ up) to draw the direction uniform in elevation,
    # in place of the height (a downward ray ends on the floor); empty: heights uniform in target_height.
    target_elevation_deg: tuple[float, ...] = ()
    clip_target_fraction: float = 0.5
    # The requested rise (s) of each episode, uniform in [low, high], for a policy that observes its tempo.
    rise_s: tuple[float, ...] = (0.5, 1.5)
    target_jitter: float = 0.0  # side of a cube (m) the target is jittered in, uniformly (0.2 in Deichler 2023)
    # "clip" (the clip's pointing hand), "right", "left", "random" or "side": the clip's hand for a clip's
    # target, otherwise the hand on the target's side (+y = left), except cross_hand_fraction of the other hand.
    hand: str = "clip"
    cross_hand_fraction: float = 0.2

    RANGES: ClassVar[dict[str, Range]] = {
        "clip_target_fraction": fraction(), "target_jitter": non_negative(), "cross_hand_fraction": fraction()}
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"target_source": TARGET_SOURCES, "hand": HAND_CHOICES}
    LISTS: ClassVar[dict[str, NumberList]] = {"target_elevation_deg": NumberList(
        "empty or a [low, high] pair of degrees with -89 <= low <= high <= 89", lambda v: -89.0 <= v <= 89.0,
        allow_empty=True, whole=lambda v: len(v) == 0 or (len(v) == 2 and v[0] <= v[1])),
        "rise_s": NumberList("a [low, high] pair of seconds with 0.1 <= low <= high <= 5", lambda v: 0.1 <= v <= 5.0,
                             whole=lambda v: len(v) == 2 and v[0] <= v[1])}

    def check(self, where: str) -> None:
        super().check(where)
        region = self.target_region
        if (not isinstance(region, (list, tuple)) or len(region) != 3
                or any(not isinstance(r, (list, tuple)) or len(r) != 2 for r in region)
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                       for r in region for v in r)
                or any(r[0] > r[1] for r in region)):
            raise DeixisError(f"{where}.target_region must be three [low, high] pairs of finite numbers (m) for x, "
                              f"y, z, low <= high, got {short_repr(region)}")
        object.__setattr__(self, "target_region", tuple(tuple(float(v) for v in r) for r in region))
        for name, low, high in (("target_azimuth_deg", -180.0, 180.0), ("target_distance", 0.0, math.inf),
                                ("target_height", 0.0, math.inf)):
            pair = getattr(self, name)
            if (not isinstance(pair, (list, tuple)) or len(pair) != 2
                    or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in pair)
                    or not low <= pair[0] <= pair[1] <= high or (name == "target_distance" and pair[0] <= 0)):
                raise DeixisError(f"{where}.{name} must be a [low, high] pair of finite numbers with {low:g} "
                                  f"{'<' if name == 'target_distance' else '<='} low <= high <= {high:g}, got "
                                  f"{short_repr(pair)}")
            object.__setattr__(self, name, (float(pair[0]), float(pair[1])))


@dataclass(frozen=True)
class ContextConfig(_Section):
    KEY: ClassVar[str] = "context"

    # K distractors drawn per episode around the target; each adds 4 numbers to the observation ("context").
    context_objects: int = 0
    # "separation": every distractor at one separation (degrees, from the eye at reset) drawn from
    # context_separation_deg (deixis.context.make_scene); "clutter": K objects uniform in the cube of
    # half-side context_clutter_half_size (m) around the target (deixis.context.cluttered_scene).
    context_mode: str = "separation"
    context_separation_deg: tuple[float, ...] = (5.0, 10.0, 20.0, 40.0)
    context_clutter_half_size: float = 0.5
    # The bayes observer that legibility and observer precision read, from this viewpoint and averaged over
    # these eye weights (empty: the viewpoint's own; D29), combined by their mean or by the worst of them ("min":
    # paid only for a gesture that every one of those observers reads right; D38).
    context_viewpoint: str = "facing"
    observer_eye_weights: tuple[float, ...] = ()
    observer_combine: str = "mean"

    RANGES: ClassVar[dict[str, Range]] = {
        "context_objects": Range(0.0, float(MAX_CONTEXT_OBJECTS), integer=True),
        "context_clutter_half_size": positive()}
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"context_mode": CONTEXT_MODES,
                                                     "context_viewpoint": tuple(VIEWPOINTS),
                                                     "observer_combine": OBSERVER_COMBINES}
    LISTS: ClassVar[dict[str, NumberList]] = {
        "context_separation_deg": NumberList("a non-empty list of angles in (0, 180) degrees", lambda v: 0 < v < 180),
        "observer_eye_weights": NumberList("a list of weights in [0, 1] (empty: the viewpoint's own)",
                                           lambda v: 0.0 <= v <= 1.0, allow_empty=True)}


@dataclass(frozen=True)
class ObservationConfig(_Section):
    KEY: ClassVar[str] = "observation"

    # The aim: the pointing ray's unit direction and tip -> target's, in the heading frame (6 numbers; D25).
    observe_aim: bool = False
    # 0 while the target stands, withdrawn_cue once it is withdrawn (1 number; D31). The cue's weights move at
    # the optimiser's pace whatever its value, so a larger value changes the actions sooner (the normaliser
    # clips at ppo.obs_clip, 5).
    observe_withdrawal: bool = False
    withdrawn_cue: float = 1.0
    # The tempo request: the episode's requested rise (s, drawn from goal.rise_s) and the stroke's clock, the
    # time since the movement began over that rise, at most 2 (2 numbers; D41). With it the task's terms pay
    # from the requested rise on (in place of task_onset_s), so that arriving sooner earns nothing. Both numbers
    # are multiplied by tempo_scale: as for withdrawn_cue, a warm-started policy's zero weights on them grow at
    # the optimiser's pace, so larger inputs move the actions sooner.
    observe_tempo: bool = False
    tempo_scale: float = 1.0

    FLAGS: ClassVar[tuple[str, ...]] = ("observe_aim", "observe_withdrawal", "observe_tempo")
    RANGES: ClassVar[dict[str, Range]] = {"withdrawn_cue": positive(), "tempo_scale": positive()}


@dataclass(frozen=True)
class AMPSamplesConfig(_Section):
    KEY: ClassVar[str] = "amp"

    amp_frames: int = 2  # consecutive control-rate frames per discriminator sample
    amp_episode_seconds: float | None = None  # amp mode's episode length: None = the clip's duration
    # Each frame also carries the direction to the target (the policy's, a reference clip's own): design D68
    condition_on_target: bool = False

    FLAGS: ClassVar[tuple[str, ...]] = ("condition_on_target",)
    RANGES: ClassVar[dict[str, Range]] = {"amp_frames": at_least(1), "amp_episode_seconds": positive(optional=True)}


#: The sections of ``SimConfig``, by key.
SECTIONS: dict[str, type] = {"physics": PhysicsConfig, "episode": EpisodeConfig, "reward": RewardConfig,
                             "goal": GoalConfig, "context": ContextConfig, "observation": ObservationConfig,
                             "amp": AMPSamplesConfig}
#: The section of every field (field names are unique across sections).
SECTION_OF: dict[str, str] = {f.name: key for key, cls in SECTIONS.items() for f in fields(cls)}


@dataclass(frozen=True)
class SimConfig:
    """Configuration of ``PointingVecEnv``.

    mode: ``deepmimic`` (reference clip per env, phase input, imitation reward), ``amp`` (no phase; the trainer
    adds the discriminator's style reward) or ``task`` (no reference at all: start at rest, pointing reward only).
    """

    mode: str = "deepmimic"
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    goal: GoalConfig = field(default_factory=GoalConfig)
    context: ContextConfig = field(default_factory=ContextConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    amp: AMPSamplesConfig = field(default_factory=AMPSamplesConfig)

    #: Valid values of every number, as ``section.field`` (deixis.ranges; NaN, infinity and text are refused).
    RANGES: ClassVar[dict[str, Range]] = {f"{key}.{name}": spec for key, cls in SECTIONS.items()
                                          for name, spec in cls.RANGES.items()}

    def __post_init__(self) -> None:
        check_choice("sim.mode", self.mode, MODES)
        for key, cls in SECTIONS.items():
            if not isinstance(getattr(self, key), cls):
                raise DeixisError(f"sim.{key} must be a {cls.__name__}, got {short_repr(getattr(self, key))}")
        if self.episode.withdraw_fraction > 0 and not self.observation.observe_withdrawal:
            raise DeixisError(f"sim.episode.withdraw_fraction = {self.episode.withdraw_fraction:g} needs "
                              "sim.observation.observe_withdrawal: true (a policy cannot retract on a cue it does "
                              "not see)")
        if self.reward.w_legibility > 0 and self.context.context_objects == 0:
            raise DeixisError(f"sim.reward.w_legibility = {self.reward.w_legibility:g} needs "
                              "sim.context.context_objects > 0 (no distractors to be legible among)")
        if self.reward.w_tempo > 0 and not self.observation.observe_tempo:
            raise DeixisError(f"sim.reward.w_tempo = {self.reward.w_tempo:g} needs sim.observation.observe_tempo: "
                              "true (a policy cannot keep a tempo it is not told)")

    @property
    def tracking_weight(self) -> float:
        """``reward.w_tracking``, or where it is None its default by mode: 0.7 in deepmimic, 0 in amp and task."""
        if self.reward.w_tracking is not None:
            return self.reward.w_tracking
        return DEEPMIMIC_TRACKING_WEIGHT if self.mode == "deepmimic" else 0.0

    @property
    def rest_weight(self) -> float:
        """``reward.w_rest``, or where it is None the weight pointing pays with: w_task + w_precision."""
        if self.reward.w_rest is not None:
            return self.reward.w_rest
        return self.reward.w_task + self.reward.w_precision

    @property
    def control_dt(self) -> float:
        return self.physics.timestep * self.physics.substeps

    def with_updates(self, **changes: Any) -> "SimConfig":
        """A copy with fields changed by name (``w_task=0.5``: each name belongs to one section), ``mode``, or
        some fields of a section by mapping (``reward={"w_task": 0.5}``)."""
        d = self.to_dict()
        for name, value in changes.items():
            if name in SECTION_OF:
                d[SECTION_OF[name]][name] = value
            elif name in SECTIONS and isinstance(value, dict):
                d[name].update(value)
            elif name == "mode":
                d[name] = value
            else:
                raise DeixisError(f"unknown key sim.{name}; allowed: mode, {', '.join(SECTIONS)} or a field of one")
        return SimConfig.from_dict(d)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_stored(cls, d: dict[str, Any] | None) -> "SimConfig":
        """The config a policy file or checkpoint recorded: its old form (flat, old key names) is read silently
        (its owner cannot edit it, and it loads as it was trained)."""
        return cls.from_dict(d, note_old_keys=False)

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None, *, note_old_keys: bool = True, where: str = "") -> "SimConfig":
        """Build from a mapping of ``mode`` and sections. The old form (``migrate``) is read too, with a one-line
        ``DeprecatedKeyWarning`` unless ``note_old_keys`` is false (files the user cannot edit)."""
        d = migrate(d, note_old_keys, where)
        unknown = sorted(set(d) - {"mode", *SECTIONS})
        if unknown:
            raise DeixisError(f"unknown key sim.{unknown[0]}; allowed: mode, {', '.join(SECTIONS)}")
        built: dict[str, Any] = {"mode": d["mode"]} if "mode" in d else {}
        for key, section_cls in SECTIONS.items():
            values = {} if d.get(key) is None else d[key]
            if not isinstance(values, dict):
                raise DeixisError(f"sim.{key} must be a mapping of its fields, got {short_repr(values)}")
            allowed = [f.name for f in fields(section_cls)]
            bad = [name for name in values if name not in allowed]
            if bad:
                home = f" (it belongs in sim.{SECTION_OF[bad[0]]})" if bad[0] in SECTION_OF else ""
                raise DeixisError(f"unknown key sim.{key}.{bad[0]}{home}; allowed: {', '.join(allowed)}")
            built[key] = section_cls(**values)
        return cls(**built)


def recorded(d: dict[str, Any] | None) -> dict[str, Any]:
    """The fields a stored config (flat or nested) recorded, by field name, with no defaults filled in: for
    readers that must tell a recorded value from a default (evaluation's held-out guard, ``deixis info``)."""
    d = dict(d or {})
    out = {k: v for k, v in d.items() if k not in SECTIONS or not isinstance(v, dict)}
    for key in SECTIONS:
        if isinstance(d.get(key), dict):
            out.update(d[key])
    return out


def migrate(d: dict[str, Any] | None, note: bool = True, where: str = "", mode: str | None = None) -> dict[str, Any]:
    """``d`` in today's form: fields given flat at the top (the old form) moved into their sections, and the old
    key ``w_imitation`` renamed (it weighed the style reward in amp mode, now ``reward.w_style``, and the
    imitation reward otherwise, now ``reward.w_tracking``; task mode did not use it). ``mode``: the sim mode the
    keys belong to where ``d`` does not say (a file whose base sets it). The changes are noted in one line
    unless ``note`` is false."""
    d = dict(d or {})
    notes, renamed = [], None
    if "w_imitation" in d:
        value = d.pop("w_imitation")
        renamed = {"amp": "w_style", "deepmimic": "w_tracking"}.get(d.get("mode", mode or "deepmimic"))
        reward = d.get("reward") if isinstance(d.get("reward"), dict) else {}
        given = d.get(renamed, reward.get(renamed))
        # (old files store w_tracking 0 beside w_imitation: that is no conflict)
        if renamed is not None and given is not None and not (renamed == "w_tracking" and given in (0, 0.0)):
            raise DeixisError(f"sim.w_imitation and sim.reward.{renamed} are both given; w_imitation is the old "
                              f"name of {renamed}: keep only {renamed}")
        notes.append(f"sim.w_imitation is read as sim.reward.{renamed}" if renamed
                     else "sim.w_imitation is not used in task mode")
        if renamed is not None:
            d[renamed] = value
    flat = [name for name in d if name in SECTION_OF]
    shown = [name for name in flat if name != renamed]
    if shown:
        moved = ", ".join(f"{name} -> {SECTION_OF[name]}.{name}" for name in shown[:3])
        notes.append(f"sim keys given flat are read in their sections ({moved}{', ...' if len(shown) > 3 else ''})")
    if note and notes:
        fix = "rename and nest them" if renamed and shown else "rename it" if renamed else "nest them"
        warnings.warn(f"{where + ': ' if where else ''}{'; '.join(notes)}; {fix} (the old form is deprecated)",
                      DeprecatedKeyWarning, stacklevel=3)
    for name in flat:
        section = d.get(SECTION_OF[name])
        section = dict(section) if isinstance(section, dict) else {}
        section[name] = d.pop(name)
        d[SECTION_OF[name]] = section
    return d


def _number_list(value: Any, accept, allow_empty: bool) -> tuple[float, ...] | None:
    """``value`` as a tuple of floats if it is a list of plain numbers (not booleans) that ``accept`` takes, and
    not empty unless ``allow_empty``; otherwise None (NaN and infinities fail any bounded ``accept``)."""
    if not isinstance(value, (list, tuple)) or not (value or allow_empty):
        return None
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not accept(v) for v in value):
        return None
    return tuple(float(v) for v in value)


__all__ = ["SimConfig", "SECTIONS", "SECTION_OF", "PhysicsConfig", "EpisodeConfig", "RewardConfig", "GoalConfig",
           "ContextConfig", "ObservationConfig", "AMPSamplesConfig", "migrate", "recorded", "CONTROL_HZ",
           "PHYSICS_SUBSTEPS", "BACKENDS", "MODES", "TARGET_SOURCES", "HAND_CHOICES", "CONTEXT_MODES", "OBSERVER_COMBINES",
           "MAX_CONTEXT_OBJECTS"]
