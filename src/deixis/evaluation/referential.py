"""Referential accuracy computed (Table V's numbers): does an observer pick the intended object when the
target stands among distractors? (docs/design.md, "Referential accuracy"). This module makes the targets,
scenes and hold poses, reads them with the observers and returns the results with their CIs
(``referential_results``); ``evaluation.referential_report`` writes them as JSON, Markdown and figures.

- **Targets**: the held-out movements' targets (the ``test`` selection, 12, each with its recorded hand) and
  targets drawn uniformly from the front region (``SimConfig().goal.target_region``, ``numpy`` seed
  ``REGION_SEED``), ``DEFAULT_TARGETS`` in all. Region targets have no recorded movement: policies are rolled
  out from rest to them with the hand on the target's side (``evaluation.single.default_hand``) for
  ``DEFAULT_DURATION_S``; to held-out targets they run for the recorded movement's full duration. The ground
  truth row covers only the recorded movements.
- **The pose that is read**: the pose at the hold, the step at which the pointing fingertip is farthest from
  where it started (the stroke's apex), for policies and recordings alike. Not the step of maximum pointing
  reward: on the recordings the forearm rule's reward peaks outside the hold (often while the arm rises or
  falls, when the forearm sweeps across the target), where the eye-fingertip line is 15-50 degrees off; at the
  apex it is 1-3 degrees off, and the apex lies in the annotated hold of all 12 test movements.
- **Scenes**: per target and separation (5, 10, 20, 40 degrees as seen from the rest pose's eye) K = 4
  distractors evenly spread around the eye -> target axis at distances jittered +-10% (``deixis.context``),
  seeded per target and separation; every row (policies, ground truth) is judged on the same scenes. A
  policy that observes distractors (``sim.context.context_objects`` > 0) is rolled out once per separation with that
  scene's distractors in its observation, and judged on the pose it holds in view of them; a policy blind to
  the scene is rolled out once and its one pose judged against every scene.
- **Observers**: ``arm``, ``eye``, ``bayes`` (``deixis.observer``, literature defaults) from one viewpoint
  (default ``facing``).
- **Numbers** per row, observer and separation: accuracy (the observer's choice is the target), legibility
  (the posterior of the target; 0 or 1 for the deterministic ``arm`` and ``eye`` readers, so equal to their
  accuracy), n; ci95 of the accuracy: Wilson score interval; of the legibility: bootstrap percentile
  interval (``BOOTSTRAP`` resamples of the targets, seed 0).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from deixis.body import Pose, humanoid
from deixis.context import DEFAULT_DISTRACTORS, DISTANCE_JITTER, SEPARATIONS_DEG, make_scene, rest_eye
from deixis.errors import DeixisError
from deixis.evaluation.protocol import (CONTROL_HZ, EvalEpisode, Policy, apex_index, context_slots,
                                        robust_stats, rollout_from_rest)
from deixis.evaluation.report import GROUND_TRUTH
from deixis.evaluation.single import DEFAULT_DURATION_S, default_hand
from deixis.observer import (ANGULAR_SD_DEG, DEFAULT_VIEWPOINT, OBSERVERS, VERTICAL_BIAS_DEG, VIEWPOINTS,
                             arm_direction, choice, eye_direction, hand_points, legibility, object_angles, observe,
                             reading_ray, viewpoint)
from deixis.parallel import each

#: Targets per policy: 400 keeps every Wilson 95 % interval at most 0.098 wide (at 200, up to 0.14), the
#: width the issue "Legible to every observer" asks of a published accuracy (docs/design.md D67).
DEFAULT_TARGETS = 400
REGION_SEED = 0
SCENE_SEED = 0
BOOTSTRAP = 2000
POSE_READ = ("the pose at the hold: the step at which the pointing fingertip is farthest from where it started "
             "(the stroke's apex), for policies and recordings alike")


@dataclass
class RefTarget:
    label: str
    target: np.ndarray
    hand: str
    duration: float
    steps: int
    recorded: bool


def region_box() -> np.ndarray:
    from deixis.sim import SimConfig  # the sim's default front region (sim sits below evaluation)

    return np.asarray(SimConfig().goal.target_region, float)


def referential_targets(episodes: list[EvalEpisode], n_targets: int = DEFAULT_TARGETS, seed: int = REGION_SEED,
                        dt: float = 1.0 / CONTROL_HZ) -> list[RefTarget]:
    """The held-out episodes' targets first (at most ``n_targets``), then region targets up to ``n_targets``."""
    if n_targets < 1:
        raise DeixisError(f"--referential-targets must be at least 1, got {n_targets}")
    out = [RefTarget(ep.label, np.asarray(ep.target, float), ep.hand, ep.duration, ep.steps("full", dt), True)
           for ep in episodes[:n_targets]]
    extra = n_targets - len(out)
    if extra > 0:
        box = region_box()
        points = np.random.default_rng(seed).uniform(box[:, 0], box[:, 1], size=(extra, 3))
        steps = max(4, int(round(DEFAULT_DURATION_S / dt)))
        out += [RefTarget(f"region {i}", p, default_hand(p), DEFAULT_DURATION_S, steps, False)
                for i, p in enumerate(points)]
    return out


