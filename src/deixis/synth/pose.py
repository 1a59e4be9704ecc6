"""The pointing pose at a movement's apex, by the eye-fingertip rule, solved with inverse kinematics (mink).

People put eye, fingertip and target on one line (Herbort & Kunde 2016). The solver turns chest and head
toward the target (more for side and back targets), then moves the arm so that the fingertip lies on the
eye->target ray at the distance a slightly bent arm reaches. The aim carries 1-3 degrees of noise. The
forearm is then not aligned with the target, as in the paper's recordings.

A sighting apex (``ApexSolver(sighting=True)``) also pulls the eye toward the shoulder -> target line, within
narrower trunk and neck ranges: the head leans onto the extended arm and sights along it, so that the arm line
and the eye-fingertip line both pass near the target (what every observer reads; docs/design.md D43).
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from deixis import transforms as tf
from deixis.body import asset_xml, humanoid

#: Share of the target's azimuth taken by the chest (the head turns the rest of the way).
CHEST_TURN_SHARE = 0.4
#: Per-joint weight of staying near the posture guess; small, so the fingertip task dominates.
POSTURE_COST = 0.02
#: How far (rad) the apex pose may lean the chest backwards.
CHEST_MAX_LEAN_BACK = np.radians(5.0)
#: The sphere distribution's bend toward low targets (the floor near the feet): people bend forward rather than
#: step or crouch. The humanoid has no lumbar joint, so the bend is the chest's forward flexion, this many rad
#: per rad of elevation below HIP_BEND_FROM, at most HIP_BEND_MAX (docs/design.md D31).
HIP_BEND_FROM = np.radians(-35.0)
HIP_BEND_GAIN = 0.7
HIP_BEND_MAX = np.radians(30.0)
#: The sighting distribution's apex (docs/design.md D43): the head leans onto the pointing arm, so that the eye
#: comes near the shoulder -> target line and the arm line and the eye-fingertip line agree. The eye's pull
#: toward that line, against the fingertip task's 1 (at 1 the eye-fingertip line itself misses the target by
#: up to 7 degrees, p90); the trunk and neck ranges (degrees, each side) it may use; the solve's iterations.
SIGHTING_EYE_COST = 0.5
SIGHTING_RANGE_DEG = {"chest_x": 15.0, "chest_y": 25.0, "chest_z": 45.0, "neck_x": 40.0, "neck_y": 40.0,
                      "neck_z": 60.0}
SIGHTING_IK_ITERATIONS = 80
IK_ITERATIONS = 40
IK_DAMPING = 1e-3


@dataclass(frozen=True)
class ApexPose:
    joints: np.ndarray  # (28,)
    aim_noise: float  # rad, the deliberate aim error
    eye_ray_angle: float  # rad, fingertip's angle off the eye->target ray at the eye
    forearm_angle: float  # rad, the paper's pointing angle (forearm vs hand->target)
    elbow: float  # rad


def _rotate_towards_random(u: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """``u`` turned by ``angle`` about a random axis perpendicular to it."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = tf.normalize(np.cross(u, helper))
    b = np.cross(u, a)
    phi = rng.uniform(0, 2 * np.pi)
    axis = np.cos(phi) * a + np.sin(phi) * b
    return tf.quat_rotate(tf.quat_from_axis_angle(axis, angle), u)


