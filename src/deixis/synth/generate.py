"""Generate the synthetic pointing dataset: targets, hands, apex poses, movements, continuous 120 Hz takes
with speech, the ground-truth file and the standard selections. Same seed, same bytes.

Three distributions: ``paper`` (the default; the paper's Table I structure and Table II kinematics, unchanged
since generator version 5), ``sphere`` (version 6): the paper's movements with skewed strokes, plus
single-target movements (task ``sphere``) at elevations from -75 to +75 degrees from the eye all around the
body, which the paper's recordings lack (docs/design.md D31), and ``sighting`` (version 7): the paper's
movements and targets with sighting apexes, the arm extended and the head leaning onto it so that the arm line
and the eye-fingertip line agree (D43)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from deixis.body import humanoid, wrist_positions
from deixis.dataset.folder import Dataset
from deixis.dataset.staging import check_destination, staged_folder
from deixis.errors import DeixisError
from deixis.motion.clip import MotionClip, Movement, SpeechEvent, Target
from deixis.pointing import elevation_band, elevation_deg, quadrant, side
from deixis.synth.version import DISTRIBUTION_VERSIONS
from deixis.synth import targets as tg
from deixis.synth.kinematics import (
    Desired,
    MovementPlan,
    RisePath,
    hand_stats,
    path_length,
    plan_movement,
    retract_unit_peak,
)
from deixis.synth.pose import ApexPose, ApexSolver, solve_vias
from deixis.synth.table2 import desired_for

FPS = 120.0
#: Elbow bend at the apex, per hand: the non-dominant arm is held a little less extended.
ELBOW_BEND = {"right": (np.deg2rad(35), np.deg2rad(55)), "left": (np.deg2rad(45), np.deg2rad(65))}
#: The sighting distribution's elbow bend: the arm extended along the line of sight.
SIGHTING_ELBOW_BEND = (np.deg2rad(5.0), np.deg2rad(15.0))
AIM_NOISE = (np.deg2rad(1.0), np.deg2rad(2.6))
EYE_RAY_LIMIT = np.deg2rad(2.95)
SINGLE_PER_TAKE = 9
N_SELECTION_TAKES, TRIALS_PER_SELECTION = 3, 5
N_PLACE_TAKES, TRIALS_PER_PLACE = 3, 4
REST_GAP = (0.8, 1.6)  # s of rest between movements
LEAD_IN = 1.0  # s of rest at the start and end of a take
REACTION = (0.35, 0.9)  # s from a target's onset to the hand leaving rest
DISTRIBUTIONS = tuple(DISTRIBUTION_VERSIONS)
#: The sphere distribution's streams of random numbers (besides the seed's own): its targets, hands and apexes,
#: and its stroke skews. The paper part draws what it always drew, in the same order.
SPHERE_STREAM, SKEW_STREAM = 29, 291
#: The sighting distribution's own stream (per movement): its apexes and plans. The paper's draws are made and
#: discarded beside it, so that its targets, takes and selections are the paper distribution's, movement for
#: movement (what is held out of one is held out of the other).
SIGHTING_STREAM = 37
#: Where the sphere distribution's main stroke peaks in speed, as a share of it: mean, sd, and clip range. Set so
#: that the wrist's measured time to peak (a 5% onset window on the generated takes) comes out near 0.39 +- 0.08,
#: as in 135 real VR pointing trials (docs/design.md D31); the paths' own asymmetry adds the rest of the spread.
PEAK_AT = (0.38, 0.05, (0.25, 0.5))


@dataclass
class PlannedMovement:
    """One generated movement before it is placed in a take."""

    task: str
    target_id: str
    target: np.ndarray
    hand: str
    apex: ApexPose
    plan: MovementPlan
    want: Desired
    other: np.ndarray | None = None  # the target not chosen, in a selection trial


def _solve_apex(solver: ApexSolver, target: np.ndarray, hand: str, rng: np.random.Generator) -> ApexPose:
    """Apex pose; a solve that misses the eye-fingertip tolerance is retried with another elbow bend."""
    best = None
    for _ in range(4):
        apex = solver.solve(target, hand, rng.uniform(*ELBOW_BEND[hand]), rng.uniform(*AIM_NOISE), rng)
        if best is None or apex.eye_ray_angle < best.eye_ray_angle:
            best = apex
        if apex.eye_ray_angle <= EYE_RAY_LIMIT:
            break
    return best


def _sighting_apex(solver: ApexSolver, target: np.ndarray, hand: str, rng: np.random.Generator) -> ApexPose:
    """A sighting apex toward ``target``: the best eye-fingertip solve of four elbow bends (the target stays)."""
    tries = [solver.solve(target, hand, rng.uniform(*SIGHTING_ELBOW_BEND), rng.uniform(*AIM_NOISE), rng)
             for _ in range(4)]
    return min(tries, key=lambda apex: apex.eye_ray_angle)


def _side_hand(rng: np.random.Generator, p: np.ndarray, cross_prob: float = 0.2) -> str:
    """Hand for a selection or placing target: its side's, the right one sometimes crossing to the front left."""
    if p[1] < 0:
        return "right"
    return "right" if (p[0] > 0 and rng.random() < cross_prob) else "left"