def scene_seed(seed: int) -> int:
    """The scenes' seed for a region seed: ``SCENE_SEED`` for seed 0, far from it for others (a scene's own seed
    adds 1000 per target and 1 per separation, so neighbouring seeds would share scenes)."""
    return SCENE_SEED + 10_000_000 * int(seed)


def build_scenes(targets: list[RefTarget], separations=SEPARATIONS_DEG, k: int = DEFAULT_DISTRACTORS,
                 seed: int = SCENE_SEED, view: str = DEFAULT_VIEWPOINT) -> dict[float, list]:
    eye = rest_eye()
    return {sep: [make_scene(t.target, sep, k, seed=seed + 1000 * i + j, eye=eye, view=view, hand=t.hand)
                  for i, t in enumerate(targets)] for j, sep in enumerate(separations)}


def read(pose: Pose, hands: list[str], scenes: list, observer: str, view: str, eye_weight: float | None = None
         ) -> tuple[np.ndarray, np.ndarray]:
    """Per target: whether ``observer`` picks the target (N,) and the target's posterior (N,); ``eye_weight``
    overrides the viewpoint's weight of the eye line in the ``bayes`` reading."""
    n = len(hands)
    correct, legib = np.zeros(n, bool), np.zeros(n)
    objects = np.stack([s.objects for s in scenes])
    intended = np.array([s.target_index for s in scenes])
    for hand in sorted(set(hands)):
        idx = np.flatnonzero(np.array(hands) == hand)
        p = observe(pose[idx], hand, objects[idx], observer, view, eye_weight=eye_weight)
        correct[idx] = choice(p) == intended[idx]
        legib[idx] = legibility(p, intended[idx])
    return correct, legib


def wilson(successes: int, n: int, z: float = 1.959963984540054) -> list[float]:
    """Wilson score interval of a binomial proportion."""
    if n == 0:
        return [float("nan"), float("nan")]
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    lo = 0.0 if successes == 0 else max(0.0, centre - half)  # exact at the ends (rounding would miss them)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return [float(lo), float(hi)]


def bootstrap_ci(values: np.ndarray, resamples: int = BOOTSTRAP, seed: int = 0) -> list[float]:
    """Percentile bootstrap 95% interval of a mean."""
    values = np.asarray(values, float)
    if len(values) == 0:
        return [float("nan"), float("nan")]
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), size=(resamples, len(values)))].mean(axis=1)
    return [float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))]


def score(correct: np.ndarray, legib: np.ndarray) -> dict:
    n = int(len(correct))
    k = int(np.sum(correct))
    return {"accuracy": k / n if n else float("nan"), "legibility": float(np.mean(legib)) if n else float("nan"),
            "ci95": {"accuracy": wilson(k, n), "legibility": bootstrap_ci(legib)}, "n": n}


#: The fingertip "holds" while it stays within this distance (m) of where it is at the apex.
HOLD_RADIUS_M = 0.03
GESTURE_FEATURES = ("arm_extension_m", "arm_eye_angle_deg", "apex_time_s", "hold_s")


