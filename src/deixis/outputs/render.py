"""Offscreen rendering of humanoid motion: videos (MP4, GIF) and PNG strips, with the target drawn as a
sphere, the pointing ray under a pointing rule (forearm: elbow -> wrist; eye_fingertip: eye -> fingertip), and
optionally a translucent "ghost" (e.g. the ground-truth motion)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from deixis.errors import DeixisError
from deixis.fileio import atomic_path
from deixis.body import Pose
from deixis.pointing import rule_points

VIDEO_SUFFIXES = (".mp4", ".gif")
#: Image formats of ``write_strip``, by extension.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
GHOST_RGBA = np.array([0.55, 0.75, 1.0, 0.35], dtype=np.float32)
TARGET_RGBA = np.array([0.95, 0.15, 0.1, 1.0], dtype=np.float32)
RAY_RGBA = np.array([1.0, 0.8, 0.1, 0.9], dtype=np.float32)


def add_sphere(scene, pos: np.ndarray, radius: float = 0.06, rgba: np.ndarray = TARGET_RGBA) -> None:
    """Append a sphere to an ``MjvScene`` (ignored when the scene is full)."""
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0.0, 0.0]),
                        np.asarray(pos, float), np.eye(3).ravel(), np.asarray(rgba, np.float32))
    scene.ngeom += 1


def ray_end(origin: np.ndarray, tip: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Where a pointing ray (origin -> tip, drawn from the tip on) ends: as far out from the tip as the target."""
    origin, tip = np.asarray(origin, float), np.asarray(tip, float)
    direction = (tip - origin) / max(np.linalg.norm(tip - origin), 1e-9)
    return tip + direction * np.linalg.norm(np.asarray(target, float) - tip)


def ray_points(data, hand: str, rule: str = "forearm") -> tuple[np.ndarray, np.ndarray]:
    """(origin, tip) of ``hand``'s pointing ray under ``rule`` in posed MuJoCo ``data`` (after its kinematics),
    read by ``pointing.rule_points``, the one definition of each rule's two points."""
    pose = Pose(data.xpos[1:], None, data.site_xpos, None)  # MuJoCo's body 0 is the world
    origin, tip = rule_points(pose, hand, rule)
    return origin.copy(), tip.copy()


def pointing_ray(data, hand: str, target: np.ndarray, rule: str = "forearm") -> np.ndarray:
    """The drawn ray (2, 3): from the tip of ``rule``'s ray, along it, as far out as the target."""
    origin, tip = ray_points(data, hand, rule)
    return np.stack([tip, ray_end(origin, tip, target)])


def add_pointing_ray(scene, data, hand: str, target: np.ndarray, rule: str = "forearm") -> None:
    """Append ``hand``'s pointing ray under ``rule`` (``pointing_ray``) to an ``MjvScene``."""
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    start, end = pointing_ray(data, hand, target, rule)
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), RAY_RGBA)
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.006, start, end)
    scene.ngeom += 1


