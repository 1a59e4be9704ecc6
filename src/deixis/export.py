"""A policy as one ONNX graph, to run without deixis or torch (onnxruntime, or any ONNX runtime).

The graph takes raw observations ``obs`` (N, D) float32, exactly as the pointing environment returns them,
normalises them as the policy does (``clip((obs - mean) / sqrt(var + eps), -clip, clip)``, in float64 like
``Policy.act``), runs the actor and returns the deterministic action ``action`` (N, 28) float32 clipped to
[-1, 1]. A JSON sidecar (``<file>.onnx.json``) says what the graph needs and what its output means: the
observation layout, the action -> PD target mapping per joint, the control rate and the training record.

The exporter is torch's TorchScript-based one (``torch.onnx.export(..., dynamo=False)``): the graph is a plain
MLP (Sub, Div, Clip, Gemm, Elu), which it writes with nothing but torch, while the torch.export-based exporter
(torch's default since 2.9) also needs ``onnxscript``. torch calls the TorchScript exporter deprecated; a torch
without it gives a one-line error here.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from deixis.errors import DeixisError
from deixis.fileio import atomic_paths, check_output_file

SIDECAR_FORMAT = "deixis-onnx-policy"
SIDECAR_VERSION = 1
OPSET = 17
INSTALL_HINT = "ONNX export needs onnx and onnxruntime: pip install 'deixis[export]' (or pip install onnx onnxruntime)"


def require_onnx() -> None:
    """Refuse, in one line, when onnx or onnxruntime is missing."""
    try:
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError as err:
        raise DeixisError(f"{INSTALL_HINT} ({err.name or 'onnx'} is not installed)") from None


def sidecar_path(onnx_path: str | Path) -> Path:
    """The sidecar of ``x.onnx``: ``x.onnx.json`` beside it."""
    onnx_path = Path(onnx_path)
    return onnx_path.with_name(onnx_path.name + ".json")


def check_onnx_output(path: str | Path, force: bool = False) -> tuple[Path, Path]:
    """Refuse, before any work, an output name that is not ``*.onnx``, exists (or its sidecar does) without
    ``force``, or cannot be written."""
    path = Path(path)
    if path.suffix.lower() != ".onnx":
        raise DeixisError(f"--onnx {path}: give a file name ending in .onnx")
    check_output_file(path, force=force, flag="--onnx")
    side = sidecar_path(path)
    check_output_file(side, force=force, flag="--onnx (its sidecar)")
    return path, side


def _graph_module(policy):
    import torch
    from torch import nn

    normalizer = policy.normalizer

    class NormalisedActor(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.register_buffer("obs_mean", torch.tensor(np.asarray(normalizer.mean), dtype=torch.float64))
            self.register_buffer("obs_std", torch.tensor(np.sqrt(np.asarray(normalizer.var) + normalizer.eps),
                                                         dtype=torch.float64))
            self.clip = float(normalizer.clip)
            self.mean_net = policy.actor.mean_net

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            z = torch.clamp((obs.to(torch.float64) - self.obs_mean) / self.obs_std, -self.clip, self.clip)
            return torch.clamp(self.mean_net(z.to(torch.float32)), -1.0, 1.0)

    return NormalisedActor().eval()


def action_mapping(policy) -> dict[str, Any]:
    """How an action becomes PD targets (radians), per joint, for the policy's sim config."""
    from deixis.body import humanoid
    from deixis.sim.config import SimConfig
    from deixis.sim.env import ActionMap

    config = SimConfig.from_dict(policy.sim_config)
    h = humanoid()
    amap = ActionMap(config.action_widen)
    lo, hi = h.joint_ranges[:, 0], h.joint_ranges[:, 1]
    margin = config.action_widen * (hi - lo)
    joints = [{"name": name, "rest": float(amap.rest[i]), "half_width": float(amap.half_width[i]),
               "lo": float(lo[i]), "hi": float(hi[i]), "margin": float(margin[i])}
              for i, name in enumerate(h.joint_names)]
    return {
        "size": len(joints),
        "meaning": "normalised PD targets of the 28 hinge joints, in joint order; action 0 is the standing rest pose",
        "target": "target = clip(rest + action * half_width, lo - margin, hi + margin), radians; "
                  "half_width = (hi - lo) / 2 + margin, margin = action_widen * (hi - lo)",
        "action_widen": float(config.action_widen),
        "joints": joints,
    }, config