def _speech(words: list[str], anchors: dict[int, float], rng: np.random.Generator) -> list[SpeechEvent]:
    """Word events with the anchored words (index -> time) starting just before their stroke's apex."""
    out = []
    lengths = [rng.uniform(0.14, 0.3) for _ in words]
    first = min(anchors)
    t = anchors[first] - 0.1 - sum(lengths[:first]) - 0.03 * first
    for k, (word, length) in enumerate(zip(words, lengths)):
        if k in anchors:
            t = max(t, anchors[k] - 0.1)
        out.append(SpeechEvent(word, round(t, 4), round(t + length, 4)))
        t += length + 0.03
    return out


def _assemble(events: list[tuple[float, PlannedMovement]], total: float, rest: np.ndarray):
    """Joints of a take: rest everywhere except inside the movements placed at their start times."""
    h = humanoid()
    n = int(round(total * FPS)) + 1
    t = np.arange(n) / FPS
    joints = np.tile(rest, (n, 1))
    for start, pm in events:
        m = (t >= start) & (t <= start + pm.plan.duration)
        joints[m] = pm.plan.joints(t[m] - start)
    root_pos, root_quat = h.standing_root()
    return np.tile(root_pos, (n, 1)), np.tile(root_quat, (n, 1)), joints


def _movement(start: float, pm: PlannedMovement) -> Movement:
    p = pm.plan
    return Movement(pm.hand, start, start + p.rise_time, start + p.rise_time + p.hold_time, start + p.duration, pm.target_id)


