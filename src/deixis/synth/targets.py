"""Where the synthetic targets are and which hand points at each: the paper's Table I counts, exactly.

Targets stand 1.5-4 m from the actor (horizontal distance), spread evenly inside each quadrant; "top"
targets are above SHOULDER_HEIGHT and "bottom" ones below it. The right hand points at every target on the
right, the left hand at most on the left, and the dominant right hand crosses over for some front-left
targets near the midline, which gives the paper's 51 right / 32 left.
"""

from __future__ import annotations

import numpy as np

from deixis.body import SHOULDER_HEIGHT
from deixis.paper import TABLE_I_COUNTS, TABLE_I_HANDS
from deixis.pointing import ELEVATION_BANDS, SIDES, elevation_band, quadrant, rest_eye, side as side_of

#: Table I: single-target counts per quadrant, and per hand (deixis.paper).
QUADRANT_COUNTS = TABLE_I_COUNTS
N_RIGHT_HAND = TABLE_I_HANDS["right"]
N_LEFT_HAND = TABLE_I_HANDS["left"]
DISTANCE_RANGE = (1.5, 4.0)  # m, horizontal distance from the actor
FRONT_AZIMUTH = (np.deg2rad(12), np.deg2rad(80))  # |azimuth| of front targets
BACK_AZIMUTH = (np.deg2rad(100), np.deg2rad(150))  # |azimuth| of back targets (the feet stay planted)
TOP_HEIGHT = (SHOULDER_HEIGHT + 0.05, 1.7)
BOTTOM_HEIGHT = (0.05, SHOULDER_HEIGHT - 0.1)
#: Crossover preference: the right hand takes front-left targets with weight exp(-azimuth / this).
CROSSOVER_AZIMUTH_SCALE = np.deg2rad(25)
#: ... and prefers raised targets (reaching across the body is easier above the other arm).
CROSSOVER_TOP_WEIGHT = 3.0


def sample_target(rng: np.random.Generator, quad: str, u: np.ndarray | None = None) -> np.ndarray:
    """A target position in quadrant ``quad``; ``u`` (3 numbers in [0, 1)) places it, random when None."""
    fb, lr, tb = quad.split("_")
    u = rng.random(3) if u is None else np.asarray(u)
    lo, hi = FRONT_AZIMUTH if fb == "front" else BACK_AZIMUTH
    az = (lo + u[0] * (hi - lo)) * (1.0 if lr == "left" else -1.0)
    dist = DISTANCE_RANGE[0] + u[1] * (DISTANCE_RANGE[1] - DISTANCE_RANGE[0])
    zlo, zhi = TOP_HEIGHT if tb == "top" else BOTTOM_HEIGHT
    z = zlo + u[2] * (zhi - zlo)
    p = np.array([dist * np.cos(az), dist * np.sin(az), z])
    assert quadrant(p) == quad
    return p


def stratified_unit(rng: np.random.Generator, n: int) -> np.ndarray:
    """n points in [0, 1)^3, one per stratum on each axis (Latin hypercube): even coverage of a quadrant."""
    cols = [(rng.permutation(n) + rng.random(n)) / n for _ in range(3)]
    return np.stack(cols, axis=1)


def single_targets(rng: np.random.Generator) -> list[tuple[np.ndarray, str]]:
    """(position, quadrant) of the 83 single-target movements, quadrant by quadrant in Table I's order."""
    out = []
    for quad, n in QUADRANT_COUNTS.items():
        for u in stratified_unit(rng, n):
            out.append((sample_target(rng, quad, u), quad))
    return out


def choose_hands(rng: np.random.Generator, positions: list[np.ndarray]) -> list[str]:
    """Right for targets on the right; left for those on the left except a few front-left crossovers."""
    right_side = [i for i, p in enumerate(positions) if p[1] < 0]
    front_left = [i for i, p in enumerate(positions) if p[1] >= 0 and p[0] >= 0]
    n_cross = N_RIGHT_HAND - len(right_side)
    if not (0 <= n_cross <= len(front_left)):
        raise ValueError(f"cannot reach {N_RIGHT_HAND} right-hand movements with {len(right_side)} right targets")
    az = np.array([np.arctan2(positions[i][1], positions[i][0]) for i in front_left])
    top = np.array([positions[i][2] >= SHOULDER_HEIGHT for i in front_left])
    weight = np.exp(-az / CROSSOVER_AZIMUTH_SCALE) * np.where(top, CROSSOVER_TOP_WEIGHT, 1.0)
    cross = set(rng.choice(front_left, size=n_cross, replace=False, p=weight / weight.sum()).tolist())
    return ["right" if (i in cross or p[1] < 0) else "left" for i, p in enumerate(positions)]


#: The sphere distribution: movements per (elevation band, side) where side is front or back.
SPHERE_PER_GROUP = 14
SPHERE_ELEVATION = (-75.0, 75.0)  # degrees from the rest eye
SPHERE_FRONT_AZIMUTH = (0.0, 90.0)  # |azimuth|, degrees
SPHERE_BACK_AZIMUTH = (90.0, 150.0)  # |azimuth|: the feet stay planted, as for the paper's back targets
SPHERE_RANGE = (0.8, 4.0)  # m from the eye along the ray
FLOOR_CLEARANCE = 0.03  # m: a ray that meets the floor sooner puts its target on the floor


def sphere_target(rng: np.random.Generator, band: str, side: str) -> np.ndarray:
    """A target whose elevation from the rest eye lies in ``band`` (clipped to ``SPHERE_ELEVATION``), on the
    ``side`` ("front"/"back"); a ray that reaches the floor first ends on the floor (the floor at one's feet)."""
    lo, hi = ELEVATION_BANDS[band]
    lo, hi = max(lo, SPHERE_ELEVATION[0]), min(hi, SPHERE_ELEVATION[1])
    az_lo, az_hi = SPHERE_FRONT_AZIMUTH if side == "front" else SPHERE_BACK_AZIMUTH
    eye = rest_eye()
    while True:
        el = np.radians(rng.uniform(lo, hi))
        az = np.radians(rng.uniform(az_lo, az_hi)) * rng.choice([-1.0, 1.0])
        d = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        r = rng.uniform(*SPHERE_RANGE)
        if eye[2] + r * d[2] < FLOOR_CLEARANCE:
            r = (eye[2] - FLOOR_CLEARANCE) / -d[2]
        p = eye + r * d
        if elevation_band(p) == band and side_of(p) == side:  # azimuth 90 exactly is front
            return p


def sphere_targets(rng: np.random.Generator) -> list[tuple[np.ndarray, str, str]]:
    """(position, band, side) of the sphere movements: ``SPHERE_PER_GROUP`` per elevation band and side."""
    return [(sphere_target(rng, band, side), band, side) for band in ELEVATION_BANDS for side in SIDES
            for _ in range(SPHERE_PER_GROUP)]