def describe(policy, onnx_name: str) -> dict[str, Any]:
    """The sidecar's content: what the graph takes and gives, and where the policy came from."""
    import torch

    from deixis.body import HANDS

    action, config = action_mapping(policy)
    normalizer = policy.normalizer
    meta = policy.meta
    training = meta.get("training") or {}
    env = training.get("environment", {})
    layout = [{"name": name, "start": s.start, "stop": s.stop} for name, s in policy.obs_layout.items()]
    return {
        "format": SIDECAR_FORMAT, "version": SIDECAR_VERSION,
        "model": onnx_name,
        "inputs": {"obs": {"dtype": "float32", "shape": ["batch", policy.obs_size],
                           "meaning": "raw observations, as deixis's PointingVecEnv returns them (not normalised)"}},
        "outputs": {"action": {"dtype": "float32", "shape": ["batch", action["size"]], "range": [-1.0, 1.0],
                               "meaning": "deterministic action (the Gaussian's mean), clipped to [-1, 1]"}},
        "observation": {
            "size": policy.obs_size, "layout": layout,
            "normalisation": "inside the graph: clip((obs - mean) / sqrt(var + eps), -clip, clip), in float64",
            "clip": float(normalizer.clip), "eps": float(normalizer.eps),
            "frames": "the character's heading frame (yaw removed, z up, origin at the root; deixis.sim.observations): "
                      "body positions relative to the root, rotations as 6-D tangent/normal, velocities; target "
                      "relative to the root (m); phase (deepmimic policies only) = elapsed / clip duration; aim (sim "
                      "observe_aim policies only): the unit pointing ray (origin -> tip under the sim's pointing_rule) "
                      "and the unit direction tip -> target",
            "hand_one_hot_order": list(HANDS),
        },
        "action": action,
        "control": {"rate_hz": round(1.0 / config.control_dt, 6), "control_dt_s": config.control_dt,
                    "physics_timestep_s": config.timestep, "substeps": config.substeps,
                    "pd": "the targets are held for substeps physics steps of MuJoCo's position actuators "
                          "(deixis/body/humanoid.xml); a fraction pd_unclamped_damping of each actuator's kv "
                          "acts as joint damping outside its torque limit",
                    "pd_unclamped_damping": config.pd_unclamped_damping},
        "policy": {
            "experiment": policy.name, "source": policy.source, "mode": config.mode,
            "samples": meta.get("samples"), "iterations": meta.get("iterations"), "seed": meta.get("seed"),
            "wall_seconds": meta.get("wall_seconds"),
            "training": {"command": training.get("command"), "commit": env.get("git_commit"),
                         "note": training.get("note"), "dataset": (training.get("dataset") or {}).get("name"),
                         "selection": (training.get("dataset") or {}).get("selection")} if training else None,
        },
        "exported_with": {"exporter": "torch.onnx.export (TorchScript-based, dynamo=False)", "opset": OPSET,
                          "torch": torch.__version__},
    }


def export_onnx(policy, path: str | Path, force: bool = False) -> tuple[Path, Path]:
    """Write ``policy`` as ONNX at ``path`` and its sidecar at ``path + '.json'``, both atomically (a failure
    leaves neither). Returns the two paths."""
    require_onnx()
    import onnx
    import torch

    path, side = check_onnx_output(path, force)
    module = _graph_module(policy)
    info = describe(policy, path.name)
    with atomic_paths([path, side]) as (tmp_onnx, tmp_side):  # the graph and its sidecar move in together
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # torch's notices that this exporter is deprecated
                torch.onnx.export(module, (torch.zeros(1, policy.obs_size),), str(tmp_onnx), dynamo=False,
                                  input_names=["obs"], output_names=["action"], opset_version=OPSET,
                                  dynamic_axes={"obs": {0: "batch"}, "action": {0: "batch"}})
        except (TypeError, RuntimeError, ImportError) as err:
            raise DeixisError(f"torch {torch.__version__} could not export the policy to ONNX "
                              f"({' '.join(str(err).split())[:200]})") from None
        model = onnx.load(str(tmp_onnx))
        model.doc_string = (f"deixis policy {policy.name}: raw observations (N, {policy.obs_size}) -> actions "
                            f"(N, {info['action']['size']}) in [-1, 1]; see {side.name}")
        for key, value in (("deixis_experiment", policy.name), ("deixis_sidecar", side.name)):
            entry = model.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.checker.check_model(model)
        onnx.save(model, str(tmp_onnx))
        tmp_side.write_text(json.dumps(info, indent=1) + "\n")
    return path, side
