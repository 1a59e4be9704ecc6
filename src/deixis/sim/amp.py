"""AMP discriminator features: one function computes them for the simulation and for reference clips.

Per frame (``AMP_FEATURE_DIM`` = 84), all in the heading frame: root height (1), root rotation as 6-D
tangent/normal (6), the 28 joint angles, key-body positions (hands, feet, head) relative to the root (15),
root linear and angular velocity (6) and the 28 joint velocities. A discriminator sample stacks
``amp_frames`` consecutive control-rate frames, oldest first.
"""

from __future__ import annotations

import numpy as np

from deixis import transforms as tf
from deixis.body import KEY_BODIES, N_JOINTS, humanoid
from deixis.motion.clip import MotionClip
from deixis.sim.config import CONTROL_HZ
from deixis.sim.observations import tan_norm, to_frame

KEY_BODY_INDICES = np.array([humanoid().body(name) for name in KEY_BODIES])
AMP_FEATURE_DIM = 1 + 6 + N_JOINTS + 3 * len(KEY_BODIES) + 6 + N_JOINTS
#: Physical scale of each feature, for the discriminator's instance noise: 1 for heights, positions (m) and
#: angles (rad); 10 for velocities, i.e. the change of a pose feature of 1 over a tenth of a second.
AMP_FEATURE_SCALE = np.concatenate([np.ones(1 + 6 + N_JOINTS + 3 * len(KEY_BODIES)), np.full(6 + N_JOINTS, 10.0)])


def amp_features(root_pos: np.ndarray, root_quat: np.ndarray, joints: np.ndarray, root_linvel: np.ndarray,
                 root_angvel: np.ndarray, joint_vel: np.ndarray, key_pos: np.ndarray) -> np.ndarray:
    """(N, AMP_FEATURE_DIM) from (N, ...) world-frame quantities; key_pos is (N, len(KEY_BODIES), 3)."""
    root_rot = tf.quat_to_mat(root_quat)
    heading = tf.heading_mat_inv(root_rot)
    n = root_pos.shape[0]
    key_rel = to_frame(heading, key_pos - root_pos[:, None])
    lin, ang = to_frame(heading, np.stack([root_linvel, root_angvel], axis=1)).transpose(1, 0, 2)
    root_rot = heading @ root_rot
    return np.concatenate([root_pos[:, 2:3], tan_norm(root_rot), joints, key_rel.reshape(n, -1), lin, ang,
                           joint_vel], axis=1)


def clip_amp_features(clip: MotionClip) -> np.ndarray:
    """(T, AMP_FEATURE_DIM) features of every frame of a reference clip (finite-difference velocities)."""
    root_lin, root_ang, joint_vel = clip.velocities()
    key_pos = clip.fk().body_pos[:, KEY_BODY_INDICES]
    return amp_features(clip.root_pos, clip.root_quat, clip.joints, root_lin, root_ang, joint_vel, key_pos)


class AMPReferenceSampler:
    """Draws discriminator samples (``amp_frames`` frames ``control_dt`` apart) from reference clips.

    ``sample(n, rng)`` -> (n, amp_frames * AMP_FEATURE_DIM): a clip uniformly at random, then a uniformly random
    time at which the earliest frame is still inside the clip; frames are the clip's nearest ones.
    """

    def __init__(self, clips: list[MotionClip], control_dt: float = 1.0 / CONTROL_HZ, amp_frames: int = 2) -> None:
        if not clips:
            raise ValueError("AMPReferenceSampler needs at least one reference clip")
        self.control_dt = control_dt
        self.amp_frames = amp_frames
        self.features = [clip_amp_features(c) for c in clips]
        self.fps = np.array([c.fps for c in clips])
        self.durations = np.array([c.duration for c in clips])

    @property
    def dim(self) -> int:
        return self.amp_frames * AMP_FEATURE_DIM

    @property
    def feature_scale(self) -> np.ndarray:
        """(dim,) physical scale of each feature of a sample (``AMP_FEATURE_SCALE`` per frame)."""
        return np.tile(AMP_FEATURE_SCALE, self.amp_frames)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        which = rng.integers(len(self.features), size=n)
        span = (self.amp_frames - 1) * self.control_dt
        t_end = span + rng.random(n) * np.maximum(self.durations[which] - span, 0.0)
        out = np.empty((n, self.amp_frames, AMP_FEATURE_DIM))
        for k in range(self.amp_frames):
            t = t_end - (self.amp_frames - 1 - k) * self.control_dt
            frame = np.clip(np.rint(t * self.fps[which]).astype(int), 0, None)
            for c in np.unique(which):
                rows = which == c
                feats = self.features[c]
                out[rows, k] = feats[np.minimum(frame[rows], len(feats) - 1)]
        return out.reshape(n, -1)
