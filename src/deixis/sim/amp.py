"""AMP discriminator features: one function computes them for the simulation and for reference clips.

Per frame (``AMP_FEATURE_DIM`` = 84), all in the heading frame: root height (1), root rotation as 6-D
tangent/normal (6), the 28 joint angles, key-body positions (hands, feet, head) relative to the root (15),
root linear and angular velocity (6) and the 28 joint velocities. A discriminator sample stacks
``amp_frames`` consecutive control-rate frames, oldest first.

Told the target (``sim.amp.condition_on_target``, design D68), each frame also carries the direction from the root
to the episode's target in the same heading frame (``TARGET_FEATURE_DIM`` = 3, a unit vector), for the policy and
for a reference clip alike (the clip's own target): the discriminator then judges a pose for its target, not a
pose alone, so that a trunk that does not turn toward a target behind it reads as unlike the references.
"""

from __future__ import annotations

import numpy as np

from deixis import transforms as tf
from deixis.body import KEY_BODIES, N_JOINTS, humanoid
from deixis.errors import DeixisError
from deixis.motion.clip import MotionClip, clip_target
from deixis.sim.config import CONTROL_HZ
from deixis.sim.observations import tan_norm, to_frame

KEY_BODY_INDICES = np.array([humanoid().body(name) for name in KEY_BODIES])
AMP_FEATURE_DIM = 1 + 6 + N_JOINTS + 3 * len(KEY_BODIES) + 6 + N_JOINTS
TARGET_FEATURE_DIM = 3
#: Physical scale of each feature, for the discriminator's instance noise: 1 for heights, positions (m) and
#: angles (rad); 10 for velocities, i.e. the change of a pose feature of 1 over a tenth of a second.
AMP_FEATURE_SCALE = np.concatenate([np.ones(1 + 6 + N_JOINTS + 3 * len(KEY_BODIES)), np.full(6 + N_JOINTS, 10.0)])


def amp_feature_dim(condition_on_target: bool = False) -> int:
    """Features per frame: ``AMP_FEATURE_DIM``, plus ``TARGET_FEATURE_DIM`` when told the target."""
    return AMP_FEATURE_DIM + (TARGET_FEATURE_DIM if condition_on_target else 0)


def amp_feature_scale(condition_on_target: bool = False) -> np.ndarray:
    """(amp_feature_dim,) physical scale per feature of one frame (a target direction's is 1)."""
    return np.concatenate([AMP_FEATURE_SCALE, np.ones(TARGET_FEATURE_DIM if condition_on_target else 0)])


def target_features(root_pos: np.ndarray, root_quat: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(N, 3): the unit direction from the root to ``target`` (N, 3) or (3,), in the root's heading frame."""
    return _heading_direction(tf.heading_mat_inv(tf.quat_to_mat(root_quat)), root_pos, target)


def _heading_direction(heading: np.ndarray, root_pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    offset = np.broadcast_to(np.asarray(target, float), root_pos.shape) - root_pos
    direction = offset / np.maximum(np.linalg.norm(offset, axis=-1, keepdims=True), 1e-9)
    return to_frame(heading, direction[:, None])[:, 0]


def amp_features(root_pos: np.ndarray, root_quat: np.ndarray, joints: np.ndarray, root_linvel: np.ndarray,
                 root_angvel: np.ndarray, joint_vel: np.ndarray, key_pos: np.ndarray,
                 target: np.ndarray | None = None) -> np.ndarray:
    """(N, AMP_FEATURE_DIM) from (N, ...) world-frame quantities; key_pos is (N, len(KEY_BODIES), 3). With a world
    ``target`` ((N, 3) or (3,)), (N, AMP_FEATURE_DIM + TARGET_FEATURE_DIM): the direction to it appended."""
    root_rot = tf.quat_to_mat(root_quat)
    heading = tf.heading_mat_inv(root_rot)
    n = root_pos.shape[0]
    key_rel = to_frame(heading, key_pos - root_pos[:, None])
    lin, ang = to_frame(heading, np.stack([root_linvel, root_angvel], axis=1)).transpose(1, 0, 2)
    root_rot = heading @ root_rot
    parts = [root_pos[:, 2:3], tan_norm(root_rot), joints, key_rel.reshape(n, -1), lin, ang, joint_vel]
    if target is not None:
        parts.append(_heading_direction(heading, root_pos, target))
    return np.concatenate(parts, axis=1)


def clip_amp_features(clip: MotionClip, target: np.ndarray | None = None) -> np.ndarray:
    """(T, AMP_FEATURE_DIM) features of every frame of a reference clip (finite-difference velocities); with a
    world ``target``, (T, AMP_FEATURE_DIM + TARGET_FEATURE_DIM), each frame's direction to it appended."""
    root_lin, root_ang, joint_vel = clip.velocities()
    key_pos = clip.fk().body_pos[:, KEY_BODY_INDICES]
    return amp_features(clip.root_pos, clip.root_quat, clip.joints, root_lin, root_ang, joint_vel, key_pos, target)


class AMPReferenceSampler:
    """Draws discriminator samples (``amp_frames`` frames ``control_dt`` apart) from reference clips.

    ``sample(n, rng)`` -> (n, ``dim``): a clip uniformly at random, then a uniformly random
    time at which the earliest frame is still inside the clip; frames are the clip's nearest ones. With
    ``condition_on_target`` each frame carries the direction to its clip's own target (``clip_target``).
    """

    def __init__(self, clips: list[MotionClip], control_dt: float = 1.0 / CONTROL_HZ, amp_frames: int = 2,
                 condition_on_target: bool = False) -> None:
        if not clips:
            raise ValueError("AMPReferenceSampler needs at least one reference clip")
        self.control_dt = control_dt
        self.amp_frames = amp_frames
        self.condition_on_target = condition_on_target
        targets: list[np.ndarray | None] = [None] * len(clips)
        if condition_on_target:
            targets = [clip_target(c) for c in clips]
            missing = [f"{c.meta.get('take', '?')}#{c.meta.get('movement_index', '?')}"
                       for c, t in zip(clips, targets) if t is None]
            if missing:
                raise DeixisError(f"sim.amp.condition_on_target: {len(missing)} reference clip(s) have no target "
                                  f"(first: {missing[0]}); use a selection whose movements have targets, or set "
                                  f"condition_on_target: false")
        self.features = [clip_amp_features(c, t) for c, t in zip(clips, targets)]
        self.fps = np.array([c.fps for c in clips])
        self.durations = np.array([c.duration for c in clips])

    @property
    def dim(self) -> int:
        return self.amp_frames * amp_feature_dim(self.condition_on_target)

    @property
    def feature_scale(self) -> np.ndarray:
        """(dim,) physical scale of each feature of a sample (``amp_feature_scale`` per frame)."""
        return np.tile(amp_feature_scale(self.condition_on_target), self.amp_frames)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        which = rng.integers(len(self.features), size=n)
        span = (self.amp_frames - 1) * self.control_dt
        t_end = span + rng.random(n) * np.maximum(self.durations[which] - span, 0.0)
        out = np.empty((n, self.amp_frames, amp_feature_dim(self.condition_on_target)))
        for k in range(self.amp_frames):
            t = t_end - (self.amp_frames - 1 - k) * self.control_dt
            frame = np.clip(np.rint(t * self.fps[which]).astype(int), 0, None)
            for c in np.unique(which):
                rows = which == c
                feats = self.features[c]
                out[rows, k] = feats[np.minimum(frame[rows], len(feats) - 1)]
        return out.reshape(n, -1)