def gesture_features(shoulder: np.ndarray, eye: np.ndarray, tip: np.ndarray, dt: float) -> dict[str, float]:
    """How one gesture (positions (T, 3) over time) is made, at its apex: the shoulder -> fingertip distance,
    the angle between the arm line and the eye line through the fingertip (0: the arm lies on the eye line),
    when the apex comes, and how long the fingertip stays within ``HOLD_RADIUS_M`` of it."""
    i = apex_index(tip)
    arm, sight = tip[i] - shoulder[i], tip[i] - eye[i]
    cos = np.dot(arm, sight) / max(np.linalg.norm(arm) * np.linalg.norm(sight), 1e-12)
    near = np.linalg.norm(tip - tip[i], axis=-1) < HOLD_RADIUS_M
    return {"arm_extension_m": float(np.linalg.norm(arm)), "arm_eye_angle_deg": float(np.degrees(np.arccos(
        np.clip(cos, -1.0, 1.0)))), "apex_time_s": float(i * dt), "hold_s": float(near.sum() * dt)}


def _gesture_of(sequence: Pose, hands: list[str], steps: list[int], dt: float) -> list[dict[str, float]]:
    """gesture_features of each of N sequences (Pose arrays (N, T, ...)), sequence i over its first steps[i] + 1."""
    h = humanoid()
    out = []
    for i, (hand, n) in enumerate(zip(hands, steps)):
        out.append(gesture_features(sequence.body_pos[i, : n + 1, h.body(f"{hand}_shoulder")],
                                    sequence.site_pos[i, : n + 1, h.site("eye")],
                                    sequence.site_pos[i, : n + 1, h.site(f"{hand}_fingertip")], dt))
    return out


def summarize_gestures(gestures: list[dict[str, float]]) -> dict[str, float]:
    """Medians of each gesture feature, and n."""
    return {**{k: round(float(np.median([g[k] for g in gestures])), 3) for k in GESTURE_FEATURES},
            "n": len(gestures)}


def hold_poses_of_policy(policy: Policy, targets: list[RefTarget], nthread: int = 1,
                         context: np.ndarray | None = None) -> tuple[Pose, dict]:
    """Roll ``policy`` out from rest to every target at once (one env each); its pose at each hold.
    ``context`` (N, k, 3): the distractors in each env's observation (policies with context slots)."""
    h = humanoid()
    roll = rollout_from_rest(policy, np.stack([t.target for t in targets]), [t.hand for t in targets],
                             np.array([t.duration for t in targets]), np.array([t.steps for t in targets]), nthread,
                             context)
    q = roll.qpos  # (N, T + 1, 35), held at its last value after an episode ended
    every = h.fk(q[..., 0:3], q[..., 3:7], q[..., 7:])
    hold = np.array([apex_index(every.site_pos[i, : t.steps + 1, h.site(f"{t.hand}_fingertip")])
                     for i, t in enumerate(targets)])
    rows = np.arange(len(targets))
    pose = every[rows, hold]
    rewards = np.where(np.isfinite(roll.rewards), roll.rewards, -np.inf)
    info = {"r_max_mean": float(np.mean(rewards.max(axis=1))), "r_at_hold_mean": float(np.mean(rewards[rows, hold])),
            "fall_rate": float(np.mean(roll.fell)), "hold_time_s_mean": float(np.mean(hold) * roll.dt),
            "gestures": _gesture_of(every, [t.hand for t in targets], [t.steps for t in targets], roll.dt)}
    return pose, info


def hold_poses_of_recordings(episodes: list[EvalEpisode], dt: float = 1.0 / CONTROL_HZ
                             ) -> tuple[Pose, list[dict[str, float]]]:
    """The recorded movements' poses at their hold (the same rule as for policies, sampled at the control rate),
    and each movement's gesture_features."""
    h = humanoid()
    frames, gestures = [], []
    for ep in episodes:
        times = np.arange(int(np.floor(ep.duration / dt + 1e-9)) + 1) * dt
        sampled = ep.reference.sample(times)
        every = h.fk(*sampled)
        tips = every.site_pos[:, h.site(f"{ep.hand}_fingertip")]
        i = apex_index(tips)
        frames.append(every[i : i + 1])
        gestures.append(gesture_features(every.body_pos[:, h.body(f"{ep.hand}_shoulder")],
                                         every.site_pos[:, h.site("eye")], tips, dt))
    return Pose.concatenate(frames), gestures


def reading_errors_deg(pose: Pose, hands: list[str], targets: np.ndarray, observer: str, view: str) -> np.ndarray:
    """Angle (degrees) at the fingertip between each read ray and its target (N,)."""
    out = np.zeros(len(hands))
    for hand in sorted(set(hands)):
        idx = np.flatnonzero(np.array(hands) == hand)
        origin, direction = reading_ray(pose[idx], hand, observer, view)
        out[idx] = np.degrees(object_angles(origin, direction, targets[idx][:, None, :])[:, 0])
    return out


