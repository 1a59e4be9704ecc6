"""The ``sim.physics.backend: warp`` physics: the N humanoids as the worlds of one MuJoCo Warp ``Data`` (``mujoco-warp``,
float32), on Warp's default device (a CUDA GPU where there is one, else the CPU).

It keeps the arrays of ``deixis.sim.physics.Physics`` (state, body poses, velocities, sites) as float64 numpy
copies of the device's, refreshed after every call at the current state, as ``BatchPhysics`` does; everything
above (observations, rewards, resets) is the same code for both backends. MuJoCo Warp keeps orientations as
quaternions, so the rotation matrices the environment reads are made from them here.

A blow-up: MuJoCo's C engine warns and resets a simulation whose accelerations go unstable; Warp has no warnings,
so a world whose state is no longer finite counts as failed and is reset to the model's default state here, as
the C engine would.
"""

from __future__ import annotations

import numpy as np

from deixis.errors import DeixisError
from deixis.sim.physics import Physics, build_model
from deixis.transforms import quat_to_mat


def import_warp():
    """(warp, mujoco_warp), or a DeixisError saying how to install them."""
    try:
        import mujoco_warp
        import warp
    except ImportError as err:
        raise DeixisError(f"sim.physics.backend warp needs MuJoCo Warp ({err.name} is not installed); "
                          "pip install 'deixis[warp]', or use sim.physics.backend c") from None
    return warp, mujoco_warp


class WarpPhysics(Physics):
    """N simulations of the humanoid as MuJoCo Warp worlds; ``step(ctrl)`` runs ``substeps`` steps of every
    world (``unclamped_damping``: see ``deixis.sim.physics.build_model``)."""

    def __init__(self, n: int, timestep: float, substeps: int, unclamped_damping: float = 0.0,
                 device: str | None = None) -> None:
        self._wp, self._mjw = import_warp()
        wp = self._wp
        self.model = build_model(timestep, unclamped_damping)
        self.n = n
        self.substeps = substeps
        self.device = wp.get_device(device)
        with wp.ScopedDevice(self.device):
            self._m = self._mjw.put_model(self.model)
            self._d = self._mjw.make_data(self.model, nworld=n)
        m = self.model
        self.qpos, self.qvel = np.zeros((n, m.nq)), np.zeros((n, m.nv))
        self.ctrl = np.zeros((n, m.nu))
        self._floor_geoms = self._collision_geoms()
        self._refresh()

    def _run(self, *stages) -> None:
        with self._wp.ScopedDevice(self.device):
            for stage in stages:
                stage(self._m, self._d)

    def _refresh(self) -> None:
        """Body, geom and site poses and body velocities at the current state, copied to the host arrays."""
        mjw, d = self._mjw, self._d
        self._run(mjw.kinematics, mjw.com_pos, mjw.com_vel)
        self.qpos[:] = d.qpos.numpy()
        self.qvel[:] = d.qvel.numpy()
        self._xpos = d.xpos.numpy().astype(float)
        self._xmat = quat_to_mat(d.xquat.numpy().astype(float)).reshape(self.n, -1, 9)
        self._geom_xpos = d.geom_xpos.numpy().astype(float)
        self._geom_xmat = quat_to_mat(d.geom_xquat.numpy().astype(float)).reshape(self.n, -1, 9)
        self._cvel = d.cvel.numpy().astype(float)
        self._subtree_com = d.subtree_com.numpy().astype(float)
        self.site_pos = d.site_xpos.numpy().astype(float)

    def _reset_worlds(self, mask: np.ndarray) -> None:
        """Clear the masked worlds to the model's defaults (time, warm starts, state)."""
        wp = self._wp
        self._run(lambda m, d: self._mjw.reset_data(m, d, reset=wp.array(mask, dtype=bool, device=self.device)))

    def set_state(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        """Reset simulations ``ids`` to the given state and compute their kinematics."""
        ids = np.asarray(ids, dtype=np.int64)
        if ids.size == 0:
            return
        mask = np.zeros(self.n, dtype=bool)
        mask[ids] = True
        self._reset_worlds(mask)
        self.qpos[ids], self.qvel[ids], self.ctrl[ids] = qpos, qvel, ctrl
        d = self._d
        d.qpos.assign(self.qpos.astype(np.float32))
        d.qvel.assign(self.qvel.astype(np.float32))
        d.ctrl.assign(self.ctrl.astype(np.float32))
        self._refresh()

    def step(self, ctrl: np.ndarray) -> np.ndarray:
        """Apply PD targets and advance every world by one control period. Returns the (N,) mask of worlds whose
        state stopped being finite (those are reset to the model's defaults)."""
        self.ctrl[:] = ctrl
        self._d.ctrl.assign(self.ctrl.astype(np.float32))
        self._run(*[self._mjw.step] * self.substeps)
        self._refresh()
        failed = ~(np.isfinite(self.qpos).all(axis=1) & np.isfinite(self.qvel).all(axis=1))
        if failed.any():
            self._reset_worlds(failed)
            self._refresh()
        return failed

    def close(self) -> None:
        self._m = self._d = None
