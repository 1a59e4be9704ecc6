"""The figure of docs/dataset.md's sighting paragraph: the same targets pointed at by the paper distribution's
apex (people's way: the arm line 15-25 degrees off the eye line) and by the sighting distribution's (the head
on the extended arm), each with its arm line (shoulder -> fingertip, blue) and its eye line (eye -> fingertip,
orange) drawn on to the target's distance, and the angle between them.

    MUJOCO_GL=egl .venv/bin/python tools/sighting_figure.py [--out docs/dataset_sighting.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: (label, target, hand, camera azimuth): in front and low in front seen from the pointing side, to the side and
#: high seen from behind.
TARGETS = (("front", (2.0, -0.9, 1.45), "right", 90.0), ("low, front", (1.4, -0.3, 0.5), "right", 90.0),
           ("side, high", (0.6, -2.0, 2.0), "right", 0.0))
ARM_RGBA = np.array([0.15, 0.45, 0.95, 0.9], dtype=np.float32)
EYE_RGBA = np.array([1.0, 0.6, 0.05, 0.9], dtype=np.float32)


def _line(scene, start: np.ndarray, through: np.ndarray, length: float, rgba: np.ndarray) -> None:
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    end = start + length * (through - start) / np.linalg.norm(through - start)
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.008, start, end)
    scene.ngeom += 1


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from deixis.evaluation.referential import cue_angles_deg
    from deixis.fileio import atomic_path
    from deixis.outputs.render import MotionRenderer, add_sphere
    from deixis.synth.generate import ELBOW_BEND, SIGHTING_ELBOW_BEND
    from deixis.synth.pose import ApexSolver

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(ROOT / "docs/dataset_sighting.png"))
    args = parser.parse_args()
    solvers = {"paper apex": (ApexSolver(), np.mean(ELBOW_BEND["right"])),
               "sighting apex": (ApexSolver(sighting=True), np.mean(SIGHTING_ELBOW_BEND))}
    fig, axes = plt.subplots(len(solvers), len(TARGETS), figsize=(4.2 * len(TARGETS), 3.6 * len(solvers)))
    with MotionRenderer(width=560, height=480, azimuth=150.0, elevation=-10.0, distance=3.2) as renderer:
        h = renderer.humanoid
        root_pos, root_quat = h.standing_root()
        for row, (name, (solver, elbow)) in enumerate(solvers.items()):
            for col, (label, target, hand, azimuth) in enumerate(TARGETS):
                target = np.asarray(target, float)
                apex = solver.solve(target, hand, float(elbow), 0.0, np.random.default_rng(0))
                pose = h.fk(root_pos, root_quat, apex.joints[None])
                cues = {k: float(v[0]) for k, v in cue_angles_deg(pose, [hand], target[None]).items()}
                renderer.camera.lookat[:] = 0.5 * (np.array([0.0, 0.0, 1.3]) + target)
                renderer.camera.distance = 0.9 * float(np.linalg.norm(target[:2])) + 1.6
                renderer.camera.azimuth = azimuth
                mj = renderer._mj
                renderer.data.qpos[:] = np.concatenate([root_pos, root_quat, apex.joints])
                mj.mj_kinematics(renderer.model, renderer.data)
                renderer.renderer.update_scene(renderer.data, camera=renderer.camera)
                scene = renderer.renderer.scene
                tip = renderer.data.site_xpos[h.site(f"{hand}_fingertip")].copy()
                shoulder = renderer.data.xpos[h.body(f"{hand}_shoulder")].copy()
                eye = renderer.data.site_xpos[h.site("eye")].copy()
                reach = float(np.linalg.norm(target - tip)) + 0.3
                add_sphere(scene, target)
                _line(scene, shoulder, tip, float(np.linalg.norm(tip - shoulder)) + reach, ARM_RGBA)
                _line(scene, eye, tip, float(np.linalg.norm(tip - eye)) + reach, EYE_RGBA)
                ax = axes[row, col]
                ax.imshow(renderer.renderer.render())
                ax.set_xticks([]), ax.set_yticks([])
                ax.set_title(f"{name}, {label}: arm to eye line {cues['arm_eye_deg']:.1f}°\n"
                             f"arm line {cues['arm_target_deg']:.1f}°, eye line {cues['eye_target_deg']:.1f}° "
                             "off the target", fontsize=9)
    fig.text(0.5, 0.01, "blue: arm line (shoulder to fingertip); orange: eye line (eye to fingertip); red: target. "
             "GENERATED apexes (deixis.synth), no aim noise.", ha="center", fontsize=9)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
