"""Batched physics: N humanoid simulations stepped together on MuJoCo's thread pool (``mujoco.batch``), or on
MuJoCo Warp (``sim.physics.backend: warp``, ``deixis.sim.warp_physics``) behind the same ``Physics`` interface.

``BatchPhysics`` owns one persistent ``mujoco.batch.Batch`` (one MjData per simulation, GIL released while
stepping) and exposes live (N, ...) numpy views of the state and of the kinematics the environment reads.
After every call the derived fields (body poses, velocities, sites) describe the *current* state, because
each step ends by computing the forward stages up to velocity at the new state, which a persistent batch
reuses in its next step at no extra cost. With nthread=1 the batch runs on the caller's thread and measured as
fast as a Python loop of mj_step over one MjData per env (benchmarks/env_throughput.py), so there is no separate
loop path.

Floor contact of a geom is decided geometrically from its pose (the floor is the plane z = 0, and MuJoCo's
plane-sphere/capsule/box colliders make a contact exactly when the lowest point of the geom is within the
margin of the plane); that keeps the test vectorised instead of walking each MjData's contact list.

PD damping and torque limits: MuJoCo's implicit integrators leave a saturated actuator's kv out of the implicit
step, so a saturated joint's damping is explicit and its torque flips between the limits from one physics step
to the next; ``build_model(..., unclamped_damping)`` moves a share of kv to the joint's passive damping, which
stays implicit (``SimConfig.physics.pd_unclamped_damping``).
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from deixis.body import asset_xml

_VEL = mujoco.mjtStage.mjSTAGE_VEL
_NONE = mujoco.mjtStage.mjSTAGE_NONE


def build_model(timestep: float, unclamped_damping: float = 0.0) -> mujoco.MjModel:
    """The humanoid's MjModel with the configured physics timestep and share of PD damping outside the torque
    limits (``SimConfig.physics.pd_unclamped_damping``); a private copy, the shared one stays."""
    model = mujoco.MjModel.from_xml_string(asset_xml())
    model.opt.timestep = timestep
    if unclamped_damping:
        move_damping_out_of_torque_limits(model, unclamped_damping)
    return model


def move_damping_out_of_torque_limits(model: mujoco.MjModel, fraction: float) -> None:
    """Move ``fraction`` of each position actuator's damping kv to its joint's passive damping, in place.

    Unsaturated, the joint torque is unchanged (kp e - kv v either way). Saturated, MuJoCo's implicit step keeps
    the moved part (passive damping stays in its velocity derivative) while it drops the actuator's own kv.
    """
    joint = mujoco.mjtTrn.mjTRN_JOINT
    if (np.any(model.actuator_trntype != joint) or not np.allclose(model.actuator_gear[:, 0], 1.0)
            or np.any(model.actuator_biastype != mujoco.mjtBias.mjBIAS_AFFINE)):
        raise ValueError("moving PD damping needs position actuators on joints with gear 1")
    kv = -model.actuator_biasprm[:, 2]
    dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    np.add.at(model.dof_damping, dofs, fraction * kv)
    model.actuator_biasprm[:, 2] = -(1.0 - fraction) * kv


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (np.cross's axis handling costs more than the product here)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


class Physics:
    """What the environment reads of N simulations, from (N, ...) arrays that a backend keeps current: the
    state (``qpos``, ``qvel``, ``ctrl``), body poses and velocities, sites and the floor-contact test."""

    model: mujoco.MjModel
    n: int
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    site_pos: np.ndarray
    _xpos: np.ndarray
    _xmat: np.ndarray
    _cvel: np.ndarray
    _subtree_com: np.ndarray
    _geom_xpos: np.ndarray
    _geom_xmat: np.ndarray
    _floor_geoms: dict[str, np.ndarray]

    def set_state(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        raise NotImplementedError

    def step(self, ctrl: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def close(self) -> None:
        pass

    # ----- kinematics (world frame, world body excluded) ------------------------------------------
    @property
    def body_pos(self) -> np.ndarray:
        return self._xpos[:, 1:]

    @property
    def body_rot(self) -> np.ndarray:
        return self._xmat[:, 1:].reshape(self.n, -1, 3, 3)

    def body_velocities(self, rows: slice | np.ndarray = slice(None)) -> tuple[np.ndarray, np.ndarray]:
        """(linear at each body origin, angular), both (n, 15, 3) world frame, from MuJoCo's com-based cvel."""
        cvel = self._cvel[rows, 1:]
        ang, lin_c = cvel[..., :3], cvel[..., 3:]
        # cvel's linear part is the velocity of the point at the subtree COM of the tree's root body.
        offset = self._xpos[rows, 1:] - self._subtree_com[rows, 1:2]
        return lin_c + _cross(ang, offset), ang

    @property
    def com(self) -> np.ndarray:
        """Whole-body centre of mass (N, 3): the pelvis subtree is the whole character."""
        return self._subtree_com[:, 1]

    def _collision_geoms(self) -> dict[str, np.ndarray]:
        """Non-foot geoms and the constant parts of their lowest-point extent below their centre."""
        m = self.model
        foot_bodies = {m.body(name).id for name in ("right_ankle", "left_ankle")}
        ids = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] not in foot_bodies and m.geom_bodyid[g] != 0])
        kind, size = np.array(m.geom_type[ids]), np.array(m.geom_size[ids])
        supported = (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_BOX)
        if not np.isin(kind, supported).all():
            raise ValueError("floor-contact test supports sphere, capsule and box geoms only")
        capsule = kind == mujoco.mjtGeom.mjGEOM_CAPSULE
        box = kind == mujoco.mjtGeom.mjGEOM_BOX
        radius = np.where(box, 0.0, size[:, 0])  # spheres and capsules
        return {"ids": ids, "radius": radius + np.array(m.geom_margin[ids]),
                "half_length": np.where(capsule, size[:, 1], 0.0), "box": np.flatnonzero(box),
                "box_size": size[box]}

    def non_foot_floor_contact(self, margin: float) -> np.ndarray:
        """(N,) True where any geom not on a foot is within ``margin`` of the floor plane."""
        g = self._floor_geoms
        z = self._geom_xpos[:, g["ids"], 2]
        # Row 2 of a geom's rotation holds the world-z components of its local axes.
        zrow = self._geom_xmat[:, g["ids"], 6:9]
        extent = g["radius"] + g["half_length"] * np.abs(zrow[..., 2])
        if len(g["box"]):
            extent[:, g["box"]] += np.sum(g["box_size"] * np.abs(zrow[:, g["box"]]), axis=-1)
        return np.any(z - extent < margin, axis=1)