def _errors(pose: Pose, hands: list[str], targets: np.ndarray, view: str) -> dict:
    """Median and quartiles of each observer's reading error (degrees): how far the read ray misses the target."""
    out = {}
    for observer in OBSERVERS:
        e = reading_errors_deg(pose, hands, targets, observer, view)
        out[observer] = {"median": round(float(np.median(e)), 2), "q25": round(float(np.percentile(e, 25)), 2),
                         "q75": round(float(np.percentile(e, 75)), 2), "n": int(len(e))}
    return out


def _per_separation(poses: Pose | dict[float, Pose], hands: list[str], scenes: dict[float, list], observer: str,
                    view: str, eye_weight: float | None = None) -> dict:
    """One observer's accuracy and legibility per separation (keyed in whole degrees); ``poses``: one pose per
    target for every scene, or per separation the poses held in view of that separation's scenes (context-aware
    policies)."""
    out = {}
    for sep, scene_list in scenes.items():
        pose = poses[sep] if isinstance(poses, dict) else poses
        out[str(int(round(sep)))] = score(*read(pose, hands, scene_list, observer, view, eye_weight))
    return out


#: Eye weights at which the ``bayes`` reading is scored again on the same held poses. No study we found fits the
#: weight a facing observer gives the eye line (its 0.5 is a placeholder), so the report shows how much each
#: row's accuracy depends on it, from the pure arm reading (0) to the pure eye reading (1).
EYE_WEIGHTS = (0.0, 0.25, 0.5, 0.75, 1.0)


#: The observer x viewpoint matrix whose minimum is the headline (docs/design.md D35): the two deterministic
#: readers and the ``bayes`` reading at every weight of ``EYE_WEIGHTS``, each from every viewpoint. In this model
#: the ``arm`` and ``eye`` readings do not depend on the viewpoint (their three columns are equal); the viewpoint
#: changes the ``bayes`` reading's arm cue (no vertical bias behind the shoulder).
MATRIX_OBSERVERS = ("arm", "eye") + tuple(f"bayes w={w:g}" for w in EYE_WEIGHTS)
MATRIX_VIEWPOINTS = tuple(VIEWPOINTS)


def _matrix_reader(observer: str) -> tuple[str, float | None]:
    """(observer, eye weight) of a ``MATRIX_OBSERVERS`` name."""
    if observer.startswith("bayes w="):
        return "bayes", float(observer.split("=", 1)[1])
    return observer, None


def observer_matrix(poses: Pose | dict[float, Pose], hands: list[str], scenes: dict[float, list]) -> dict:
    """Accuracy and legibility per matrix observer, viewpoint and separation."""
    out = {}
    for observer in MATRIX_OBSERVERS:
        reader, w = _matrix_reader(observer)
        out[observer] = {view: _per_separation(poses, hands, scenes, reader, view, w) for view in MATRIX_VIEWPOINTS}
    return out


def worst_case(matrix: dict) -> dict:
    """Per separation, the matrix cell with the lowest accuracy: {accuracy, observer, viewpoint, ci95 (Wilson),
    n, tied}. Ties go to the lower legibility, then to the first in matrix order; ``tied`` lists every
    [observer, viewpoint] of equal accuracy."""
    cells = [(observer, view, by_sep) for observer, by_view in matrix.items() for view, by_sep in by_view.items()]
    out = {}
    for sep in cells[0][2]:
        observer, view, by_sep = min(cells, key=lambda c: (c[2][sep]["accuracy"], c[2][sep]["legibility"]))
        entry = by_sep[sep]
        out[sep] = {"accuracy": entry["accuracy"], "observer": observer, "viewpoint": view,
                    "ci95": entry["ci95"]["accuracy"], "n": entry["n"],
                    "tied": [[o, v] for o, v, b in cells if b[sep]["accuracy"] == entry["accuracy"]]}
    return out


CUE_ANGLES = ("arm_eye_deg", "arm_target_deg", "eye_target_deg")


