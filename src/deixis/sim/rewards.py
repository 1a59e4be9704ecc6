"""Reward terms: small pure functions of arrays, batched over the leading (env) axis.

DeepMimic's imitation reward (docs/design.md, "Pointing geometry and rewards"; the DeepMimic paper's values):
  r_I = 0.65 exp(-2 sum|q^ - q|^2) + 0.1 exp(-0.1 sum|dq^ - dq|^2) + 0.15 exp(-40 sum|p^_e - p_e|^2)
        + 0.1 exp(-10 |p^_c - p_c|^2)
over joint rotations (root included, angles of the relative rotations), joint velocities, end-effector
positions (hands and feet, relative to the root in the heading frame) and the centre of mass. The pointing task
reward is ``deixis.pointing``'s, and the two combine as r = w_I r_I + w_G r_G (paper eq. 1; the reward's
whole list of weighted terms is ``deixis.sim.reward_terms``).

The legibility term (``SimConfig.reward.w_legibility``, off by default) is the ``bayes`` observer's posterior of the
target among the target and the episode's distractors (``deixis.observer``), added as w_L * legibility. The
precision term (``SimConfig.reward.w_precision``, off by default) is a Gaussian in the pointing angle, added as
w_P * exp(-(angle / sd)^2 / 2), of the pointing rule's ray or of the observer's reading ray.
"""

from __future__ import annotations

import numpy as np

from deixis.body import HANDS, Pose
from deixis.observer import ANGULAR_SD_DEG, DEFAULT_VIEWPOINT, object_angles, reading_ray
from deixis.pointing import pointing_angle, pointing_reward


def rotation_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (rad) of the rotation taking matrices a to b, (..., 3, 3) -> (...); accurate near 0 and pi."""
    d = np.swapaxes(a, -1, -2) @ b
    cos = 0.5 * (d[..., 0, 0] + d[..., 1, 1] + d[..., 2, 2] - 1.0)
    axis = np.stack([d[..., 2, 1] - d[..., 1, 2], d[..., 0, 2] - d[..., 2, 0], d[..., 1, 0] - d[..., 0, 1]], -1)
    sin = 0.5 * np.linalg.norm(axis, axis=-1)
    return np.arctan2(sin, cos)


def pose_reward(sim_rot: np.ndarray, ref_rot: np.ndarray, scale: float) -> np.ndarray:
    """exp(-scale * sum of squared joint-rotation angles) over (N, J, 3, 3)."""
    return np.exp(-scale * np.sum(rotation_angle(ref_rot, sim_rot) ** 2, axis=-1))


def velocity_reward(sim_vel: np.ndarray, ref_vel: np.ndarray, scale: float) -> np.ndarray:
    return np.exp(-scale * np.sum((ref_vel - sim_vel) ** 2, axis=-1))


def end_effector_reward(sim_pos: np.ndarray, ref_pos: np.ndarray, scale: float) -> np.ndarray:
    """Over (N, E, 3) end-effector positions."""
    return np.exp(-scale * np.sum((ref_pos - sim_pos) ** 2, axis=(-2, -1)))


def com_reward(sim_com: np.ndarray, ref_com: np.ndarray, scale: float) -> np.ndarray:
    return np.exp(-scale * np.sum((ref_com - sim_com) ** 2, axis=-1))


def weighted_sum(terms: dict[str, np.ndarray], weights: dict[str, float]) -> np.ndarray:
    return sum(weights[name] * terms[name] for name in weights)


def pointing_task_reward(origin: np.ndarray, tip: np.ndarray, target: np.ndarray,
                         variant: str = "paper") -> tuple[np.ndarray, np.ndarray]:
    """(reward, angle) of the pointing ray origin -> tip at ``target``, from ``deixis.pointing``."""
    angle = pointing_angle(origin, tip, target)
    return pointing_reward(angle, variant), angle


def rest_reward(wrist: np.ndarray, rest_wrist: np.ndarray, scale: float) -> np.ndarray:
    """exp(-scale * |wrist - rest_wrist|^2): the pointing hand back at rest once the target is withdrawn
    (positions (N, 3) relative to the root, in the heading frame)."""
    return np.exp(-scale * np.sum((wrist - rest_wrist) ** 2, axis=-1))


def precision_reward(angle: np.ndarray, sd_deg: float) -> np.ndarray:
    """exp(-(angle / sd)^2 / 2) of pointing angles (rad): 1 on target, steepest at ``sd_deg`` off."""
    return np.exp(-0.5 * (np.asarray(angle) / np.radians(sd_deg)) ** 2)


def hold_reward(angle: np.ndarray, motion: np.ndarray, sd_deg: float, motion_sd: float) -> np.ndarray:
    """exp(-(angle / sd)^2 / 2) * exp(-(motion / motion_sd)^2 / 2): on target (angles in rad) and still (the
    pointing wrist's speed in m/s, or the pointing ray's rate of turn, in the units of ``motion_sd``); either
    alone earns little."""
    return precision_reward(angle, sd_deg) * np.exp(-0.5 * (np.asarray(motion) / motion_sd) ** 2)


def ray_direction(origin: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """Unit vectors (N, 3) from ``origin`` to ``tip``: the pointing ray's direction."""
    ray = tip - origin
    return ray / np.maximum(np.linalg.norm(ray, axis=-1, keepdims=True), 1e-12)


