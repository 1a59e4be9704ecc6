"""The simulated humanoid: its MJCF asset, joint layout, key sites, rest poses and batched forward kinematics.

This is the only module that knows joint names and indices; everything else asks it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources

import mujoco
import numpy as np

from deixis import transforms as tf

ASSET = "humanoid.xml"
N_JOINTS = 28
ROOT_POS = slice(0, 3)
ROOT_QUAT = slice(3, 7)
JOINTS = slice(7, 7 + N_JOINTS)
#: Height of the shoulder joints above the floor in the rest pose: the top/bottom boundary for targets.
SHOULDER_HEIGHT = 1.37
HANDS = ("right", "left")
#: Bodies whose world positions the imitation reward and AMP features track.
END_EFFECTORS = ("right_wrist", "left_wrist", "right_ankle", "left_ankle")
KEY_BODIES = ("right_wrist", "left_wrist", "right_ankle", "left_ankle", "neck")


def mirror_name(name: str) -> str:
    """A joint's, body's or site's name on the other side (``left_elbow`` <-> ``right_elbow``; ``neck`` stays)."""
    return name.replace("right_", "@").replace("left_", "right_").replace("@", "left_")


def asset_xml() -> str:
    return resources.files(__name__).joinpath(ASSET).read_text()


@dataclass(frozen=True)
class Pose:
    """World-frame positions (..., n, 3) and rotation matrices (..., n, 3, 3) of bodies and sites."""

    body_pos: np.ndarray
    body_rot: np.ndarray
    site_pos: np.ndarray
    site_rot: np.ndarray

    def __getitem__(self, index) -> "Pose":
        """The poses at ``index`` of the leading axes (``pose[rows]``, ``pose[rows, steps]``, ``pose[i : i + 1]``)."""
        return Pose(self.body_pos[index], self.body_rot[index], self.site_pos[index], self.site_rot[index])

    @staticmethod
    def concatenate(poses: "list[Pose]") -> "Pose":
        """Poses stacked along their leading axis."""
        return Pose(*(np.concatenate([getattr(p, f) for p in poses]) for f in ("body_pos", "body_rot", "site_pos",
                                                                                "site_rot")))