def cue_angles_deg(pose: Pose, hands: list[str], targets: np.ndarray) -> dict[str, np.ndarray]:
    """Per pose (N,), in degrees: the angle between the arm line (shoulder -> fingertip, without the observers'
    vertical bias) and the eye -> fingertip line, and each line's angle at the fingertip to the target."""
    out = {key: np.zeros(len(hands)) for key in CUE_ANGLES}
    for hand in sorted(set(hands)):
        idx = np.flatnonzero(np.array(hands) == hand)
        tip = hand_points(pose[idx], hand)["fingertip"]
        arm, sight = arm_direction(pose[idx], hand, 0.0), eye_direction(pose[idx], hand)
        out["arm_eye_deg"][idx] = np.degrees(object_angles(tip, arm, (tip + sight)[:, None, :])[:, 0])
        out["arm_target_deg"][idx] = np.degrees(object_angles(tip, arm, targets[idx][:, None, :])[:, 0])
        out["eye_target_deg"][idx] = np.degrees(object_angles(tip, sight, targets[idx][:, None, :])[:, 0])
    return out


def cue_agreement(poses: Pose | dict[float, Pose], hands: list[str], targets: np.ndarray) -> dict:
    """Mean, median, p90 and n of each cue angle, per separation for poses held in view of each separation's
    scene ("any": one pose for every separation)."""
    by_sep = poses if isinstance(poses, dict) else {"any": poses}
    out = {}
    for sep, pose in by_sep.items():
        angles = cue_angles_deg(pose, hands, targets)
        out["any" if sep == "any" else str(int(round(sep)))] = {
            key: {k: (v if k == "n" else round(v, 2)) for k, v in robust_stats(a).items() if k != "sd"}
            for key, a in angles.items()}
    return out


def matrix_views(matrix: dict, view: str) -> tuple[dict, dict]:
    """From the matrix, what one viewpoint's observers read: per observer (``arm``, ``eye``, ``bayes`` at the
    viewpoint's own eye weight) and per ``bayes`` eye weight (``EYE_WEIGHTS``), each by separation."""
    weight = viewpoint(view).eye_weight
    scores = {"arm": matrix["arm"][view], "eye": matrix["eye"][view], "bayes": matrix[f"bayes w={weight:g}"][view]}
    return scores, {f"{w:g}": matrix[f"bayes w={w:g}"][view] for w in EYE_WEIGHTS}


def policy_hold_poses(policy: Policy, targets: list[RefTarget], scenes: dict[float, list], nthread: int = 1
                      ) -> tuple[Pose | dict[float, Pose], dict]:
    """The policy's hold poses: one rollout for a policy blind to the scene, else one per separation, each
    target with that scene's distractors in the policy's observation (what it would see at that separation)."""
    slots = context_slots(policy)
    if slots == 0:
        return hold_poses_of_policy(policy, targets, nthread)
    poses, infos = {}, []
    for sep, scene_list in scenes.items():
        distractors = np.stack([s.distractors for s in scene_list])
        if distractors.shape[1] > slots:
            raise DeixisError(f"the scenes hold {distractors.shape[1]} distractors but the policy observes at most "
                              f"{slots}; evaluate with at most {slots} distractors")
        poses[sep], info = hold_poses_of_policy(policy, targets, nthread, distractors)
        infos.append(info)
    merged = {key: float(np.mean([i[key] for i in infos])) for key in infos[0] if key != "gestures"}
    return poses, {**merged, "rollouts": len(infos), "scene_in_observation": True,
                   "gestures": {sep: i["gestures"] for sep, i in zip(scenes, infos)}}


def _gesture_rows(gestures: list | dict, index: list[int] | None = None) -> dict[str, dict]:
    """gesture summaries keyed by separation ("any": a policy blind to the scene gestures alike for all)."""
    pick = (lambda g: g) if index is None else (lambda g: [g[i] for i in index])
    if isinstance(gestures, dict):
        return {str(int(round(sep))): summarize_gestures(pick(g)) for sep, g in gestures.items()}
    return {"any": summarize_gestures(pick(gestures))}


def _pooled(poses: Pose | dict[float, Pose], hands: list[str], targets: np.ndarray
            ) -> tuple[Pose, list[str], np.ndarray]:
    """Poses, hands and targets for reading errors: per-separation poses pooled, their targets repeated."""
    if not isinstance(poses, dict):
        return poses, hands, targets
    return Pose.concatenate(list(poses.values())), hands * len(poses), np.concatenate([targets] * len(poses))