class ApexSolver:
    """Solves apex poses for one humanoid; holds a mink configuration (not thread-safe)."""

    def __init__(self, hip_bend: bool = False, sighting: bool = False) -> None:
        self.h = humanoid()
        self.hip_bend = hip_bend  # bend forward toward low targets (the sphere distribution)
        self.sighting = sighting  # the head leans onto the arm line (the sighting distribution)
        # A private model whose chest may bend forward but not lean back more than a little: leaning back to
        # reach moves the centre of mass behind the heels, and a simulated character tracking it tips over.
        m = mujoco.MjModel.from_xml_string(asset_xml())
        chest_y = m.joint("chest_y").id
        if sighting:
            for name, deg in SIGHTING_RANGE_DEG.items():
                j = m.joint(name).id
                m.jnt_range[j] = np.clip(m.jnt_range[j], -np.radians(deg), np.radians(deg))
        m.jnt_range[chest_y, 0] = max(m.jnt_range[chest_y, 0], -CHEST_MAX_LEAN_BACK)
        self.model = m
        self.config = mink.Configuration(m)
        self.root_pos, self.root_quat = self.h.standing_root()
        self.rest = self.h.rest_pose()
        self._limits = [mink.ConfigurationLimit(m)]
        self._eye = m.site("eye").id
        torso = {self.h.joint(n) for n in ("chest_x", "chest_y", "chest_z", "neck_x", "neck_y", "neck_z")}
        self._free = {}
        for hand in ("right", "left"):
            arm = {self.h.joint(n) for n in self.h.joint_names if n.startswith(f"{hand}_shoulder") or n == f"{hand}_elbow"}
            free = torso | arm
            frozen = list(range(6)) + [6 + j for j in range(len(self.h.joint_names)) if j not in free]
            self._free[hand] = mink.DofFreezingTask(m, dof_indices=frozen)
        upper = float(np.linalg.norm(m.body("right_elbow").pos))
        lower = float(np.linalg.norm(m.body("right_wrist").pos) + np.linalg.norm(m.site("right_fingertip").pos))
        self._segments = (upper, lower)

    def reach(self, elbow: float) -> float:
        """Shoulder-to-fingertip distance with the elbow bent by ``elbow`` rad."""
        a, b = self._segments
        return float(np.sqrt(a * a + b * b + 2 * a * b * np.cos(elbow)))

    def posture_guess(self, target: np.ndarray, hand: str, elbow: float) -> np.ndarray:
        """Chest and head turned toward the target, head pitched to look at it, the elbow slightly bent."""
        h = self.h
        q = self.rest.copy()
        az = float(np.arctan2(target[1], target[0]))
        lo, hi = h.joint_ranges[h.joint("chest_z")]
        q[h.joint("chest_z")] = np.clip(CHEST_TURN_SHARE * az, lo, hi)
        lo, hi = h.joint_ranges[h.joint("neck_z")]
        q[h.joint("neck_z")] = np.clip(az - q[h.joint("chest_z")], lo, hi)
        eye_height = 1.5
        pitch = np.arctan2(eye_height - target[2], np.hypot(target[0], target[1]))
        lo, hi = h.joint_ranges[h.joint("neck_y")]
        q[h.joint("neck_y")] = np.clip(0.6 * pitch, lo, hi)  # positive pitch tips the head forward (look down)
        if self.hip_bend:
            bend = np.clip(HIP_BEND_GAIN * (HIP_BEND_FROM + pitch), 0.0, HIP_BEND_MAX)  # pitch = -elevation
            lo, hi = h.joint_ranges[h.joint("chest_y")]
            q[h.joint("chest_y")] = np.clip(bend, lo, hi)  # positive chest_y bends forward
        q[h.joint(f"{hand}_elbow")] = elbow
        return q

    def solve(self, target: np.ndarray, hand: str, elbow: float, aim_noise: float,
              rng: np.random.Generator) -> ApexPose:
        """Apex joints for pointing at ``target`` with ``hand``; ``aim_noise`` rad of deliberate error."""
        from deixis.pointing import eye_ray_angle, pose_pointing_angle

        target = np.asarray(target, float)
        guess = self.posture_guess(target, hand, elbow)
        q = np.concatenate([self.root_pos, self.root_quat, guess])
        cfg = self.config
        cfg.update(q)
        tip_task = mink.FrameTask(f"{hand}_fingertip", "site", position_cost=1.0, orientation_cost=0.0)
        posture = mink.PostureTask(self.model, cost=np.r_[np.zeros(6), np.full(len(guess), POSTURE_COST)])
        posture.set_target(q)
        shoulder = self.model.body(f"{hand}_shoulder").id
        r = self.reach(elbow)
        # The aim's noise direction is drawn once so that the solve converges to a fixed ray.
        u0 = tf.normalize(target - cfg.data.site_xpos[self._eye])
        noisy = _rotate_towards_random(u0, aim_noise, rng)
        noise_rot = tf.mat_to_quat(_rotation_between(u0, noisy))
        tasks = [tip_task, posture]
        if self.sighting:
            eye_task = mink.FrameTask("eye", "site", position_cost=SIGHTING_EYE_COST, orientation_cost=0.0)
            tasks.append(eye_task)
        for _ in range(SIGHTING_IK_ITERATIONS if self.sighting else IK_ITERATIONS):
            eye = cfg.data.site_xpos[self._eye].copy()
            u = tf.quat_rotate(noise_rot, tf.normalize(target - eye))
            w = eye - cfg.data.xpos[shoulder]
            b = float(w @ u)
            disc = b * b - (float(w @ w) - r * r)
            d = -b + np.sqrt(max(disc, 0.0))  # the far intersection: the arm reaches out along the ray
            tip_task.set_target(mink.SE3.from_translation(eye + d * u))
            if self.sighting:  # the eye toward its nearest point on the shoulder -> target line
                s = cfg.data.xpos[shoulder].copy()
                line = tf.normalize(target - s)
                eye_task.set_target(mink.SE3.from_translation(s + float((eye - s) @ line) * line))
            v = mink.solve_ik(cfg, tasks, 1.0, "daqp", damping=IK_DAMPING, limits=self._limits,
                              constraints=[self._free[hand]])
            cfg.integrate_inplace(v, 1.0)
        joints = self.h.clip_to_range(cfg.q[7:].copy())
        pose = self.h.fk(self.root_pos, self.root_quat, joints)
        return ApexPose(joints, float(aim_noise), float(eye_ray_angle(pose, hand, target)),
                        float(pose_pointing_angle(pose, hand, target)), float(joints[self.h.joint(f"{hand}_elbow")]))


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation matrix taking unit vector ``a`` onto unit vector ``b`` (they are never opposite here)."""
    v = np.cross(a, b)
    c = float(a @ b)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def solve_vias(solver: ApexSolver, hand: str, rest: np.ndarray, apex: np.ndarray, n: int = 3) -> np.ndarray:
    """(n, 28) via poses that put the wrist on the straight line from its rest to its apex position at
    fractions 1/(n+1) .. n/(n+1): they straighten the hand's path (joint interpolation alone swings wide)."""
    from deixis.body import wrist_positions

    a, b = wrist_positions(np.stack([rest, apex]), hand)
    out = []
    for f in np.arange(1, n + 1) / (n + 1):
        out.append(solve_via(solver, hand, (1 - f) * rest + f * apex, (1 - f) * a + f * b))
    return np.stack(out)


def solve_via(solver: ApexSolver, hand: str, guess: np.ndarray, wrist_point: np.ndarray) -> np.ndarray:
    """Joints near ``guess`` (28,) that put the ``hand``'s wrist at ``wrist_point``."""
    cfg = solver.config
    cfg.update(np.concatenate([solver.root_pos, solver.root_quat, guess]))
    task = mink.FrameTask(f"{hand}_wrist", "body", position_cost=1.0, orientation_cost=0.0)
    task.set_target(mink.SE3.from_translation(np.asarray(wrist_point, float)))
    posture = mink.PostureTask(solver.model, cost=np.r_[np.zeros(6), np.full(len(guess), POSTURE_COST)])
    posture.set_target(cfg.q.copy())
    for _ in range(IK_ITERATIONS // 2):
        v = mink.solve_ik(cfg, [task, posture], 1.0, "daqp", damping=IK_DAMPING, limits=solver._limits,
                          constraints=[solver._free[hand]])
        cfg.integrate_inplace(v, 1.0)
    return solver.h.clip_to_range(cfg.q[7:].copy())