def generate_dataset(out: str | Path, seed: int = 0, progress: bool = True, force: bool = False,
                     distribution: str = "paper") -> Dataset:
    """Write the synthetic dataset of ``distribution`` ("paper", "sphere" or "sighting") to ``out`` (atomically)
    and return it opened."""
    from tqdm import tqdm

    if distribution not in DISTRIBUTIONS:
        raise DeixisError(f"unknown synthetic distribution {distribution!r}; choose one of {', '.join(DISTRIBUTIONS)}")
    sphere = distribution == "sphere"
    check_destination(out, force)
    rng = np.random.default_rng(seed)
    sphere_rng = np.random.default_rng([seed, SPHERE_STREAM])
    h = humanoid()
    rest = h.rest_pose()
    # The paper's movements keep the paper distribution's posture model (and so its random draws) in both
    # distributions; the generated sphere movements bend toward low targets.
    sighting = distribution == "sighting"
    solvers = {"paper": ApexSolver(), "sphere": ApexSolver(hip_bend=True) if sphere else None,
               "sighting": ApexSolver(sighting=True) if sighting else None}

    singles = tg.single_targets(rng)
    hands = tg.choose_hands(rng, [p for p, _ in singles])
    extra = []  # (task, trial number, its two target positions)
    for k in range(N_SELECTION_TAKES * TRIALS_PER_SELECTION):
        quads = rng.choice(list(tg.QUADRANT_COUNTS), size=2, replace=False)
        pair = [tg.sample_target(rng, str(q)) for q in quads]
        extra.append(("selection", k, pair))
    for k in range(N_PLACE_TAKES * TRIALS_PER_PLACE):
        quads = rng.choice(list(tg.QUADRANT_COUNTS), size=2, replace=False)
        extra.append(("point_and_place", k, [tg.sample_target(rng, str(q)) for q in quads]))

    # A job: (task, target id, target position, hand, the other target of a selection trial or None).
    jobs = [("single", f"t{i + 1:02d}", p, hand, None) for i, ((p, _), hand) in enumerate(zip(singles, hands))]
    for task, k, pair in extra:
        prefix = "s" if task == "selection" else "p"
        if task == "selection":
            chosen = int(rng.integers(2))
            jobs.append((task, f"{prefix}{k + 1:02d}{'ab'[chosen]}", pair[chosen], _side_hand(rng, pair[chosen]),
                         pair[1 - chosen]))
        else:
            for j, p in enumerate(pair):
                jobs.append((task, f"{prefix}{k + 1:02d}{'ab'[j]}", p, _side_hand(rng, p), None))
    if sphere:
        for k, (p, _, _) in enumerate(tg.sphere_targets(sphere_rng)):
            jobs.append(("sphere", f"u{k + 1:03d}", p, _side_hand(sphere_rng, p), None))

    # Progress in steps: one per apex pose, one per hand group's Table II fit and plans, one per take.
    n_sphere = sum(j[0] == "sphere" for j in jobs)
    n_takes = -(-len(singles) // SINGLE_PER_TAKE) + N_SELECTION_TAKES + N_PLACE_TAKES + -(-n_sphere // SINGLE_PER_TAKE)
    bar = tqdm(total=len(jobs) + 4 + n_takes, desc="synthetic dataset", unit="step", disable=not progress)
    apexes, vias, lengths, retract = [], [], [], []
    sighted: list[tuple[ApexPose, np.ndarray]] = []  # the sighting distribution's apexes and vias
    for k, (task, tid, p, hand, other) in enumerate(jobs):
        job_rng = sphere_rng if task == "sphere" else rng
        solver = solvers["sphere" if task == "sphere" else "paper"]
        apex = _solve_apex(solver, p, hand, job_rng)
        while apex.eye_ray_angle > EYE_RAY_LIMIT:  # out of this arm's reach along the ray: move the target
            if task == "sphere":  # within its elevation band and side
                p = tg.sphere_target(sphere_rng, elevation_band(p), side(p))
            else:
                p = tg.sample_target(rng, quadrant(p))
            apex = _solve_apex(solver, p, hand, job_rng)
        jobs[k] = (task, tid, p, hand, other)
        via = solve_vias(solver, hand, rest, apex.joints, n=1)[0]
        if sighting:  # the paper's apex sets the timing (Table II's fit), the sighting apex the pose
            own = _sighting_apex(solvers["sighting"], p, hand, np.random.default_rng([seed, SIGHTING_STREAM, k]))
            sighted.append((own, solve_vias(solvers["sighting"], hand, rest, own.joints, n=1)[0]))
        apexes.append(apex)
        retract.append(retract_unit_peak(rest, apex.joints, hand))
        vias.append(via)
        lengths.append(path_length(RisePath(rest, apex.joints, hand, via).main(np.linspace(0, 1, 64)), hand))
        bar.update(1)
    lengths = np.array(lengths)
    retract = np.array(retract)

    # Table II governs the single-target movements exactly; the other tasks draw from the same tables.
    desired: list[Any] = [None] * len(jobs)
    groups = [("single",), ("selection", "point_and_place")] + ([("sphere",)] if sphere else [])
    for group in groups:
        for hand in ("right", "left"):
            idx = [i for i, j in enumerate(jobs) if j[0] in group and j[3] == hand]
            if idx:
                group_rng = sphere_rng if group == ("sphere",) else rng
                for i, d in zip(idx, desired_for(group_rng, hand, lengths[idx], retract[idx], fit=group == ("single",))):
                    desired[i] = d
            bar.update(1)
    if sphere:
        mean, sd, (lo, hi) = PEAK_AT
        peaks = np.clip(np.random.default_rng([seed, SKEW_STREAM]).normal(mean, sd, len(jobs)), lo, hi)
    else:
        peaks = np.full(len(jobs), 0.5)
    planned = []
    for i, (task, tid, p, hand, other) in enumerate(jobs):
        pose = apexes[i]
        if task == "sphere":
            plan = plan_movement(rest, apexes[i].joints, vias[i], hand, desired[i], sphere_rng, peak_at=float(peaks[i]))
        elif sphere:
            # The paper part draws exactly what the paper distribution draws (its symmetric plan, discarded), so
            # that the takes are laid out alike and every (take, index) selection holds the same movements in
            # both datasets: a movement held out of one is held out of the other. Its own skewed plan draws from
            # a stream of its own.
            plan_movement(rest, apexes[i].joints, vias[i], hand, desired[i], rng)
            plan = plan_movement(rest, apexes[i].joints, vias[i], hand, desired[i],
                                 np.random.default_rng([seed, SKEW_STREAM, i]), peak_at=float(peaks[i]))
        elif sighting:  # as for the sphere's paper part: the paper's plan is drawn and discarded
            plan_movement(rest, apexes[i].joints, vias[i], hand, desired[i], rng)
            pose, via = sighted[i]
            plan = plan_movement(rest, pose.joints, via, hand, desired[i],
                                 np.random.default_rng([seed, SIGHTING_STREAM, len(jobs) + i]))
        else:
            plan = plan_movement(rest, apexes[i].joints, vias[i], hand, desired[i], rng)
        planned.append(PlannedMovement(task, tid, p, hand, pose, plan, desired[i], other))

    with staged_folder(out, force=force) as tmp:
        if sphere:
            extra = {"distribution": "sphere"}
            name = f"synthetic-sphere-seed{seed}"
            about = ("SYNTHETIC pointing dataset generated by deixis.synth (sphere distribution): the paper's "
                     "movements with skewed strokes, plus generated movements (task 'sphere') at elevations from "
                     "-75 to +75 degrees from the eye that the paper's recordings lack; not real motion capture")
        elif distribution == "sighting":
            extra, name = {"distribution": "sighting"}, f"synthetic-sighting-seed{seed}"
            about = ("SYNTHETIC pointing dataset generated by deixis.synth (sighting distribution): the paper's "
                     "movements and targets with sighting apexes (the arm extended, the head leaning onto it, so "
                     "that the arm line and the eye-fingertip line agree); not real motion capture")
        else:  # the paper distribution's index stays byte for byte what version 5 wrote
            extra, name = {}, f"synthetic-seed{seed}"
            about = ("SYNTHETIC pointing dataset generated by deixis.synth: the structure and statistics of the "
                     "paper's recordings, not real motion capture")
        ds = Dataset.create(tmp, name=name, synthetic=True, seed=seed, generator="deixis.synth",
                            generator_version=DISTRIBUTION_VERSIONS[distribution], description=about, **extra)
        truth = _write_takes(ds, planned, rng, rest, bar, sphere_rng if sphere else None)
        ds.make_standard_selections(seed)
        ds.save()
        ds.write_ground_truth(truth)
    bar.close()
    return Dataset.open(out)


def _write_takes(ds: Dataset, planned: list[PlannedMovement], rng: np.random.Generator, rest: np.ndarray,
                 bar: Any, sphere_rng: np.random.Generator | None) -> dict[str, Any]:
    """Place the movements in continuous takes with rest, targets and speech; write them; return the truth.
    The sphere movements' takes come last and draw from ``sphere_rng`` (None for the paper distribution)."""
    truth_moves = []
    single = [pm for pm in planned if pm.task == "single"]
    order = rng.permutation(len(single))
    takes: list[tuple[str, str, list[list[PlannedMovement]]]] = []
    for k in range(0, len(order), SINGLE_PER_TAKE):
        takes.append((f"single_{k // SINGLE_PER_TAKE + 1:02d}", "single", [[single[i]] for i in order[k:k + SINGLE_PER_TAKE]]))
    sel = [pm for pm in planned if pm.task == "selection"]
    for k in range(N_SELECTION_TAKES):
        takes.append((f"selection_{k + 1:02d}", "selection", [[pm] for pm in sel[k * TRIALS_PER_SELECTION:(k + 1) * TRIALS_PER_SELECTION]]))
    place = [pm for pm in planned if pm.task == "point_and_place"]
    for k in range(N_PLACE_TAKES):
        trials = place[2 * k * TRIALS_PER_PLACE:2 * (k + 1) * TRIALS_PER_PLACE]
        takes.append((f"place_{k + 1:02d}", "point_and_place", [trials[j:j + 2] for j in range(0, len(trials), 2)]))
    sph = [pm for pm in planned if pm.task == "sphere"]
    if sph and sphere_rng is not None:
        order = sphere_rng.permutation(len(sph))
        for k in range(0, len(order), SINGLE_PER_TAKE):
            takes.append((f"sphere_{k // SINGLE_PER_TAKE + 1:02d}", "sphere",
                          [[sph[i]] for i in order[k:k + SINGLE_PER_TAKE]]))

    for name, task, trials in takes:
        rng_take = sphere_rng if task == "sphere" else rng
        t = LEAD_IN
        events, movements, targets, speech = [], [], [], []
        for trial in trials:
            onset = t
            t += rng_take.uniform(*REACTION)
            anchors = {}
            for j, pm in enumerate(trial):
                t = round(t * FPS) / FPS  # movements start on a frame
                events.append((t, pm))
                mv = _movement(t, pm)
                movements.append(mv)
                anchors[j] = mv.rise_end
                t = mv.end + (rng_take.uniform(0.2, 0.4) if j + 1 < len(trial) else rng_take.uniform(*REST_GAP))
            if task == "selection":
                other_id = trial[0].target_id[:-1] + ("b" if trial[0].target_id.endswith("a") else "a")
                pair = sorted([(trial[0].target_id, trial[0].target), (other_id, trial[0].other)])
                targets += [Target(tid, p, round(onset, 4)) for tid, p in pair]
                speech += _speech(["I", "want", "that", "one"], {2: anchors[0]}, rng_take)
            elif task == "point_and_place":
                targets += [Target(pm.target_id, pm.target, round(onset, 4)) for pm in trial]
                speech += _speech(["put", "this", "one", "there"], {1: anchors[0], 3: anchors[1]}, rng_take)
            else:
                targets.append(Target(trial[0].target_id, trial[0].target, round(onset, 4)))
                speech += _speech(["I", "want", "that", "one"], {2: anchors[0]}, rng_take)
        total = t - REST_GAP[0] + LEAD_IN
        root_pos, root_quat, joints = _assemble(events, total, rest)
        clip = MotionClip(FPS, root_pos, root_quat, joints, targets, movements, speech,
                          source="synthetic (deixis.synth)", meta={"synthetic": True})
        ds.add_take(name, clip, task, movement_source="generator")
        wrists = {hand: wrist_positions(joints, hand) for hand in ("right", "left")}
        for k, ((start, pm), mv) in enumerate(zip(events, movements)):
            st = hand_stats(wrists[pm.hand], FPS, mv.start, mv.rise_end, mv.end)
            d = pm.want
            truth_moves.append({
                "take": name, "index": k, "task": task, "target_id": pm.target_id,
                "target": [round(float(v), 6) for v in pm.target], "quadrant": quadrant(pm.target), "hand": pm.hand,
                "crossover": bool((pm.hand == "right") != (pm.target[1] < 0)),
                "movement": mv.to_dict(),
                "measured": {"duration": st.duration, "rise_time": st.rise_time, "peak_speed": st.peak_speed,
                             "mean_speed": st.mean_speed},
                "wanted": {"duration": d.duration, "rise_time": d.rise_time, "peak_speed": d.peak_speed,
                           "mean_speed": d.mean_speed},
                "hover_time": pm.plan.hover_time, "main_bell": pm.plan.main_bell, "bump": pm.plan.path.bump,
                "elbow": pm.apex.elbow, "aim_noise": pm.apex.aim_noise, "eye_ray_angle": pm.apex.eye_ray_angle,
                "forearm_angle": pm.apex.forearm_angle, "apex_joints": [round(float(v), 6) for v in pm.apex.joints],
                # the sphere distribution's own fields (the paper distribution's file stays as version 5 wrote it)
                **({"elevation_deg": round(float(elevation_deg(pm.target)[0]), 3), "band": elevation_band(pm.target),
                    "peak_at": round(pm.plan.peak_at, 4)} if sphere_rng is not None else {}),
            })
        bar.update(1)
    return {"format_version": 1, "synthetic": True, "fps": FPS, "movements": truth_moves,
            "notes": "angles in radians, times in seconds from the take's start, speeds in m/s of the wrist body"}