class Humanoid:
    """Joint layout and kinematics of the deixis humanoid (15 bodies, 28 actuated hinges)."""

    def __init__(self) -> None:
        self.model = mujoco.MjModel.from_xml_string(asset_xml())
        m = self.model
        assert m.nq == 7 + N_JOINTS and m.nu == N_JOINTS, "asset does not match the joint layout"
        self.joint_names: tuple[str, ...] = tuple(m.joint(i).name for i in range(1, m.njnt))
        self.joint_index = {name: i for i, name in enumerate(self.joint_names)}
        self.joint_ranges = np.array(m.jnt_range[1:], dtype=float)
        self.joint_axes = np.array(m.jnt_axis[1:], dtype=float)
        self.joint_body = np.array(m.jnt_bodyid[1:], dtype=int)
        self.body_names: tuple[str, ...] = tuple(m.body(i).name for i in range(1, m.nbody))
        self.site_names: tuple[str, ...] = tuple(m.site(i).name for i in range(m.nsite))
        self.kp = np.array(m.actuator_gainprm[:, 0], dtype=float)
        self.torque_limits = np.array(m.actuator_forcerange[:, 1], dtype=float)
        if not np.allclose(m.jnt_pos, 0):
            raise ValueError("forward kinematics assumes joints at body origins")
        self._parent = np.array(m.body_parentid[1:], dtype=int) - 1  # -1 = world
        self._local_pos = np.array(m.body_pos[1:], dtype=float)
        self._local_rot = tf.quat_to_mat(np.array(m.body_quat[1:], dtype=float))
        self._site_body = np.array(m.site_bodyid, dtype=int) - 1
        self._site_pos = np.array(m.site_pos, dtype=float)
        self._site_rot = tf.quat_to_mat(np.array(m.site_quat, dtype=float))
        self._mirror_perm, self._mirror_sign = self._build_mirror()

    # ----- names and indices -------------------------------------------------------------------
    def joint(self, name: str) -> int:
        return self.joint_index[name]

    def body(self, name: str) -> int:
        """Index into Pose.body_pos (world body excluded)."""
        return self.body_names.index(name)

    def site(self, name: str) -> int:
        return self.site_names.index(name)

    def hand_bodies(self, hand: str) -> tuple[int, int]:
        """(elbow, wrist) body indices of a hand: the forearm pointing rule's two points."""
        return self.body(f"{hand}_elbow"), self.body(f"{hand}_wrist")

    @property
    def mass(self) -> np.ndarray:
        return np.array(self.model.body_mass[1:], dtype=float)

    # ----- poses --------------------------------------------------------------------------------
    def rest_pose(self) -> np.ndarray:
        """Standing, arms down beside the body with a slight bend: the idle pose between movements."""
        q = np.zeros(N_JOINTS)
        q[self.joint("right_shoulder_x")] = -0.15
        q[self.joint("left_shoulder_x")] = 0.15
        q[self.joint("right_elbow")] = 0.2
        q[self.joint("left_elbow")] = 0.2
        return q

    def t_pose(self) -> np.ndarray:
        q = np.zeros(N_JOINTS)
        q[self.joint("right_shoulder_x")] = -np.pi / 2
        q[self.joint("left_shoulder_x")] = np.pi / 2
        return q

    def standing_root(self) -> tuple[np.ndarray, np.ndarray]:
        """Root position and orientation with the soles on the floor, facing +x."""
        return np.array([0.0, 0.0, 0.89]), np.array([1.0, 0.0, 0.0, 0.0])

    def qpos(self, root_pos: np.ndarray, root_quat: np.ndarray, joints: np.ndarray) -> np.ndarray:
        return np.concatenate([root_pos, root_quat, joints], axis=-1)

    def clip_to_range(self, joints: np.ndarray) -> np.ndarray:
        return np.clip(joints, self.joint_ranges[:, 0], self.joint_ranges[:, 1])

    # ----- mirroring ----------------------------------------------------------------------------
    def _build_mirror(self) -> tuple[np.ndarray, np.ndarray]:
        perm = np.arange(N_JOINTS)
        sign = np.ones(N_JOINTS)
        for i, name in enumerate(self.joint_names):
            perm[i] = self.joint_index[mirror_name(name)]
            # Reflection through the xz-plane keeps rotations about y and flips those about x and z.
            axis = self.joint_axes[i]
            sign[i] = 1.0 if abs(axis[1]) > 0.5 else -1.0
        return perm, sign

    @functools.cached_property
    def mirror_body_order(self) -> np.ndarray:
        """For each body (``body_names`` order), the index of its mirror image (left and right swapped)."""
        return np.array([self.body_names.index(mirror_name(n)) for n in self.body_names])

    @property
    def joint_mirror_map(self) -> tuple[np.ndarray, np.ndarray]:
        """(perm, sign) with ``joints[..., perm] * sign`` the mirror image of joint angles (or of actions)."""
        return self._mirror_perm.copy(), self._mirror_sign.copy()

    def mirror_joints(self, joints: np.ndarray) -> np.ndarray:
        """Left-right mirror image of joint angles (..., 28)."""
        return np.asarray(joints)[..., self._mirror_perm] * self._mirror_sign

    @staticmethod
    def mirror_root(root_pos: np.ndarray, root_quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(root_pos) * np.array([1.0, -1.0, 1.0]), np.asarray(root_quat) * np.array([1.0, -1.0, 1.0, -1.0])

    @staticmethod
    def mirror_point(p: np.ndarray) -> np.ndarray:
        return np.asarray(p) * np.array([1.0, -1.0, 1.0])

    # ----- kinematics ---------------------------------------------------------------------------
    def fk(self, root_pos: np.ndarray, root_quat: np.ndarray, joints: np.ndarray) -> Pose:
        """Forward kinematics for any number of poses at once; leading axes broadcast."""
        root_pos = np.asarray(root_pos, float)
        joints = np.asarray(joints, float)
        lead = np.broadcast_shapes(root_pos.shape[:-1], np.shape(root_quat)[:-1], joints.shape[:-1])
        nb = len(self.body_names)
        pos = np.empty(lead + (nb, 3))
        rot = np.empty(lead + (nb, 3, 3))
        root_rot = tf.quat_to_mat(root_quat)
        for b in range(nb):
            parent = self._parent[b]
            if parent < 0:
                pos[..., b, :] = root_pos
                r = np.broadcast_to(root_rot, lead + (3, 3))
            else:
                pos[..., b, :] = pos[..., parent, :] + np.einsum("...ij,j->...i", rot[..., parent, :, :], self._local_pos[b])
                r = rot[..., parent, :, :] @ self._local_rot[b]
            for j in np.flatnonzero(self.joint_body == b + 1):
                r = r @ tf.axis_angle_to_mat(self.joint_axes[j], joints[..., j])
            rot[..., b, :, :] = r
        sb = self._site_body
        site_pos = pos[..., sb, :] + np.einsum("...sij,sj->...si", rot[..., sb, :, :], self._site_pos)
        site_rot = rot[..., sb, :, :] @ self._site_rot
        return Pose(pos, rot, site_pos, site_rot)

    def com(self, pose: Pose) -> np.ndarray:
        """Centre of mass (..., 3), from body frames and the model's body-frame COM offsets."""
        ipos = np.array(self.model.body_ipos[1:], dtype=float)
        com_b = pose.body_pos + np.einsum("...bij,bj->...bi", pose.body_rot, ipos)
        m = self.mass
        return np.einsum("...bi,b->...i", com_b, m) / m.sum()


@functools.lru_cache(maxsize=1)
def humanoid() -> Humanoid:
    """The shared Humanoid instance (the model is immutable once built)."""
    return Humanoid()


def wrist_positions(joints: np.ndarray, hand: str) -> np.ndarray:
    """World positions (..., 3) of a hand's wrist for joint angles (..., 28), the root standing at rest."""
    h = humanoid()
    root_pos, root_quat = h.standing_root()
    return h.fk(root_pos, root_quat, joints).body_pos[..., h.body(f"{hand}_wrist"), :]


def wrist_from_rest(joints: np.ndarray, hand: str) -> np.ndarray:
    """Distances (...,) of a hand's wrist from its rest-pose position for joint angles (..., 28), both with the
    root standing at rest: how far a retraction still has to go."""
    rest = wrist_positions(humanoid().rest_pose()[None], hand)[0]
    return np.linalg.norm(wrist_positions(joints, hand) - rest, axis=-1)