def referential_results(policies: list[Policy], names: list[str], episodes: list[EvalEpisode],
                        n_targets: int = DEFAULT_TARGETS, view: str = DEFAULT_VIEWPOINT,
                        separations=SEPARATIONS_DEG, k: int = DEFAULT_DISTRACTORS, seed: int = REGION_SEED,
                        synthetic: bool = True, progress=None, nthread: int = 1,
                        ray_address: str | None = None) -> dict:
    """Every row's (the recordings', each policy's) referential accuracy, legibility, cue agreement, reading
    errors and gestures with how they were made: the payload of referential.json. ``ray_address`` (``""``: a
    local cluster) rolls the policies out as Ray tasks, one per policy."""
    viewpoint(view)  # refuse an unknown viewpoint before any work
    say = progress or (lambda _msg: None)
    targets = referential_targets(episodes, n_targets, seed)
    recorded = [i for i, t in enumerate(targets) if t.recorded]
    hands = [t.hand for t in targets]
    scenes = build_scenes(targets, separations, k, scene_seed(seed), view)
    rec_scenes = {sep: [s[i] for i in recorded] for sep, s in scenes.items()}
    rec_hands = [hands[i] for i in recorded]
    all_targets = np.stack([t.target for t in targets])
    rec_targets = all_targets[recorded]
    results, results_recorded, rollouts, timing, errors = {}, {}, {}, {}, {}
    by_weight, by_weight_recorded, matrix, matrix_recorded = {}, {}, {}, {}
    start = time.perf_counter()
    gt_pose, gt_gestures = hold_poses_of_recordings(episodes[: len(recorded)])
    gestures = {GROUND_TRUTH: {"recorded": _gesture_rows(gt_gestures)}}
    cues = {GROUND_TRUTH: {"recorded": cue_agreement(gt_pose, rec_hands, rec_targets)}}
    matrix_recorded[GROUND_TRUTH] = matrix[GROUND_TRUTH] = observer_matrix(gt_pose, rec_hands, rec_scenes)
    scores, by_weight[GROUND_TRUTH] = matrix_views(matrix[GROUND_TRUTH], view)
    results[GROUND_TRUTH] = {**scores, "worst": worst_case(matrix[GROUND_TRUTH])}
    errors[GROUND_TRUTH] = {"recorded": _errors(gt_pose, rec_hands, rec_targets, view)}
    results_recorded[GROUND_TRUTH], by_weight_recorded[GROUND_TRUTH] = results[GROUND_TRUTH], by_weight[GROUND_TRUTH]
    timing[GROUND_TRUTH] = round(time.perf_counter() - start, 2)

    def hold(item):
        i, policy, name = item
        if ray_address is None:
            say(f"referential [{i}/{len(policies)}] {name}: rolling out to {len(targets)} targets at once "
                f"({len(recorded)} recorded, {len(targets) - len(recorded)} region)")
        t0 = time.perf_counter()
        return policy_hold_poses(policy, targets, scenes, nthread), time.perf_counter() - t0

    if ray_address is not None:
        say(f"referential: {len(policies)} policies as Ray tasks, each to {len(targets)} targets")
    held = each(hold, [(i, p, n) for i, (p, n) in enumerate(zip(policies, names), start=1)], ray_address,
                "referential rollout of", names)
    for i, (policy, name, ((poses, info), seconds)) in enumerate(zip(policies, names, held), start=1):
        t0 = time.perf_counter() - seconds  # the rollout's own time, wherever it ran
        rec = np.array(recorded, int)
        rec_poses = {sep: p[rec] for sep, p in poses.items()} if isinstance(poses, dict) else poses[rec]
        matrix[name] = observer_matrix(poses, hands, scenes)
        scores, by_weight[name] = matrix_views(matrix[name], view)
        results[name] = {**scores, "worst": worst_case(matrix[name])}
        results_recorded[name], by_weight_recorded[name] = {}, {}
        if recorded:
            matrix_recorded[name] = observer_matrix(rec_poses, rec_hands, rec_scenes)
            scores, by_weight_recorded[name] = matrix_views(matrix_recorded[name], view)
            results_recorded[name] = {**scores, "worst": worst_case(matrix_recorded[name])}
        cues[name] = {"all": cue_agreement(poses, hands, all_targets),
                      **({"recorded": cue_agreement(rec_poses, rec_hands, rec_targets)} if recorded else {})}
        errors[name] = {"all": _errors(*_pooled(poses, hands, all_targets), view)}
        if recorded:
            errors[name]["recorded"] = _errors(*_pooled(rec_poses, rec_hands, rec_targets), view)
        timing[name] = round(time.perf_counter() - t0, 2)
        gestures[name] = {"all": _gesture_rows(info["gestures"]),
                          **({"recorded": _gesture_rows(info["gestures"], recorded)} if recorded else {})}
        rollouts[name] = {k: v for k, v in info.items() if k != "gestures"}
        say(f"referential [{i}/{len(policies)}] {name}: done in {timing[name]:.1f} s")
    box = region_box()
    vp = viewpoint(view)
    payload = {
        "synthetic_data": synthetic,
        "viewpoint": {"name": vp.name, "offset_m": list(vp.offset), "eye_weight": vp.eye_weight,
                      "arm_bias": vp.arm_bias, "note": vp.note},
        "observers": {"arm": f"shoulder->fingertip line tilted up {VERTICAL_BIAS_DEG} deg, nearest object",
                      "eye": "eye->fingertip line, nearest object",
                      "bayes": f"von Mises-Fisher around the mixture (1-w)*arm + w*eye (w = {vp.eye_weight}), "
                               f"sd {ANGULAR_SD_DEG} deg, uniform prior"},
        "separations_deg": [float(s) for s in separations], "distractors": k, "distance_jitter": DISTANCE_JITTER,
        "pose_read": POSE_READ,
        "targets": {"total": len(targets), "recorded": len(recorded), "region": len(targets) - len(recorded),
                    "region_box": box.tolist(), "region_seed": seed, "scene_seed": scene_seed(seed),
                    "region_duration_s": DEFAULT_DURATION_S,
                    "ground_truth": "the recorded movements only"},
        "ci95": {"accuracy": "Wilson score interval",
                 "legibility": f"bootstrap percentile interval, {BOOTSTRAP} resamples, seed 0"},
        "results": results,
        "results_recorded": results_recorded,
        "worst_note": "results.<row>.worst.<separation>: the lowest accuracy over observer_matrix (every observer "
                      "from every viewpoint), the headline; ci95 its Wilson interval; ties go to the lower "
                      "legibility, then to the first in matrix order, and tied lists every cell of equal accuracy",
        "observer_matrix": {
            "observers": list(MATRIX_OBSERVERS), "viewpoints": list(MATRIX_VIEWPOINTS),
            "note": "results.<row>.<observer>.<viewpoint>.<separation> = {accuracy, legibility, ci95, n}; "
                    "'bayes w=W' is the bayes reading with eye weight W. In this model the arm and eye readings "
                    "do not depend on the viewpoint; the viewpoint sets whether the bayes reading's arm cue "
                    "carries the vertical bias (not behind the shoulder)",
            "results": matrix, "results_recorded": matrix_recorded},
        "cue_agreement": cues,
        "cue_agreement_note": "at the apex, in degrees: arm_eye_deg between the arm line (shoulder -> fingertip, "
                              "without the observers' vertical bias) and the eye -> fingertip line (0: the cues "
                              "agree), arm_target_deg and eye_target_deg each line's angle at the fingertip to "
                              "the target; mean, median, p90 and n over the targets, per separation for "
                              "policies that observe the distractors",
        "reading_error_deg": errors,
        "gesture": gestures,
        "gesture_note": f"medians over the targets of each gesture at its apex: arm_extension_m shoulder -> "
                        f"fingertip, arm_eye_angle_deg between the arm line and the eye line through the "
                        f"fingertip, apex_time_s from the start, hold_s the time the fingertip stays within "
                        f"{HOLD_RADIUS_M * 100:.0f} cm of its apex position; per separation for policies that "
                        f"observe the distractors (any: the same gesture for every separation)",
        "eye_weight_sensitivity": {
            "observer": "bayes", "weights": list(EYE_WEIGHTS), "default": vp.eye_weight,
            "note": f"the bayes reading scored again on the same held poses with the eye line's weight w set to "
                    f"each value (0: the arm line, 1: the eye line); the {vp.name} viewpoint's default is "
                    f"{vp.eye_weight:g}" + (" (a placeholder: no fitted weight found)" if vp.name == "facing" else ""),
            "results": by_weight, "results_recorded": by_weight_recorded},
        "rollouts": rollouts,
        "seconds": timing,
    }
    return payload