class BatchPhysics(Physics):
    """N simulations of the humanoid; ``step(ctrl)`` runs ``substeps`` mj_steps for each on ``nthread`` threads
    (``unclamped_damping``: see ``build_model``)."""

    def __init__(self, n: int, timestep: float, substeps: int, nthread: int = 1,
                 unclamped_damping: float = 0.0) -> None:
        self.model = build_model(timestep, unclamped_damping)
        self.n = n
        self.substeps = substeps
        self.batch = mjbatch.Batch(self.model, n, nthread, persistent=True)
        b = self.batch
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        # Derived, read-only, refreshed after every call; world body (row 0) dropped where it is noise.
        self._xpos, self._xmat = b.bind("xpos"), b.bind("xmat")
        self._cvel, self._subtree_com = b.bind("cvel"), b.bind("subtree_com")
        self._geom_xpos, self._geom_xmat = b.bind("geom_xpos"), b.bind("geom_xmat")
        self.site_pos = b.bind("site_xpos")
        self._warnings = b.warning  # (N, mjNWARNING, 2): mjWarningStat [lastinfo, number]
        self._warnings_seen = np.zeros(n, dtype=np.int64)
        self._floor_geoms = self._collision_geoms()
        self.batch.forward(stage=_VEL)

    # ----- state ----------------------------------------------------------------------------------
    def set_state(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        """Reset simulations ``ids`` (sorted) to the given state and compute their kinematics."""
        ids = np.asarray(ids, dtype=np.int64)
        if ids.size == 0:
            return
        self.batch.reset(ids, stage=_NONE)  # clears warm starts, warnings and time
        self.qpos[ids] = qpos
        self.qvel[ids] = qvel
        self.ctrl[ids] = ctrl
        self.batch.forward(ids, stage=_VEL)
        self._warnings_seen[ids] = self._warning_count()[ids]

    def step(self, ctrl: np.ndarray) -> np.ndarray:
        """Apply PD targets and advance every simulation by one control period.

        Returns a boolean (N,) mask of simulations whose physics failed this step: MuJoCo raised, or warned
        (an unstable acceleration makes MuJoCo reset that MjData silently, so a warning is a blow-up).
        """
        self.ctrl[:] = ctrl
        failed = np.zeros(self.n, dtype=bool)
        try:
            self.batch.step(nstep=self.substeps, stage=_VEL)
        except mjbatch.SimulationError as err:
            failed[err.ids] = True
        count = self._warning_count()
        failed |= count != self._warnings_seen
        self._warnings_seen = count
        return failed

    def _warning_count(self) -> np.ndarray:
        return self._warnings[:, :, 1].sum(axis=1).astype(np.int64)

    def close(self) -> None:
        self.batch = None