def ray_turn_rate(before: np.ndarray, after: np.ndarray, dt: float) -> np.ndarray:
    """The pointing ray's rate of turn (N,, rad/s): the angle between its directions (unit vectors) one control
    step ``dt`` apart, over dt. Over the step, not at its end: a PD-driven arm moves in a burst early in each
    step, so the bodies' velocities at the step's end read 30-40 % under what the step did."""
    cross = np.linalg.norm(np.cross(before, after), axis=-1)
    return np.arctan2(cross, np.sum(before * after, axis=-1)) / dt


def reading_angles(pose: Pose, hand_index: np.ndarray, objects: np.ndarray,
                   view: str = DEFAULT_VIEWPOINT, eye_weight: float | None = None) -> np.ndarray:
    """Angles (N, K, rad) between the ``bayes`` observer's reading ray, from viewpoint ``view`` (with its own eye
    weight unless ``eye_weight`` is given), and each of ``objects`` (N, K, 3), for N world-frame poses pointing
    with hands ``hand_index`` (N,, into ``HANDS``)."""
    hand_index = np.asarray(hand_index, int)
    objects = np.asarray(objects, float)
    angles = np.zeros(objects.shape[:2])
    for h in np.unique(hand_index):
        rows = np.flatnonzero(hand_index == h)
        sub = Pose(*(None if a is None else a[rows] for a in (pose.body_pos, pose.body_rot, pose.site_pos,
                                                                pose.site_rot)))
        origin, direction = reading_ray(sub, HANDS[h], "bayes", view, eye_weight=eye_weight)
        angles[rows] = object_angles(origin, direction, objects[rows])
    return angles


def legibility_reward(pose: Pose, hand_index: np.ndarray, target: np.ndarray, distractors: np.ndarray,
                      mask: np.ndarray | None = None, view: str = DEFAULT_VIEWPOINT,
                      sd_deg: float = ANGULAR_SD_DEG) -> np.ndarray:
    """Legibility (N,) in [0, 1]: the ``bayes`` observer's posterior of ``target`` (N, 3) among it and the
    ``distractors`` (N, K, 3) whose ``mask`` (N, K) is set (all when None), for N poses (world frame, leading
    axis N) pointing with hands ``hand_index`` (N,, into ``HANDS``), read from viewpoint ``view``.

    The same number as ``deixis.observer.observe(pose, hand, [target, *distractors], "bayes", view)[:, 0]``,
    vectorised over envs with mixed hands; masked-out distractors do not count (with none left it is 1)."""
    objects = np.concatenate([np.asarray(target, float)[:, None], np.asarray(distractors, float)], axis=1)
    return legibility_from_angles(reading_angles(pose, hand_index, objects, view), mask, sd_deg)


def legibility_from_angles(angles: np.ndarray, mask: np.ndarray | None = None,
                           sd_deg: float = ANGULAR_SD_DEG) -> np.ndarray:
    """``legibility_reward`` from the reading ray's angles (N, 1 + K) to the target (column 0) and the K
    distractors, whose ``mask`` (N, K) is set (all when None): for a caller that already has the angles."""
    valid = np.ones(angles.shape, dtype=bool)
    if mask is not None:
        valid[:, 1:] = np.asarray(mask, bool)
    kappa = 1.0 / np.radians(sd_deg) ** 2
    log_lik = np.where(valid, kappa * np.cos(angles), -np.inf)
    log_lik -= log_lik.max(axis=1, keepdims=True) if len(angles) else 0.0
    post = np.exp(log_lik)
    return post[:, 0] / post.sum(axis=1)
