"""ReferenceBank: every reference clip's per-frame quantities, precomputed once and concatenated.

The environment looks frames up for all envs at once (``frames(clip_ids, times)`` -> global row indices, the
nearest frame of each env's clip, clamped to the clip), so rewards need no per-env Python loop. Clips are used at
their own rate; at 120 Hz with 30 Hz control every control step lands exactly on a frame.
"""

from __future__ import annotations

import numpy as np

from deixis import transforms as tf
from deixis.body import END_EFFECTORS, HANDS, humanoid
from deixis.errors import DeixisError
from deixis.motion.clip import MotionClip, clip_target
from deixis.sim.amp import clip_amp_features
from deixis.sim.observations import end_effector_positions, heading_rotation, joint_rotations, joint_velocity_vector

END_EFFECTOR_INDICES = np.array([humanoid().body(name) for name in END_EFFECTORS])


class ReferenceBank:
    """Per-frame reference data of a list of clips (rows of all clips stacked; ``offsets`` index them)."""

    def __init__(self, clips: list[MotionClip]) -> None:
        if not clips:
            raise DeixisError("the environment needs at least one reference clip in this mode")
        h = humanoid()
        self.clips = clips
        self.fps = np.array([c.fps for c in clips], dtype=float)
        self.n_frames = np.array([c.n_frames for c in clips], dtype=int)
        self.durations = np.array([c.duration for c in clips], dtype=float)
        self.offsets = np.concatenate([[0], np.cumsum(self.n_frames)[:-1]])
        if np.any(self.n_frames < 2):
            raise DeixisError("every reference clip needs at least two frames")
        qpos, qvel, rot, vel, ee, com, amp = [], [], [], [], [], [], []
        for c in clips:
            root_lin, root_ang, joint_vel = c.velocities()
            pose = c.fk()
            qpos.append(c.qpos())
            local_ang = tf.quat_rotate(tf.quat_conj(c.root_quat), root_ang)  # MuJoCo's free joint: body frame
            qvel.append(np.concatenate([root_lin, local_ang, joint_vel], axis=1))
            rot.append(joint_rotations(pose.body_rot))
            vel.append(joint_velocity_vector(root_ang, joint_vel))
            ee.append(end_effector_positions(pose.body_pos, heading_rotation(c.root_quat), END_EFFECTOR_INDICES))
            com.append(h.com(pose))
            amp.append(clip_amp_features(c))
        self.qpos, self.qvel = np.concatenate(qpos), np.concatenate(qvel)
        self.joint_rot, self.joint_vel = np.concatenate(rot), np.concatenate(vel)
        self.end_effectors, self.com = np.concatenate(ee), np.concatenate(com)
        self.amp = np.concatenate(amp)
        targets = [clip_target(c) for c in clips]
        self.has_target = np.array([t is not None for t in targets])
        self.targets = np.array([t if t is not None else np.full(3, np.nan) for t in targets])
        # When each clip's person began to retract (clip time, s): the end of its first movement's hold; inf where
        # the clip has no retraction (a clip cut to the raising phase ends before it)
        self.retract_at = np.array([c.movements[0].hold_end if c.movements and c.movements[0].hold_end < c.duration
                                    else np.inf for c in clips], dtype=float)
        # -1 where the clip has no single pointing hand
        self.hand = np.array([HANDS.index(c.hand) if c.hand in HANDS else -1 for c in clips])

    def __len__(self) -> int:
        return len(self.clips)

    def frames(self, clip_ids: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Global row index of the frame nearest to ``times`` (s) in each clip (clamped to the clip)."""
        local = np.rint(np.asarray(times) * self.fps[clip_ids]).astype(int)
        return self.offsets[clip_ids] + np.clip(local, 0, self.n_frames[clip_ids] - 1)
