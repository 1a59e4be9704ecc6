"""Motion files from a policy (``deixis generate``): the character's simulated motion toward a target as a
MotionClip, annotated with the target, the movement's phases (measured on the generated motion by our own
segmentation) and the pointing-angle curve, with the stroke optionally timed so that its apex lands at a given
time (a deictic word of an utterance).

Timing (``apex_at``): the policy runs once from rest, the target shown at its first step; its apex (the
segmenter's ``rise_end``, "the apex is reached") comes ``rise`` seconds after that onset. The rest pose is then
held for ``apex_at - rise`` seconds before the rollout, so that the apex lands at ``apex_at``. Prepending rest
rather than starting the rollout later in a longer episode keeps the motion exactly the policy's own: its
observations (and, for DeepMimic policies, the phase of the episode) are those of a rollout from rest, and the
character stands exactly still while it waits (a policy holding rest is not perfectly still). The achieved apex
is measured again on the written motion, with the same definition, and the rest is corrected by whole frames if
the segmenter's measurement moved (it does by a frame at most); the error is what remains, at most half a frame
plus what the segmenter's rest statistics shift.

A whole gesture (``hold``, policies that observe the target's withdrawal only): the target is withdrawn ``hold``
seconds after the apex, and the policy returns to rest; the file ends ``REST_TAIL_S`` after the pointing wrist is
back within ``REST_RADIUS_M`` of its rest position and slower than ``REST_SPEED`` (or ``RETRACT_MAX_S`` after the withdrawal, which a note then
says). The apex is measured on a first rollout without withdrawal; the policy is deterministic, so the second
rollout, with the withdrawal, is the same motion up to that moment.

Phases on a generated motion: the segmenter skips a movement cut by the take's first or last frame, and a
rollout starts the movement at once and usually ends in the hold. The motion is therefore segmented with
analysis padding only (nothing of it is written): its first frame (the rest pose) held for ``ANALYSIS_PAD_S``
before it, or for as long as the motion when that is longer, and after it the motion played backwards (the hand
goes back to rest the way it came) and rest held as long again. The segmenter reads the hand's rest position
from the lowest tenth of the frames, so rest must not be a minority of the padded take: a long hold (a 14 s
motion with a 1 s pad) once made the held pointing pose the "rest", and no movement was found. Times are
reported on the written motion; a phase the padding supplies (a hold that lasts to the file's end has no
``hold_end`` and ``end`` in it) is ``None``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from deixis.analysis.segment import SegmentationConfig, segment_clip, stroke_foot
from deixis.body import HANDS
from deixis.errors import DeixisError, FormatError
from deixis.evaluation.protocol import (CONTROL_HZ, DEFAULT_RISE_S, REST_RADIUS_M, Policy, control_steps,
                                        observes_tempo, observes_withdrawal, policy_rule, qpos_clip,
                                        rollout_from_rest, trained_rise_s, with_rest)
from deixis.evaluation.single import default_hand, object_problem
from deixis.motion.clip import MotionClip, Movement, Target
from deixis.pointing import RULES, pose_pointing_angle, pointing_reward

#: Output formats by ``--format`` name, and the extension each is written with.
FORMATS = {"npz": ".npz", "bvh": ".bvh", "txt": ".txt"}
CSV_REQUIRED = ("name", "x", "y", "z")
CSV_OPTIONAL = ("hand", "apex_at", "hold", "rise")
#: A whole gesture's end: the file ends this long after the wrist is back within this radius of rest (m), or
#: at the latest this long after the withdrawal (s); a hold is at most HOLD_MAX_S.
REST_SPEED = 0.05  # m/s: and the wrist all but still
REST_TAIL_S = 0.5
RETRACT_MAX_S = 3.0
HOLD_MAX_S = 60.0
RISE_MAX_S = 10.0  # the most a rise may be asked (s); a policy takes only the rises it trained on
#: The least rest held before (and after) a generated motion while it is segmented (s); analysis only, never
#: written. It is held for as long as the motion when that is longer.
ANALYSIS_PAD_S = 1.0
PHASES_RULE = ("start, rise_end, hold_end, end: deixis.analysis.segment (default config) on the written motion, "
               f"padded for analysis only with the rest pose held {ANALYSIS_PAD_S:g} s (or as long as the motion, "
               "if longer) before it and the motion played backwards, then rest, after it; apex: the end of the main stroke, where the hand's speed (the segmenter's) "
               "first falls under onset_fraction (5 %) of the stroke's peak (the segmenter's threshold, without its "
               "walk on while the speed falls, which a hand settling slowly into its hold drags to the file's end); None: not in the file (a hold lasting to its end)")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: Rounds of whole-frame correction of the rest before the apex.
_CORRECTIONS = 3


@dataclass
class Request:
    """One motion to generate: a name (the file's stem), target (m), hand, and when its apex should land (s)."""

    name: str
    target: np.ndarray
    hand: str
    apex_at: float | None = None
    line: int | None = None  # its line in a targets CSV
    hold: float | None = None  # s held after the apex before the target is withdrawn; None = no withdrawal
    source: str | None = None  # that CSV
    rise: float | None = None  # s the stroke is asked to take (a tempo request); None = the policy's default

    def where(self) -> str:
        """Where the request came from, for a message: ``targets.csv: line 3: name: `` (nothing for --target)."""
        if self.line is None:
            return ""
        return f"{self.source + ': ' if self.source else ''}line {self.line}: {self.name}: "


@dataclass
class Generated:
    request: Request
    clip: MotionClip
    phases: dict[str, float | None] | None
    rise_time_s: float  # apex after the target's onset, in the policy's rollout from rest
    rest_s: float  # rest held before the rollout
    fell: bool
    notes: list[str] = field(default_factory=list)

    @property
    def apex_s(self) -> float | None:
        return None if self.phases is None else self.phases["apex"]

    @property
    def apex_error_s(self) -> float | None:
        if self.request.apex_at is None or self.apex_s is None:
            return None
        return self.apex_s - self.request.apex_at


# ----- targets CSV ----------------------------------------------------------------------------------
def check_target(target: np.ndarray) -> str | None:
    """Why a target is unusable (the checks of ``--target``), or None."""
    return object_problem(target)


def read_targets_csv(path: str | Path, apex_at: float | None = None, hold: float | None = None,
                     rise: float | None = None) -> list[Request]:
    """The rows of a targets CSV (``name,x,y,z[,hand][,apex_at][,hold][,rise]``), every row checked before any is
    used; a problem is a one-line FormatError naming the file and line. ``apex_at``, ``hold`` and ``rise`` are the
    defaults of empty cells."""
    from deixis.dataset.importer import _number, _rows

    path = Path(path)
    if not path.is_file():
        raise DeixisError(f"--targets {path}: no such file")
    rows = _rows(path, CSV_REQUIRED, CSV_OPTIONAL)
    if not rows:
        raise FormatError(path, "has no rows (columns name,x,y,z[,hand][,apex_at][,hold][,rise])")
    seen: dict[str, int] = {}
    out = []
    for line, row in rows:
        name = row["name"]
        if not _NAME.match(name) or len(name) > 100:
            raise FormatError(path, f"line {line}: name {name!r} is not usable as a file name: use letters, digits, "
                                    "'_', '-' and '.' (starting with a letter or digit, at most 100)")
        if name.lower() in seen:  # case-insensitive: the same file on macOS and Windows
            raise FormatError(path, f"line {line}: duplicate name {name!r} (first on line {seen[name.lower()]})")
        seen[name.lower()] = line
        target = np.array([_number(path, line, row, k) for k in ("x", "y", "z")])
        problem = check_target(target)
        if problem:
            raise FormatError(path, f"line {line}: target {name!r} ({', '.join(f'{v:g}' for v in target)}) {problem}")
        hand = row.get("hand") or default_hand(target)
        if hand not in HANDS:
            raise FormatError(path, f"line {line}: hand {hand!r} of {name!r} must be left or right (or empty: the "
                                    "target's side)")
        at = _number(path, line, row, "apex_at") if row.get("apex_at") else apex_at
        if at is not None and not 0 < at <= 600:
            raise FormatError(path, f"line {line}: apex_at {at:g} s of {name!r} must be over 0 and at most 600 s")
        held = _number(path, line, row, "hold") if row.get("hold") else hold
        if held is not None and not 0 <= held <= HOLD_MAX_S:
            raise FormatError(path, f"line {line}: hold {held:g} s of {name!r} must be between 0 and {HOLD_MAX_S:g} s")
        asked = _number(path, line, row, "rise") if row.get("rise") else rise
        if asked is not None and not 0 < asked <= RISE_MAX_S:
            raise FormatError(path, f"line {line}: rise {asked:g} s of {name!r} must be over 0 and at most "
                                    f"{RISE_MAX_S:g} s")
        out.append(Request(name, target, hand, at, line, held, str(path), asked))
    return out


# ----- motion and its measurement -------------------------------------------------------------------
def _analysis_padded(clip: MotionClip) -> tuple[MotionClip, int]:
    """The clip with rest held before it and itself played backwards (then rest) after it; and the pad (frames):
    ``ANALYSIS_PAD_S`` or the clip's length, whichever is longer, so that rest is at least half the take."""
    pad = max(int(round(ANALYSIS_PAD_S * clip.fps)), clip.n_frames)
    idx = np.concatenate([np.zeros(pad, int), np.arange(clip.n_frames), np.arange(clip.n_frames - 2, -1, -1),
                          np.zeros(pad, int)])
    padded = MotionClip(clip.fps, clip.root_pos[idx], clip.root_quat[idx], clip.joints[idx])
    return padded, pad


def measure_phases(clip: MotionClip, hand: str) -> dict[str, float | None] | None:
    """The pointing movement's phases (s) on ``clip`` (``PHASES_RULE``): start, rise_end, hold_end and end by
    our segmentation, and the apex, where the main stroke ends; None for a phase not in the clip. None when no
    movement of ``hand`` starts in the clip."""
    padded, pad = _analysis_padded(clip)
    rate, t0, last = clip.fps, pad / clip.fps, clip.n_frames - 1
    seg = segment_clip(padded)
    for m in seg.movements:
        if m.hand != hand or not m.start - t0 < clip.duration:
            continue
        v = seg.signals[hand].motion
        i0 = max(int(round(m.start * rate)), pad)
        i1 = min(int(round(m.rise_end * rate)), pad + last)
        if i1 <= i0:
            return None
        i = stroke_foot(v, i0, i1, SegmentationConfig().onset_fraction)  # at the latest the segmenter's rise_end

        def inside(t: float) -> float | None:  # a boundary at the last frame is where the padding begins
            t = t - t0
            return round(max(t, 0.0), 9) if t < clip.duration - 0.5 / rate else None

        apex = inside(i / rate)
        return {"start": inside(m.start) or 0.0, "rise_end": inside(m.rise_end), "apex": apex,
                "hold_end": inside(m.hold_end), "end": inside(m.end)}
    return None


def pointing_angles_deg(clip: MotionClip, hand: str, target: np.ndarray) -> dict[str, np.ndarray]:
    """The pointing angle (degrees, per frame) of ``clip`` under every rule of ``pointing.RULES``."""
    pose = clip.fk()
    return {rule: np.degrees(pose_pointing_angle(pose, hand, target, rule)) for rule in RULES}


def after_onset(phases: dict[str, float | None] | None, onset: float) -> dict[str, float | None] | None:
    """``phases`` with none before the target's ``onset``: the character stands exactly still until then (held
    rest), and a segmenter's start found a frame or two earlier is its smoothing, not movement."""
    if phases is None:
        return None
    return {k: None if v is None else round(max(v, onset), 9) for k, v in phases.items()}


def _annotated(clip: MotionClip, request: Request, phases: dict | None, meta: dict, rule: str) -> MotionClip:
    """``clip`` with the target (onset: the rollout's start), the movement and the meta; the angle curve and
    the reward under ``rule`` (the policy's own), and the angle under every rule."""
    onset = meta["rest_s"]
    target = Target(request.name, request.target, onset)
    movements = []
    if phases is not None and phases["apex"] is not None:
        end = clip.duration
        movements = [Movement(request.hand, phases["start"], phases["apex"],
                              end if phases["hold_end"] is None else phases["hold_end"],
                              end if phases["end"] is None else phases["end"], request.name)]
    angles = pointing_angles_deg(clip, request.hand, request.target)
    full_meta = {
        **meta,
        "phases": phases,
        "phases_rule": PHASES_RULE + "; no phase before the target's onset; the movement annotation's rise_end is "
                                     "the apex, a hold_end or end not in the file is its last frame",
        "pointing_rule": rule,
        "pointing_angle_deg": [round(float(a), 4) for a in angles[rule]],
        "pointing_reward": [round(float(r), 5) for r in pointing_reward(np.radians(angles[rule]))],
        "pointing_angle_deg_by_rule": {r: [round(float(a), 4) for a in curve] for r, curve in angles.items()},
    }
    return MotionClip(clip.fps, clip.root_pos, clip.root_quat, clip.joints, [target], movements, [],
                      source=f"deixis generate ({meta['policy']})", meta=full_meta)


def _asked_rises(policy: Policy, requests: list[Request]) -> np.ndarray | None:
    """Each request's asked rise (s; ``DEFAULT_RISE_S`` where it asks none) for a policy told its tempo, None
    for one that is not; a rise asked of a policy that takes none, or outside the rises it trained on, is refused."""
    asked = [r for r in requests if r.rise is not None]
    if not observes_tempo(policy):
        if asked:
            raise DeixisError(f"{asked[0].where()}--rise: policy {policy.name} takes no tempo request (it was not "
                              "trained to observe a requested rise, sim.observation.observe_tempo); leave out the "
                              "rise or use a policy trained with it")
        return None
    low, high = trained_rise_s(policy)
    for r in asked:
        if not low - 1e-9 <= r.rise <= high + 1e-9:
            raise DeixisError(f"{r.where()}--rise {r.rise:g} s is outside the rises policy {policy.name} trained on "
                              f"({low:g} to {high:g} s); ask for one in that range")
    return np.array([DEFAULT_RISE_S if r.rise is None else r.rise for r in requests])


def generate(policy: Policy, requests: list[Request], duration: float, fps: float = CONTROL_HZ,
             progress: bool = False) -> list[Generated]:
    """Run ``policy`` from rest toward every request's target (one batched rollout of ``duration`` s), and make
    each motion at ``fps``, with rest before it so that its apex lands at the request's ``apex_at``. An
    ``apex_at`` earlier than the policy's apex can come, or a motion without a movement to time, is refused
    (a DeixisError naming the request) before anything is returned."""
    from tqdm import tqdm

    steps = control_steps(duration)
    rule = policy_rule(policy)
    targets, hands = np.stack([r.target for r in requests]), [r.hand for r in requests]
    asked_rise = _asked_rises(policy, requests)
    roll = rollout_from_rest(policy, targets, hands, np.full(len(requests), duration), np.full(len(requests), steps),
                             rise=asked_rise)
    holding = np.array([r.hold is not None for r in requests])
    withdrawn = np.full(len(requests), np.inf)  # s after the target's onset
    if holding.any():
        if not observes_withdrawal(policy):
            raise DeixisError(f"--hold: policy {policy.name} was not trained to retract (it does not observe the "
                              "target's withdrawal, sim.observation.observe_withdrawal); leave out --hold or use a policy "
                              "trained with it")
        for i in np.flatnonzero(holding):
            phases = measure_phases(qpos_clip(roll.qpos[i], 1.0 / roll.dt), requests[i].hand)
            if phases is None or phases["apex"] is None:
                raise DeixisError(f"{requests[i].name}: the policy's motion shows no apex within {duration:g} s, so "
                                  "--hold has nothing to hold; try a longer --duration")
            withdrawn[i] = phases["apex"] + requests[i].hold
        durations = np.maximum(np.where(holding, withdrawn + RETRACT_MAX_S, duration), duration)
        roll = rollout_from_rest(policy, targets, hands, durations, np.array([control_steps(d) for d in durations]),
                                 withdraw=withdrawn, rise=asked_rise)
    out = []
    for i, req in enumerate(tqdm(requests, desc="generate", unit="motion", disable=not progress)):
        where = req.where()
        flag = "apex_at" if req.line is not None else "--apex-at"
        motion = qpos_clip(roll.qpos[i], 1.0 / roll.dt)
        notes = ["the character fell"] if roll.fell[i] else []
        if holding[i]:
            motion, back = _until_rest(motion, req.hand, withdrawn[i])
            if not back:
                notes.append(f"the hand was not back within {REST_RADIUS_M * 100:g} cm of rest {RETRACT_MAX_S:g} s "
                             "after the withdrawal")
        if abs(fps - motion.fps) > 1e-9:
            motion = motion.resample(fps)
        phases = measure_phases(motion, req.hand)
        if phases is None or phases["apex"] is None:
            if req.apex_at is not None:
                raise DeixisError(f"{where}the policy's motion toward this target shows no pointing movement with an "
                                  f"apex within {duration:g} s (the segmenter finds none); {flag} cannot be met; "
                                  "try a longer --duration")
            notes.append("no pointing movement with an apex found in the motion")
            rise, frames, clip = float("nan"), 0, motion
        else:
            rise = phases["apex"]
            frames, clip = 0, motion
            if req.apex_at is not None:
                if req.apex_at < rise - 0.5 / fps:
                    raise DeixisError(f"{where}{flag} {req.apex_at:g} s is too early: this policy's apex comes "
                                      f"{rise:.3f} s after the target's onset (from rest); the earliest possible "
                                      f"{flag} is {rise:.3f} s")
                frames, clip, phases = _timed(motion, req, rise, fps)
        phases = after_onset(phases, frames / fps)
        meta = {"generated_by": "deixis generate", "policy": policy.name, "target": [float(v) for v in req.target],
                "hand": req.hand, "duration_s": float(duration), "fps": float(fps), "rest_s": frames / fps,
                "rise_time_s": None if np.isnan(rise) else float(rise), "apex_at_s": req.apex_at,
                "apex_s": None if phases is None else phases["apex"], "fell": bool(roll.fell[i]), "notes": notes,
                "hold_s": req.hold, "rise_asked_s": None if asked_rise is None else float(asked_rise[i]),
                "withdrawn_s": None if not holding[i] else float(frames / fps + withdrawn[i])}
        result = Generated(req, clip, phases, rise, frames / fps, bool(roll.fell[i]), notes)
        meta["apex_error_s"] = result.apex_error_s
        result.clip = _annotated(clip, req, phases, meta, rule)
        out.append(result)
    return out


def _until_rest(motion: MotionClip, hand: str, withdrawn: float) -> tuple[MotionClip, bool]:
    """``motion`` cut ``REST_TAIL_S`` after the ``hand``'s wrist is back within ``REST_RADIUS_M`` of its rest
    position and slower than ``REST_SPEED``, after the withdrawal at ``withdrawn`` s (uncut when it never is);
    and whether it was."""
    from deixis.body import humanoid, wrist_positions

    h = humanoid()
    rest = wrist_positions(h.rest_pose()[None], hand)[0]
    wrist = wrist_positions(motion.joints, hand)  # relative to a standing root, as the rest position is
    t = np.arange(motion.n_frames) / motion.fps
    speed = np.linalg.norm(np.gradient(wrist, 1.0 / motion.fps, axis=0), axis=-1)
    back = np.flatnonzero((t > withdrawn) & (np.linalg.norm(wrist - rest, axis=-1) <= REST_RADIUS_M)
                          & (speed < REST_SPEED))
    if not len(back):
        return motion, False
    last = min(motion.n_frames, int(back[0] + round(REST_TAIL_S * motion.fps)) + 1)
    return MotionClip(motion.fps, motion.root_pos[:last], motion.root_quat[:last], motion.joints[:last]), True


def _timed(motion: MotionClip, req: Request, rise: float, fps: float) -> tuple[int, MotionClip, dict]:
    """Rest frames before ``motion`` that put its measured apex nearest ``req.apex_at``: a first guess from the
    rise time, corrected by whole frames on the measurement (a few rounds; the best one is kept)."""
    frames = max(0, int(round((req.apex_at - rise) * fps)))
    best = None
    tried: set[int] = set()
    for _ in range(_CORRECTIONS):
        if frames in tried:
            break
        tried.add(frames)
        clip = with_rest(motion, frames) if frames else motion
        phases = measure_phases(clip, req.hand)
        if phases is None or phases["apex"] is None:
            break
        error = phases["apex"] - req.apex_at
        if best is None or abs(error) < abs(best[0]):
            best = (error, frames, clip, phases)
        frames = max(0, frames - int(round(error * fps)))
    if best is None:
        raise DeixisError(f"{req.where() or req.name + ': '}the segmenter finds no apex on the timed motion; try another apex time")
    return best[1], best[2], best[3]


def write_all(results: list[Generated], paths: list[Path], progress: bool = False) -> None:
    """Write every motion by its path's extension, all moved into place together at the end: a failure or
    Ctrl-C part way leaves every earlier file as it was (``fileio.atomic_paths``)."""
    from tqdm import tqdm

    from deixis.fileio import atomic_paths
    from deixis.motion.io import save

    with atomic_paths(paths) as tmps:
        for result, tmp in zip(tqdm(results, desc="write", unit="file", disable=not progress), tmps):
            save(result.clip, tmp)
