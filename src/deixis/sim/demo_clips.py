"""Minimal joint-space pointing clips for tests and benchmarks of the environment (not a dataset: real and
synthetic reference motion come from ``deixis.dataset``).

``pointing_clip`` raises one arm from the rest pose to a fixed pointing pose with a minimum-jerk profile
(Flash & Hogan 1985), holds it, and lowers it back, standing still at ``standing_root()``. Its Target lies on the
forearm's line at the apex, so the forearm rule's angle there is 0.
"""

from __future__ import annotations

import numpy as np

from deixis.body import humanoid
from deixis.motion.clip import MotionClip, Movement, Target
from deixis.motion.profiles import minimum_jerk


def pointing_pose(hand: str = "right", elevation: float = 1.3, abduction: float = 0.3) -> np.ndarray:
    """Joint angles with ``hand``'s arm raised forward by ``elevation`` rad and out by ``abduction`` rad."""
    h = humanoid()
    q = h.rest_pose()
    sign = -1.0 if hand == "right" else 1.0  # shoulder_x mirrors between sides
    q[h.joint(f"{hand}_shoulder_y")] = -elevation
    q[h.joint(f"{hand}_shoulder_x")] = sign * abduction
    q[h.joint(f"{hand}_elbow")] = 0.15
    return q


def pointing_clip(hand: str = "right", fps: float = 120.0, rest: float = 0.25, rise: float = 0.7,
                  hold: float = 0.8, lower: float = 0.7, distance: float = 1.5, **pose: float) -> MotionClip:
    h = humanoid()
    q_rest, q_point = h.rest_pose(), pointing_pose(hand, **pose)
    marks = np.cumsum([rest, rise, hold, lower, rest])
    t = np.arange(int(round(marks[-1] * fps)) + 1) / fps
    s = minimum_jerk((t - marks[0]) / rise) - minimum_jerk((t - marks[2]) / lower)
    joints = q_rest + s[:, None] * (q_point - q_rest)
    root_pos, root_quat = h.standing_root()
    n = len(t)
    apex = h.fk(root_pos, root_quat, q_point)
    elbow, wrist = h.hand_bodies(hand)
    forearm = apex.body_pos[wrist] - apex.body_pos[elbow]
    target = apex.body_pos[wrist] + distance * forearm / np.linalg.norm(forearm)
    return MotionClip(fps=fps, root_pos=np.tile(root_pos, (n, 1)), root_quat=np.tile(root_quat, (n, 1)),
                      joints=joints, targets=[Target("t0", target, onset=0.0)],
                      movements=[Movement(hand, marks[0], marks[1], marks[2], marks[3], "t0")],
                      source="deixis.sim.demo_clips", meta={"synthetic": True})
