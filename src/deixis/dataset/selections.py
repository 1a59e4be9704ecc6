"""The standard named selections of a dataset, reproducible from a seed.

- ``test``: 12 held-out single-target movements at front targets, 3 per front quadrant where possible. Only
  ``deixis evaluate`` and ``deixis demo`` look at it.
- ``val``: the next 12 of the same draw (3 per front quadrant where possible), disjoint from ``test`` and from
  every training selection: the trainer's periodic evaluation and any tuning look at it instead of ``test``.
- ``test360`` / ``val360``: 24 movements each over the whole space, 3 per quadrant of Table I: the front 12
  are exactly ``test``'s / ``val``'s, the back 12 are drawn from a separate seeded stream
  (``default_rng([seed, 360])``), so that every front selection stays what it was. Both are held out.
- ``train``: every other single-target movement (neither in ``test360`` nor in ``val360``).
- ``front``: the front-target training movements; ``dm32`` > ``dm16`` > ``dm4`` are nested subsets of it,
  spread over the front quadrants (a smaller dataset gives a shorter ``dm32``, which says so); ``amp_fr``: ``front`` cut to the raising phase;
  ``anywhere``: all of ``train`` (front and back targets) cut to the raising phase.
- ``single``, ``selection``, ``point_and_place``: all movements of each task; ``right``, ``left``: single
  movements by hand.
- Only where the dataset has ``sphere`` movements (the synthetic sphere distribution): ``test_sphere`` and
  ``val_sphere``, 3 movements per elevation band (``deixis.pointing.ELEVATION_BANDS``) and side (front, back)
  each, disjoint, from a seeded stream of their own (``default_rng([seed, 29])``); ``train_sphere``: the other
  sphere movements; ``whole``: ``train`` and ``train_sphere`` as whole movements (raise, hold, retraction), the
  references of a style prior that retracts; ``anywhere_sphere``: the same movements cut to the raising phase,
  as ``anywhere`` cuts ``train``.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from deixis.dataset.refs import MovementIndex, MovementRef, Selection
from deixis.pointing import ELEVATION_BANDS, SIDES, elevation_band, quadrant, side

N_TEST = 12
N_VAL = 12
DM_SIZES = (4, 16, 32)
FRONT_QUADRANTS = ("front_left_top", "front_right_top", "front_left_bottom", "front_right_bottom")
BACK_QUADRANTS = ("back_left_top", "back_right_top", "back_left_bottom", "back_right_bottom")
N_BACK = 12  # of each 360 split: 3 per back quadrant
#: The selections that span the whole space (every quadrant), so evaluation reports them per quadrant.
SPLITS_360 = ("test360", "val360")
N_SPHERE_HELD_OUT = 3  # of each sphere split, per elevation band and side
#: The held-out test splits: only ``deixis evaluate`` looks at them, never training or its checks.
TEST_SPLITS = ("test", "test360", "test_sphere")


def _interleave(groups: list[list], rng: np.random.Generator) -> list:
    """Round-robin over shuffled groups, so that any prefix spreads over all of them."""
    pools = [list(rng.permutation(len(g))) for g in groups]
    out = []
    while any(pools):
        for g, pool in zip(groups, pools):
            if pool:
                out.append(g[pool.pop(0)])
    return out


def standard_selections(ds: MovementIndex, seed: int = 0) -> dict[str, Selection]:
    rng = np.random.default_rng(seed)
    refs = ds.movements()
    by_task: dict[str, list[MovementRef]] = defaultdict(list)
    for ref in refs:
        by_task[ds.task(ref.take)].append(ref)
    single = by_task.get("single", [])
    quad = {ref: quadrant(ds.movement_target(ref).position) for ref in single}
    front_groups = [[r for r in single if quad[r] == q] for q in FRONT_QUADRANTS]
    order = _interleave(front_groups, rng)
    test = sorted(order[:N_TEST])
    val = sorted(order[N_TEST:N_TEST + N_VAL])
    held_out = set(test) | set(val)
    front_train = _interleave([[r for r in g if r not in held_out] for g in front_groups], rng)
    # the back halves of test360 / val360: a stream of their own, so the front draws above never move
    back_rng = np.random.default_rng([seed, 360])
    back_groups = [[r for r in single if quad[r] == q] for q in BACK_QUADRANTS]
    back_order = _interleave(back_groups, back_rng)
    test_back = sorted(back_order[:N_BACK])
    val_back = sorted(back_order[N_BACK:2 * N_BACK])
    test360 = sorted(test + test_back)
    val360 = sorted(val + val_back)
    held_out_360 = set(test360) | set(val360)
    train = [r for r in single if r not in held_out_360]
    sel = {
        "train": Selection("train", train, "full", "single-target movements neither in test360 nor in val360"),
        "test": Selection("test", test, "full", f"{len(test)} held-out single-target movements at front targets"),
        "val": Selection("val", val, "full", f"{len(val)} validation movements at front targets (training-time "
                         "checks and tuning), disjoint from train and test"),
        "test360": Selection("test360", test360, "full", f"{len(test360)} held-out single-target movements over the "
                             f"whole space: test's {len(test)} front ones and {len(test_back)} back ones"),
        "val360": Selection("val360", val360, "full", f"{len(val360)} validation movements over the whole space: "
                            f"val's {len(val)} front ones and {len(val_back)} back ones, disjoint from train and test360"),
        "front": Selection("front", sorted(front_train), "full", "front-target training movements"),
    }
    for n in DM_SIZES:
        sub = sorted(front_train[:n])
        short = f" (of {n}: the dataset has no more)" if len(sub) < n else ""
        sel[f"dm{n}"] = Selection(f"dm{n}", sub, "full", f"DM-{n}: {len(sub)} front training movements{short} (nested)")
    sel["amp_fr"] = Selection("amp_fr", sorted(front_train), "raise", "AMP-fr: front training movements, raising phase")
    sel["anywhere"] = Selection("anywhere", list(train), "raise",
                                "anywhere: every training movement (front and back), raising phase")
    for task in ("single", "selection", "point_and_place"):
        sel[task] = Selection(task, list(by_task.get(task, [])), "full", f"all {task} movements")
    if by_task.get("sphere"):
        sel.update(_sphere_selections(ds, by_task["sphere"], train, seed))
    for hand in ("right", "left"):
        sel[hand] = Selection(hand, [r for r in single if ds.movement(r).hand == hand], "full", f"{hand}-hand single movements")
    return sel


def _sphere_selections(ds: MovementIndex, sphere: list[MovementRef], train: list[MovementRef],
                       seed: int) -> dict[str, Selection]:
    """test_sphere / val_sphere (3 per elevation band and side each), train_sphere and whole."""
    rng = np.random.default_rng([seed, 29])
    groups: dict[tuple[str, str], list[MovementRef]] = defaultdict(list)
    for ref in sphere:
        p = ds.movement_target(ref).position
        groups[(elevation_band(p), side(p))].append(ref)
    test, val = [], []
    for key in [(b, fb) for b in ELEVATION_BANDS for fb in SIDES]:
        order = [groups[key][i] for i in rng.permutation(len(groups[key]))]
        test += order[:N_SPHERE_HELD_OUT]
        val += order[N_SPHERE_HELD_OUT:2 * N_SPHERE_HELD_OUT]
    held_out = set(test) | set(val)
    rest = [r for r in sphere if r not in held_out]
    n = N_SPHERE_HELD_OUT
    return {
        "test_sphere": Selection("test_sphere", sorted(test), "full", f"{len(test)} held-out generated movements, {n} "
                                 "per elevation band and side (front, back)"),
        "val_sphere": Selection("val_sphere", sorted(val), "full", f"{len(val)} validation generated movements, {n} per "
                                "elevation band and side, disjoint from test_sphere and training"),
        "train_sphere": Selection("train_sphere", sorted(rest), "full", "generated sphere movements in neither "
                                  "test_sphere nor val_sphere"),
        "whole": Selection("whole", sorted(train + rest), "full", "train and train_sphere, whole movements (raise, "
                           "hold, retraction): a style prior that retracts"),
        "anywhere_sphere": Selection("anywhere_sphere", sorted(train + rest), "raise", "train and train_sphere, "
                                     "raising phase: anywhere's references over the whole sphere"),
    }
