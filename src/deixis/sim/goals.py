"""Goals drawn anywhere around the character: the ``space`` target source and the ``side`` hand rule.

A space is azimuth x horizontal distance x height around the origin, where every episode starts. Azimuth 0
is straight ahead (+x), 90 degrees the character's left (+y), the same convention as ``deixis sweep``.
Distances are drawn log-uniform, because the direction to a near target changes fastest as it moves, and
heights uniform above the floor; or, given an elevation range, the direction from the rest eye uniform in
elevation, since heights uniform put only 9 % of the targets above +50 degrees from the eye, a band the sphere
selections give a fifth of their regions (docs/design.md D40).
"""

from __future__ import annotations

import numpy as np

from deixis.body import HANDS

#: A target this far (m) to the left of the character (+y) is pointed at with the left hand by the side rule.
SIDE_MARGIN_M = 0.05


def sample_space_targets(rng: np.random.Generator, n: int, azimuth_deg: tuple[float, float],
                         distance: tuple[float, float], height: tuple[float, float]) -> np.ndarray:
    """(n, 3) world targets, uniform in azimuth and height and log-uniform in horizontal distance."""
    az = np.radians(rng.uniform(azimuth_deg[0], azimuth_deg[1], size=n))
    dist = np.exp(rng.uniform(np.log(distance[0]), np.log(distance[1]), size=n))
    z = rng.uniform(height[0], height[1], size=n)
    return np.stack([dist * np.cos(az), dist * np.sin(az), z], axis=1)


#: A ray from the eye that meets the floor nearer than its drawn distance ends this high above it (m).
FLOOR_CLEARANCE_M = 0.03


def sample_elevation_targets(rng: np.random.Generator, n: int, azimuth_deg: tuple[float, float],
                             distance: tuple[float, float], elevation_deg: tuple[float, float],
                             eye: np.ndarray) -> np.ndarray:
    """(n, 3) world targets seen from ``eye`` uniform in azimuth and elevation (degrees), at a horizontal
    distance log-uniform in ``distance``; a downward ray that meets the floor sooner ends on the floor."""
    az = np.radians(rng.uniform(azimuth_deg[0], azimuth_deg[1], size=n))
    el = np.radians(rng.uniform(elevation_deg[0], elevation_deg[1], size=n))
    dist = np.exp(rng.uniform(np.log(distance[0]), np.log(distance[1]), size=n))
    drop = eye[2] - FLOOR_CLEARANCE_M
    down = el < 0
    dist[down] = np.minimum(dist[down], drop / np.tan(-el[down]))
    z = eye[2] + dist * np.tan(el)
    return np.stack([eye[0] + dist * np.cos(az), eye[1] + dist * np.sin(az), z], axis=1)


def in_space(points: np.ndarray, azimuth_deg: tuple[float, float], distance: tuple[float, float],
             height: tuple[float, float]) -> np.ndarray:
    """(n,) whether each world point (n, 3) lies in the space (the boundaries included)."""
    p = np.atleast_2d(np.asarray(points, float))
    az = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
    dist = np.hypot(p[:, 0], p[:, 1])
    return ((az >= azimuth_deg[0]) & (az <= azimuth_deg[1]) & (dist >= distance[0]) & (dist <= distance[1])
            & (p[:, 2] >= height[0]) & (p[:, 2] <= height[1]))


def in_elevation_space(points: np.ndarray, azimuth_deg: tuple[float, float], distance: tuple[float, float],
                       elevation_deg: tuple[float, float], eye: np.ndarray) -> np.ndarray:
    """(n,) whether each world point (n, 3) lies where ``sample_elevation_targets`` draws (boundaries included;
    the horizontal distance from the origin, the elevation from ``eye``, and above the floor)."""
    p = np.atleast_2d(np.asarray(points, float))
    az = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
    dist = np.hypot(p[:, 0], p[:, 1])
    v = p - eye
    el = np.degrees(np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1])))
    return ((az >= azimuth_deg[0]) & (az <= azimuth_deg[1]) & (dist >= distance[0] - 1e-9)
            & (dist <= distance[1] + 1e-9) & (el >= elevation_deg[0] - 1e-9) & (el <= elevation_deg[1] + 1e-9)
            & (p[:, 2] >= FLOOR_CLEARANCE_M - 1e-9))


def side_hands(targets: np.ndarray) -> np.ndarray:
    """(n,) hand indices into ``HANDS``: the hand on each target's side (left for +y beyond the margin)."""
    left = np.asarray(targets, float)[:, 1] > SIDE_MARGIN_M
    return np.where(left, HANDS.index("left"), HANDS.index("right"))


__all__ = ["sample_space_targets", "sample_elevation_targets", "in_space", "in_elevation_space", "side_hands", "SIDE_MARGIN_M",
           "FLOOR_CLEARANCE_M"]
