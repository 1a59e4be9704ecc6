"""Drive the deixis humanoid from an ONNX bundle (`deixis export POLICY --onnx x.onnx`) with mujoco, numpy and
onnxruntime only: the state graph takes MuJoCo's qpos and qvel and builds the policy's observation itself.

    python drive_onnx.py x.onnx.json --target 2.0 -0.9 1.45 --seconds 2.4 --out tip.npy

writes the pointing fingertip's world position (m) at every control step, the start included: (steps + 1, 3).
"""

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np
import onnxruntime as ort

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("sidecar", type=Path, help="the bundle's x.onnx.json")
parser.add_argument("--target", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"))
parser.add_argument("--hand", choices=("right", "left"), default=None, help="default: the target's side")
parser.add_argument("--seconds", type=float, default=2.4)
parser.add_argument("--out", type=Path, default=None, help="save the fingertip path here (.npy)")
args = parser.parse_args()

info = json.loads(args.sidecar.read_text())
folder = args.sidecar.parent
model = mujoco.MjModel.from_xml_path(str(folder / info["bundle"]["mjcf"]))
data = mujoco.MjData(model)
session = ort.InferenceSession(str(folder / info["bundle"]["state_graph"]), providers=["CPUExecutionProvider"])

data.qpos[:] = info["start"]["qpos"]  # the standing rest pose, at rest, holding it
data.ctrl[:] = data.qpos[7:]
mujoco.mj_kinematics(model, data)

hand = args.hand or ("left" if args.target[1] > 0.05 else "right")
order = info["observation"]["hand_one_hot_order"]
joints = info["action"]["joints"]
rest, half, lo, hi, margin = (np.array([j[k] for j in joints]) for k in ("rest", "half_width", "lo", "hi", "margin"))
control, inputs = info["control"], info["state_graph"]["inputs"]
steps = int(round(args.seconds * control["rate_hz"]))
feeds = {"target": np.array([args.target]), "hand": np.eye(len(order))[[order.index(hand)]]}
if "context" in inputs:  # no distractors: every slot empty
    feeds["context"] = np.zeros([1] + inputs["context"]["shape"][1:])
    feeds["context_mask"] = np.zeros([1] + inputs["context_mask"]["shape"][1:])
if "withdrawn" in inputs:  # the target stands throughout
    feeds["withdrawn"] = np.zeros((1, 1))
RISE_S = 0.75  # a policy told its tempo: the rise asked of it (s)
tip = model.site(f"{hand}_fingertip").id
path = [data.site_xpos[tip].copy()]
for step in range(steps):
    feeds["qpos"], feeds["qvel"] = data.qpos[None].copy(), data.qvel[None].copy()
    if "phase" in inputs:
        feeds["phase"] = np.array([[min(step * control["control_dt_s"] / args.seconds, 1.0)]])
    if "tempo" in inputs:  # the asked rise, and the time since the target appeared over it
        feeds["tempo"] = np.array([[RISE_S, min(step * control["control_dt_s"] / RISE_S, 2.0)]])
    action = session.run(["action"], feeds)[0][0]
    data.ctrl[:] = np.clip(rest + np.clip(action, -1, 1) * half, lo - margin, hi + margin)  # PD targets
    for _ in range(control["substeps"]):
        mujoco.mj_step(model, data)
    mujoco.mj_kinematics(model, data)
    path.append(data.site_xpos[tip].copy())
path = np.array(path)
print(f"{hand} fingertip after {args.seconds:g} s: ({', '.join(f'{v:.3f}' for v in path[-1])}) m, "
      f"{np.linalg.norm(path[-1] - args.target):.2f} m from the target")
if args.out:
    np.save(args.out, path)
