"""Policy observations in the character's heading frame (yaw removed, Z up, origin at the root).

Layout of one observation (``observation_layout`` gives the slices):
  root height (1) | body positions rel. root, 14 non-root bodies (42) | body rotations as 6-D tangent/normal,
  15 bodies (90) | body linear velocities (45) | body angular velocities (45) | phase (1, deepmimic only) |
  goal: target position rel. root (3) + one-hot pointing hand (2, order ``HANDS``) | context (``SimConfig.
  context_objects`` K > 0 only): K slots of (distractor position rel. root in the heading frame, mask bit),
  4 numbers each, zeros in empty slots | aim (``SimConfig.observation.observe_aim`` only, 6): the unit direction of the
  pointing ray (origin -> tip under the pointing rule) and the unit direction tip -> target, both in the
  heading frame; their angle is the pointing angle that the reward scores | withdrawal
  (``SimConfig.observation.observe_withdrawal`` only, 1): 0 while the target stands, 1 once it is withdrawn (the cue to
  retract). It is 1 where the behaviour must change, not 0: a first-layer weight learns only from states where
  its input is non-zero, and a cue that read 0 after the withdrawal gave a warm-started policy no gradient toward
  retracting (design D31) | tempo (``SimConfig.observation.observe_tempo`` only, 2): the requested rise (s) and
  the stroke's clock, the time since the movement began over the requested rise, at most 2, both times
  ``tempo_scale`` (design D41).
"""

from __future__ import annotations

import numpy as np

from deixis import transforms as tf
from deixis.body import HANDS, N_JOINTS, humanoid

N_BODIES = 15
STATE_DIM = 1 + 3 * (N_BODIES - 1) + 6 * N_BODIES + 3 * N_BODIES + 3 * N_BODIES
GOAL_DIM = 3 + len(HANDS)
CONTEXT_SLOT_DIM = 4  # x, y, z in the heading frame relative to the root, then the mask bit
AIM_DIM = 6  # the pointing ray's unit direction, then tip -> target's, in the heading frame
TEMPO_DIM = 2  # the requested rise (s), then the stroke's clock (time since the movement began over it, at most 2)


def observation_dim(with_phase: bool, context_objects: int = 0, aim: bool = False, withdrawal: bool = False,
                    tempo: bool = False) -> int:
    return (STATE_DIM + int(with_phase) + GOAL_DIM + CONTEXT_SLOT_DIM * context_objects + AIM_DIM * int(aim)
            + int(withdrawal) + TEMPO_DIM * int(tempo))


def observation_layout(with_phase: bool, context_objects: int = 0, aim: bool = False,
                       withdrawal: bool = False, tempo: bool = False) -> dict[str, slice]:
    """Named slices of the observation vector (``context`` only when there are context objects, ``aim``,
    ``target_withdrawn`` and ``tempo`` only when asked for)."""
    sizes = [("root_height", 1), ("body_pos", 3 * (N_BODIES - 1)), ("body_rot", 6 * N_BODIES),
             ("body_linvel", 3 * N_BODIES), ("body_angvel", 3 * N_BODIES)]
    if with_phase:
        sizes.append(("phase", 1))
    sizes += [("target", 3), ("hand", len(HANDS))]
    if context_objects > 0:
        sizes.append(("context", CONTEXT_SLOT_DIM * context_objects))
    if aim:
        sizes.append(("aim", AIM_DIM))
    if withdrawal:
        sizes.append(("target_withdrawn", 1))
    if tempo:
        sizes.append(("tempo", TEMPO_DIM))
    out, start = {}, 0
    for name, size in sizes:
        out[name] = slice(start, start + size)
        start += size
    return out


def heading_rotation(root_quat: np.ndarray) -> np.ndarray:
    """(..., 3, 3) matrices taking world vectors into the heading frame of ``root_quat``."""
    return tf.heading_mat_inv(tf.quat_to_mat(root_quat))


def tan_norm(rot: np.ndarray) -> np.ndarray:
    """6-D rotation features: the rotated x (tangent) and z (normal) axes, (..., 3, 3) -> (..., 6)."""
    return np.concatenate([rot[..., :, 0], rot[..., :, 2]], axis=-1)