class MotionRenderer:
    """Renders humanoid poses (qpos rows) from a camera that looks at the character from the front-left."""

    def __init__(self, width: int = 640, height: int = 480, azimuth: float = 200.0, elevation: float = -12.0,
                 distance: float = 3.6, lookat: tuple[float, float, float] = (0.3, 0.0, 1.0)):
        self._home = (np.asarray(lookat, float), float(distance))
        import mujoco  # its GL backend was chosen in deixis/__init__, before any import of it
        from deixis.body import humanoid

        self._mj = mujoco
        self.humanoid = humanoid()
        self.model = self.humanoid.model
        self.data = mujoco.MjData(self.model)
        self.ghost_data = mujoco.MjData(self.model)
        # MuJoCo renders into the model's offscreen buffer (1280x720 as built); grow it to the asked size.
        buffer = self.model.vis.global_
        buffer.offwidth, buffer.offheight = max(buffer.offwidth, width), max(buffer.offheight, height)
        try:
            self.renderer = mujoco.Renderer(self.model, height, width)
        except Exception as err:  # no EGL device: retry with software rendering
            if os.environ.get("MUJOCO_GL") == "osmesa":
                raise DeixisError(f"offscreen rendering is unavailable ({' '.join(str(err).split())}); install "
                                  "libosmesa6 or an EGL driver") from None
            raise DeixisError(
                f"offscreen rendering of {width}x{height} with MUJOCO_GL={os.environ.get('MUJOCO_GL')} failed "
                f"({' '.join(str(err).split())}); try a smaller --size, or MUJOCO_GL=osmesa (Debian: apt-get install "
                "libosmesa6)"
            ) from None
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = lookat
        self.camera.distance = distance
        self.camera.azimuth = azimuth
        self.camera.elevation = elevation
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> "MotionRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def frame_target(self, target: np.ndarray) -> None:
        """Aim the camera between the character and ``target`` and back off so that both are in view."""
        lookat, distance = self._home
        target = np.asarray(target, float)
        self.camera.lookat[:] = 0.5 * (lookat + target)
        self.camera.distance = max(distance, 1.6 * float(np.linalg.norm(target[:2] - lookat[:2])) + 1.5)

    def frame(self, qpos: np.ndarray, target: np.ndarray | None = None, ghost_qpos: np.ndarray | None = None,
              ghost_offset: tuple[float, float, float] = (0.0, 0.0, 0.0), ray_hand: str | None = None,
              rule: str = "forearm") -> np.ndarray:
        """One RGB image (H, W, 3) of the pose ``qpos`` (35,); with ``target`` and ``ray_hand``, that hand's
        pointing ray under ``rule`` (the policy's own, so that the ray shows what its reward measured)."""
        mj = self._mj
        self.data.qpos[:] = qpos
        mj.mj_kinematics(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera)
        if ghost_qpos is not None:
            self.ghost_data.qpos[:] = ghost_qpos
            self.ghost_data.qpos[:3] += np.asarray(ghost_offset, float)
            mj.mj_kinematics(self.model, self.ghost_data)
            scene = self.renderer.scene
            first = scene.ngeom
            mj.mjv_addGeoms(self.model, self.ghost_data, self._option, self._perturb, mj.mjtCatBit.mjCAT_DYNAMIC, scene)
            for i in range(first, scene.ngeom):
                scene.geoms[i].rgba[:] = GHOST_RGBA
        if target is not None:
            add_sphere(self.renderer.scene, target)
            if ray_hand is not None:
                add_pointing_ray(self.renderer.scene, self.data, ray_hand, target, rule)
        return self.renderer.render().copy()

    def frames(self, qpos_seq: np.ndarray, **kwargs) -> list[np.ndarray]:
        ghost = kwargs.pop("ghost_seq", None)
        if kwargs.get("target") is not None:
            self.frame_target(kwargs["target"])
        out = []
        for i, q in enumerate(qpos_seq):
            g = None if ghost is None else ghost[min(i, len(ghost) - 1)]
            out.append(self.frame(q, ghost_qpos=g, **kwargs))
        return out


def write_video(images: list[np.ndarray], path: str | Path, fps: float) -> Path:
    """Write frames as MP4 (H.264 via imageio-ffmpeg) or GIF, chosen by the file's extension, atomically."""
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise DeixisError(f"{path}: unsupported video format {suffix!r}; use one of {', '.join(VIDEO_SUFFIXES)}")
    with atomic_path(path) as tmp:
        if suffix == ".gif":
            imageio.mimsave(tmp, images, format="GIF", duration=1000.0 / fps, loop=0)
        else:
            with imageio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
                for img in images:
                    writer.append_data(img)
    return path


def write_strip(images: list[np.ndarray], path: str | Path, count: int = 6) -> Path:
    """An image (PNG or JPEG, by the file's extension) of ``count`` evenly spaced frames side by side."""
    import imageio.v2 as imageio

    suffix = Path(path).suffix.lower()
    if suffix not in IMAGE_SUFFIXES:
        raise DeixisError(f"{path}: unsupported image format {suffix!r}; use one of {', '.join(IMAGE_SUFFIXES)}")
    idx = np.linspace(0, len(images) - 1, min(count, len(images))).round().astype(int)
    strip = np.concatenate([images[i] for i in idx], axis=1)
    with atomic_path(path) as tmp:
        imageio.imwrite(tmp, strip, format="PNG" if suffix == ".png" else "JPEG")
    return Path(path)