def to_frame(frame_rot: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (N, K, 3) by per-row matrices frame_rot (N, 3, 3)."""
    return np.matmul(v, np.swapaxes(frame_rot, -1, -2))


def state_observation(body_pos: np.ndarray, body_rot: np.ndarray, body_linvel: np.ndarray,
                      body_angvel: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(N, STATE_DIM) character state in its heading frame from world-frame body quantities (N, 15, ...);
    ``heading`` (N, 3, 3) takes world vectors into the heading frame (``tf.heading_mat_inv`` of the root)."""
    n = body_pos.shape[0]
    rel = to_frame(heading, body_pos[:, 1:] - body_pos[:, :1])
    rot = np.matmul(heading[:, None], body_rot)
    return np.concatenate([
        body_pos[:, 0, 2:3],
        rel.reshape(n, -1),
        tan_norm(rot).reshape(n, -1),
        to_frame(heading, body_linvel).reshape(n, -1),
        to_frame(heading, body_angvel).reshape(n, -1),
    ], axis=1)


def goal_observation(root_pos: np.ndarray, heading: np.ndarray, target: np.ndarray,
                     hand_index: np.ndarray) -> np.ndarray:
    """(N, GOAL_DIM): target relative to the root in the heading frame, then the one-hot pointing hand."""
    rel = to_frame(heading, (target - root_pos)[:, None])[:, 0]
    one_hot = np.eye(len(HANDS))[hand_index]
    return np.concatenate([rel, one_hot], axis=1)


def context_observation(root_pos: np.ndarray, heading: np.ndarray, objects: np.ndarray,
                        mask: np.ndarray) -> np.ndarray:
    """(N, 4 K): each of the K context objects (N, K, 3, world) relative to the root in the heading frame, then
    its mask bit (N, K); the slots of masked objects are all zeros."""
    rel = to_frame(heading, objects - root_pos[:, None])
    m = mask.astype(float)[..., None]
    return np.concatenate([rel * m, m], axis=-1).reshape(len(objects), -1)


# ----- joint-space quantities shared by the imitation reward and the reference clips ----------------
def _joint_bodies() -> tuple[np.ndarray, np.ndarray]:
    """Indices (world body excluded) of bodies that carry joints, and of their parents."""
    h = humanoid()
    bodies = np.unique(h.joint_body) - 1
    parents = np.array(h.model.body_parentid, dtype=int)[bodies + 1] - 1
    return bodies, parents


JOINT_BODIES, JOINT_PARENTS = _joint_bodies()


def joint_rotations(body_rot: np.ndarray) -> np.ndarray:
    """(..., 1 + n_joint_bodies, 3, 3): root rotation (world), then each jointed body relative to its parent."""
    parent = body_rot[..., JOINT_PARENTS, :, :]
    child = body_rot[..., JOINT_BODIES, :, :]
    local = np.swapaxes(parent, -1, -2) @ child
    return np.concatenate([body_rot[..., :1, :, :], local], axis=-3)


def joint_velocity_vector(root_angvel_world: np.ndarray, joint_vel: np.ndarray) -> np.ndarray:
    """(..., 3 + 28): root angular velocity (world) then the hinge velocities; the velocity reward's input."""
    assert joint_vel.shape[-1] == N_JOINTS
    return np.concatenate([root_angvel_world, joint_vel], axis=-1)


def end_effector_positions(body_pos: np.ndarray, heading: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(N, k, 3) end-effector positions relative to the root, in the heading frame."""
    return to_frame(heading, body_pos[:, indices] - body_pos[:, :1])


def aim_observation(heading: np.ndarray, origin: np.ndarray, tip: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(N, 6): the unit pointing ray origin -> tip, then the unit direction tip -> target, in the heading frame
    (rows (N, 3, 3) of ``heading``; points (N, 3) in the world). A zero-length vector stays zero."""
    vectors = np.stack([tip - origin, target - tip], axis=1)
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    units = np.divide(vectors, norms, out=np.zeros_like(vectors), where=norms > 1e-9)
    return to_frame(heading, units).reshape(len(origin), AIM_DIM)


# ----- the left-right mirror image of an observation ---------------------------------------------------------
def mirror_map(layout: dict[str, slice]) -> tuple[np.ndarray, np.ndarray]:
    """(perm, sign) such that ``obs[..., perm] * sign`` is the observation of the mirror-image character (its
    left and right swapped, reflected through its heading frame's xz-plane) in the mirror-image scene.

    Under that reflection M = diag(1, -1, 1) positions, linear velocities and the tangent/normal rotation
    features (M R M's x and z columns are M times R's) flip their y, while angular velocities, being axial
    vectors (det(M) M w), flip x and z; bodies trade places with their mirror images and the one-hot hand swaps.
    Every block of ``layout`` must be known here, so that a new observation cannot be mirrored by mistake."""
    h = humanoid()
    size = max(s.stop for s in layout.values())
    perm, sign = np.arange(size), np.ones(size)
    flip_y, flip_xz = np.array([1.0, -1.0, 1.0]), np.array([-1.0, 1.0, -1.0])
    bodies = h.mirror_body_order

    def per_body(block: slice, width: int, body_index: np.ndarray, body_sign: np.ndarray) -> None:
        # body k's features sit at block.start + width * k; body_index maps each slot's body to its mirror's slot
        for k, other in enumerate(body_index):
            dst = slice(block.start + width * k, block.start + width * (k + 1))
            perm[dst] = block.start + width * other + np.arange(width)
            sign[dst] = body_sign

    for name, block in layout.items():
        if name in ("root_height", "phase", "target_withdrawn", "tempo"):
            continue  # unchanged by a reflection
        if name == "body_pos":  # the 14 non-root bodies, pelvis excluded
            per_body(block, 3, bodies[1:] - 1, flip_y)
        elif name == "body_rot":
            per_body(block, 6, bodies, np.tile(flip_y, 2))
        elif name == "body_linvel":
            per_body(block, 3, bodies, flip_y)
        elif name == "body_angvel":
            per_body(block, 3, bodies, flip_xz)
        elif name == "target":
            sign[block] = flip_y
        elif name == "hand":
            perm[block] = block.start + np.array([HANDS.index(mirror_hand(hand)) for hand in HANDS])
        elif name == "context":  # slots of (x, y, z, mask)
            sign[block] = np.tile([1.0, -1.0, 1.0, 1.0], (block.stop - block.start) // CONTEXT_SLOT_DIM)
        elif name == "aim":  # two unit vectors
            sign[block] = np.tile(flip_y, 2)
        else:
            raise ValueError(f"no mirror image is defined for the observation block {name!r}")
    return perm, sign


def mirror_hand(hand: str) -> str:
    """The other hand."""
    return HANDS[1 - HANDS.index(hand)]
