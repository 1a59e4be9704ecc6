"""A policy as an ONNX bundle, to run without deixis or torch (mujoco, numpy and onnxruntime, or any ONNX runtime).

``export_onnx(policy, "x.onnx")`` writes four files, each atomically:
- ``x.onnx``: raw observations ``obs`` (N, D) float32, exactly as the pointing environment returns them,
  normalised as the policy does (``clip((obs - mean) / sqrt(var + eps), -clip, clip)``, in float64 like
  ``Policy.act``), the actor, and the deterministic action ``action`` (N, 28) float32 clipped to [-1, 1];
- ``x.state.onnx``: the same policy on raw MuJoCo state: ``qpos`` (N, 35), ``qvel`` (N, 34), ``target``
  (N, 3), ``hand`` (N, 2, one-hot, order ``HANDS``), and where the policy observes them ``phase`` (N, 1) and
  ``context`` (N, K, 3) with ``context_mask`` (N, K), all float64. The graph builds the observation itself
  (``StateObservation``: the humanoid's forward kinematics and body velocities from qpos and qvel, then
  ``sim.observations``' functions' arithmetic) and returns ``action`` and the ``obs`` it built;
- ``x.xml``: the MJCF the policy was trained on (its physics timestep, and the PD damping moved out of the
  torque limits as ``SimConfig.physics.pd_unclamped_damping`` says);
- ``x.onnx.json``: the sidecar: the files, the observation (bodies in order, what each feature is, the
  frames), the start state, the action -> PD target mapping per joint, the control loop and the training record.
``examples/drive_onnx.py`` drives the character from the bundle with nothing else.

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
SIDECAR_VERSION = 2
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


def bundle_paths(onnx_path: str | Path) -> dict[str, Path]:
    """The bundle's files for ``x.onnx``: the observation graph, the state graph, the MJCF and the sidecar."""
    onnx_path = Path(onnx_path)
    stem = onnx_path.with_suffix("")
    return {"onnx": onnx_path, "state": stem.with_name(stem.name + ".state.onnx"),
            "mjcf": stem.with_name(stem.name + ".xml"), "sidecar": sidecar_path(onnx_path)}


def check_onnx_output(path: str | Path, force: bool = False) -> tuple[Path, Path]:
    """Refuse, before any work, an output name that is not ``*.onnx``, exists (or a file of its bundle does)
    without ``force``, or cannot be written."""
    path = Path(path)
    if path.suffix.lower() != ".onnx":
        raise DeixisError(f"--onnx {path}: give a file name ending in .onnx")
    check_output_file(path, force=force, flag="--onnx")
    paths = bundle_paths(path)
    for key, what in (("state", "its state graph"), ("mjcf", "its MJCF"), ("sidecar", "its sidecar")):
        check_output_file(paths[key], force=force, flag=f"--onnx ({what})")
    return path, paths["sidecar"]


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

    actor = NormalisedActor().eval()
    return _mirrored_module(policy, actor) if policy.mirrored_hand else actor


def _mirrored_module(policy, actor):
    """``actor`` run as ``Policy.act`` runs a mirrored policy: the mirrored hand's rows reflected in, the
    actor's action for them reflected out (constant gathers and signs, then a select on the hand's one-hot)."""
    import torch
    from torch import nn

    mirror = policy.mirror
    hand_column = mirror.column

    class MirroredActor(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.actor = actor
            self.register_buffer("obs_perm", torch.as_tensor(mirror.obs_perm, dtype=torch.int64))
            self.register_buffer("obs_sign", torch.as_tensor(mirror.obs_sign, dtype=torch.float32))
            self.register_buffer("act_perm", torch.as_tensor(mirror.act_perm, dtype=torch.int64))
            self.register_buffer("act_sign", torch.as_tensor(mirror.act_sign, dtype=torch.float32))

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            mirrored = obs[:, hand_column:hand_column + 1] > 0.5
            reflected = torch.index_select(obs, 1, self.obs_perm) * self.obs_sign.to(obs.dtype)
            action = self.actor(torch.where(mirrored, reflected, obs))
            return torch.where(mirrored, torch.index_select(action, 1, self.act_perm) * self.act_sign, action)

    return MirroredActor().eval()


def _quat_mat(q):
    """(N, 3, 3) rotation matrices of quaternions (N, 4), w x y z, normalised first (as MuJoCo does)."""
    import torch

    q = q / torch.linalg.norm(q, dim=-1, keepdim=True)
    w, x, y, z = q.unbind(-1)
    rows = [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]
    return torch.stack(rows, dim=-1).reshape(q.shape[:-1] + (3, 3))


def _hinge_terms(axis: np.ndarray):
    """The constants of Rodrigues' rotation about the unit ``axis``: R(q) = I + sin q K + (1 - cos q) K^2."""
    import torch

    x, y, z = np.asarray(axis, float)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return tuple(torch.tensor(a, dtype=torch.float64) for a in (np.eye(3), k, k @ k))


def _hinge_mat(terms, angle):
    """(N, 3, 3) rotations by ``angle`` (N,) about a hinge's axis (``_hinge_terms``)."""
    import torch

    eye, k, k2 = terms
    return eye + torch.sin(angle)[:, None, None] * k + (1 - torch.cos(angle))[:, None, None] * k2


def state_observation_module(config, with_phase: bool, context_objects: int, aim: bool, withdrawal: bool = False,
                             tempo: bool = False):
    """A torch module: raw MuJoCo state (qpos, qvel, target, one-hot hand[, phase][, context, mask][, withdrawn]
    [, tempo]) -> the policy's observation, as ``PointingVecEnv._observe`` builds it from MuJoCo's kinematics
    (``withdrawn``: 0 / 1, scaled by ``withdrawn_cue``; ``tempo``: the asked rise and the stroke's clock, scaled
    by ``tempo_scale``).

    Kinematics as MuJoCo's ``mj_kinematics`` (every hinge of this humanoid sits at its body's origin): a body's
    rotation is its parent's times its own offset rotation times its hinges' in order, its origin its parent's
    plus the parent's rotation of its offset. Velocities at body origins (world frame), as ``BatchPhysics.
    body_velocities`` takes them from MuJoCo's cvel: the free joint's qvel is the root's linear velocity (world)
    and angular velocity (its own frame); a hinge adds its world axis times its rate to the angular velocity;
    a body's origin moves as its parent's origin plus the parent's angular velocity across the offset."""
    import torch
    from torch import nn

    from deixis.body import HANDS, humanoid

    h = humanoid()
    m = h.model
    nb = m.nbody - 1  # the world body left out
    parents = [int(m.body_parentid[b + 1]) - 1 for b in range(nb)]
    offsets = [torch.tensor(m.body_pos[b + 1], dtype=torch.float64) for b in range(nb)]
    rotations = [_quat_mat(torch.tensor(m.body_quat[b + 1][None], dtype=torch.float64))[0] for b in range(nb)]
    hinges = [[(int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j]), torch.tensor(m.jnt_axis[j], dtype=torch.float64),
                _hinge_terms(m.jnt_axis[j]))
               for j in range(m.njnt) if m.jnt_bodyid[j] == b + 1 and m.jnt_type[j] == 3] for b in range(nb)]
    assert np.abs(m.jnt_pos).max() == 0.0, "the kinematics below put every hinge at its body's origin"
    site = {name: (int(m.site_bodyid[m.site(name).id]) - 1, torch.tensor(m.site_pos[m.site(name).id],
                                                                          dtype=torch.float64))
            for name in ("eye", *(f"{hand}_fingertip" for hand in HANDS))}
    arms = [h.hand_bodies(hand) for hand in HANDS]  # (elbow, wrist) per hand
    rule = config.reward.pointing_rule

    def rotate(rot, v):  # (N, 3, 3) @ (N, 3) or a constant (3,)
        return (rot @ (v if v.dim() == 2 else v.expand(rot.shape[0], 3))[..., None])[..., 0]

    class StateObservation(nn.Module):
        def forward(self, qpos, qvel, target, hand, *extra):  # extra: in state_inputs' order after hand
            extra = list(extra)
            phase = extra.pop(0) if with_phase else None
            context, context_mask = (extra.pop(0), extra.pop(0)) if context_objects else (None, None)
            withdrawn = extra.pop(0) if withdrawal else None
            told = extra.pop(0) if tempo else None
            n = qpos.shape[0]
            pos, rot, lin, ang = [], [], [], []
            for b in range(nb):
                if parents[b] < 0:
                    r = _quat_mat(qpos[:, 3:7])
                    pos.append(qpos[:, 0:3])
                    lin.append(qvel[:, 0:3])
                    ang.append(rotate(r, qvel[:, 3:6]))
                    rot.append(r)
                    continue
                rp, pp, wp = rot[parents[b]], pos[parents[b]], ang[parents[b]]
                p = pp + rotate(rp, offsets[b])
                r = rp @ rotations[b]
                w = wp
                for qadr, dadr, axis, terms in hinges[b]:
                    w = w + rotate(r, axis) * qvel[:, dadr:dadr + 1]
                    r = r @ _hinge_mat(terms, qpos[:, qadr])
                lin.append(lin[parents[b]] + torch.linalg.cross(wp, p - pp))
                pos.append(p)
                rot.append(r)
                ang.append(w)
            body_pos, body_rot = torch.stack(pos, 1), torch.stack(rot, 1)
            root = body_pos[:, 0]
            # Heading frame: the root's yaw removed (cos and sin of atan2(R10, R00), without atan2).
            r00, r10 = body_rot[:, 0, 0, 0], body_rot[:, 0, 1, 0]
            norm = torch.sqrt(r00 * r00 + r10 * r10)
            c, s_ = r00 / norm, r10 / norm
            zero, one = torch.zeros_like(c), torch.ones_like(c)
            heading = torch.stack([c, s_, zero, -s_, c, zero, zero, zero, one], -1).reshape(n, 3, 3)

            def frame(v):  # (N, K, 3) world vectors -> heading frame
                return v @ heading.transpose(1, 2)

            turned = heading[:, None] @ body_rot
            parts = [root[:, 2:3], frame(body_pos[:, 1:] - root[:, None]).reshape(n, -1),
                     torch.cat([turned[..., :, 0], turned[..., :, 2]], -1).reshape(n, -1),
                     frame(torch.stack(lin, 1)).reshape(n, -1), frame(torch.stack(ang, 1)).reshape(n, -1)]
            if with_phase:
                parts.append(phase)
            parts += [frame((target - root)[:, None])[:, 0], hand]
            if context_objects:
                mask = context_mask[..., None]
                parts.append(torch.cat([frame(context - root[:, None]) * mask, mask], -1).reshape(n, -1))
            if aim:
                if rule == "forearm":
                    points = [(body_pos[:, e], body_pos[:, w_]) for e, w_ in arms]
                else:
                    b, local = site["eye"]
                    eye = body_pos[:, b] + rotate(body_rot[:, b], local)
                    points = []
                    for name in (f"{hand_}_fingertip" for hand_ in HANDS):
                        b, local = site[name]
                        points.append((eye, body_pos[:, b] + rotate(body_rot[:, b], local)))
                origin = sum(hand[:, k:k + 1] * points[k][0] for k in range(len(HANDS)))
                tip = sum(hand[:, k:k + 1] * points[k][1] for k in range(len(HANDS)))
                vectors = torch.stack([tip - origin, target - tip], 1)
                length = torch.linalg.norm(vectors, dim=-1, keepdim=True)
                units = torch.where(length > 1e-9, vectors / torch.clamp(length, min=1e-9), torch.zeros_like(vectors))
                parts.append(frame(units).reshape(n, -1))
            if withdrawal:
                parts.append(config.observation.withdrawn_cue * withdrawn)
            if tempo:
                parts.append(config.observation.tempo_scale * told)
            return torch.cat(parts, 1)

    return StateObservation()


def _state_graph_module(policy, config):
    """qpos, qvel, target, hand[, phase][, context, context_mask] -> (action, obs): the observation built in
    the graph, then the normalised actor."""
    from torch import nn

    from deixis.sim.observations import observation_layout

    layout = policy.obs_layout
    flags = ("phase" in layout, config.context.context_objects or 0, "aim" in layout, "target_withdrawn" in layout,
             "tempo" in layout)
    observe = state_observation_module(config, *flags)
    actor = _graph_module(policy)
    assert list(observation_layout(*flags)) == list(layout)

    class StatePolicy(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.observe, self.actor = observe, actor

        def forward(self, *inputs):
            obs = self.observe(*inputs)
            return self.actor(obs), obs

    return StatePolicy().eval()


def state_inputs(policy, config) -> list[str]:
    """The state graph's inputs, in order."""
    names = ["qpos", "qvel", "target", "hand"]
    if "phase" in policy.obs_layout:
        names.append("phase")
    if config.context.context_objects:
        names += ["context", "context_mask"]
    if "target_withdrawn" in policy.obs_layout:
        names.append("withdrawn")
    if "tempo" in policy.obs_layout:
        names.append("tempo")
    return names


def trained_mjcf(config) -> str:
    """The humanoid's MJCF with the physics the policy trained under: ``SimConfig.physics.timestep`` and the share of
    PD damping moved out of the torque limits (``sim.physics.move_damping_out_of_torque_limits``)."""
    import re

    import mujoco

    from deixis.body import asset_xml

    xml = asset_xml()
    fraction = config.physics.pd_unclamped_damping or 0.0
    if fraction:  # MjSpec writes numbers to 6 digits; without moved damping the asset's own text is kept
        spec = mujoco.MjSpec.from_string(xml)
        joints = {j.name: j for j in spec.joints}
        for actuator in spec.actuators:
            kv = -actuator.biasprm[2]
            joints[actuator.target].damping[0] += fraction * kv
            actuator.biasprm[2] = -(1.0 - fraction) * kv
        spec.compile()
        xml = spec.to_xml()
    return re.sub(r'(<option\b[^>]*\btimestep=")[^"]*"', lambda m: f'{m[1]}{config.physics.timestep!r}"', xml, count=1)


def action_mapping(policy) -> dict[str, Any]:
    """How an action becomes PD targets (radians), per joint, for the policy's sim config."""
    from deixis.body import humanoid
    from deixis.sim.config import SimConfig
    from deixis.sim.env import ActionMap

    config = SimConfig.from_stored(policy.sim_config)
    h = humanoid()
    amap = ActionMap(config.physics.action_widen)
    lo, hi = h.joint_ranges[:, 0], h.joint_ranges[:, 1]
    margin = config.physics.action_widen * (hi - lo)
    joints = [{"name": name, "rest": float(amap.rest[i]), "half_width": float(amap.half_width[i]),
               "lo": float(lo[i]), "hi": float(hi[i]), "margin": float(margin[i])}
              for i, name in enumerate(h.joint_names)]
    return {
        "size": len(joints),
        "meaning": "normalised PD targets of the 28 hinge joints, in joint order; action 0 is the standing rest pose",
        "target": "target = clip(rest + action * half_width, lo - margin, hi + margin), radians; "
                  "half_width = (hi - lo) / 2 + margin, margin = action_widen * (hi - lo)",
        "action_widen": float(config.physics.action_widen),
        "joints": joints,
    }, config


def describe(policy, onnx_name: str) -> dict[str, Any]:
    """The sidecar's content: what the graph takes and gives, and where the policy came from."""
    import torch

    from deixis.body import HANDS

    from deixis.body import humanoid

    action, config = action_mapping(policy)
    normalizer = policy.normalizer
    meta = policy.meta
    training = meta.get("training") or {}
    env = training.get("environment", {})
    layout = [{"name": name, "start": s.start, "stop": s.stop} for name, s in policy.obs_layout.items()]
    h = humanoid()
    files = {k: p.name for k, p in bundle_paths(onnx_name).items()}
    inputs = state_inputs(policy, config)
    state_shapes = {"qpos": (["batch", 35], "MjData.qpos: root position (m), root quaternion w x y z, 28 hinge angles"),
                    "qvel": (["batch", 34], "MjData.qvel: root linear velocity (world), root angular velocity (the "
                                            "root's frame), 28 hinge rates"),
                    "target": (["batch", 3], "the target, world frame (m)"),
                    "hand": (["batch", 2], f"one-hot pointing hand, order {list(HANDS)}"),
                    "phase": (["batch", 1], "control steps taken x control_dt / episode seconds, clipped to [0, 1]"),
                    "context": (["batch", config.context.context_objects, 3], "distractors, world frame (m)"),
                    "context_mask": (["batch", config.context.context_objects], "1 for a distractor in its slot, 0 for an "
                                                                       "empty slot"),
                    "withdrawn": (["batch", 1], "1 once the target is withdrawn (the cue to retract), else 0"),
                    "tempo": (["batch", 2], "the rise asked (s), then the stroke's clock: seconds since the movement "
                                            "toward the target began over that rise, clipped to [0, 2]")}
    rest = h.qpos(*h.standing_root(), h.rest_pose())
    return {
        "format": SIDECAR_FORMAT, "version": SIDECAR_VERSION,
        "model": onnx_name,
        "bundle": {"observation_graph": files["onnx"], "state_graph": files["state"], "mjcf": files["mjcf"],
                   "sidecar": files["sidecar"],
                   "example": "examples/drive_onnx.py in the deixis repository (mujoco, numpy and onnxruntime only)"},
        "state_graph": {
            "inputs": {k: {"dtype": "float64", "shape": state_shapes[k][0], "meaning": state_shapes[k][1]}
                       for k in inputs},
            "outputs": {"action": {"dtype": "float32", "shape": ["batch", action["size"]], "range": [-1.0, 1.0]},
                        "obs": {"dtype": "float64", "shape": ["batch", policy.obs_size],
                                "meaning": "the observation the graph built (the observation graph's input)"}},
        },
        "start": {"qpos": [float(v) for v in rest], "qvel": "zeros", "ctrl": "qpos[7:] (hold the rest pose)",
                  "meaning": "the standing rest pose every deixis rollout starts from; the target is shown at once"},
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
            "bodies": list(h.body_names),
            "features": {
                "root_height": "the root body's z (m)",
                "body_pos": "bodies[1:] (the root left out) minus the root's position, rotated into the heading "
                            "frame, x y z per body",
                "body_rot": "every body's rotation matrix R (MjData.xmat) left-multiplied by the heading rotation H; "
                            "per body its first column (the body's x axis) then its third (z axis): 6 numbers",
                "body_linvel": "every body's origin's linear velocity (world; MuJoCo's cvel moved from the subtree "
                               "centre of mass to the body origin), rotated by H",
                "body_angvel": "every body's angular velocity (world), rotated by H",
                "phase": "deepmimic policies: control steps taken x control_dt / episode seconds, clipped to [0, 1]",
                "target": "target minus the root's position, rotated by H",
                "hand": f"one-hot pointing hand, order {list(HANDS)}",
                "context": "per slot: the distractor minus the root's position, rotated by H, times the mask bit; "
                           "then the mask bit",
                "aim": f"pointing rule {config.reward.pointing_rule}: the unit ray origin -> tip "
                       f"({'elbow -> wrist bodies' if config.reward.pointing_rule == 'forearm' else 'site eye -> site <hand>_fingertip'}) "
                       "then the unit direction tip -> target, both rotated by H (a zero vector stays zero)",
            },
            "heading": "H = [[c, s, 0], [-s, c, 0], [0, 0, 1]] with c, s the cosine and sine of "
                       "yaw = atan2(R[1, 0], R[0, 0]) of the root's rotation R: world vectors into the heading frame",
            "pointing_rule": config.reward.pointing_rule,
            "sites": {name: {"body": h.body_names[int(h.model.site_bodyid[h.site(name)]) - 1],
                             "pos": [float(v) for v in h.model.site_pos[h.site(name)]]}
                      for name in ("eye", *(f"{hand}_fingertip" for hand in HANDS))},
            "hand_one_hot_order": list(HANDS),
        },
        "action": action,
        "control": {"rate_hz": round(1.0 / config.control_dt, 6), "control_dt_s": config.control_dt,
                    "physics_timestep_s": config.physics.timestep, "substeps": config.physics.substeps,
                    "pd": f"the targets are held for substeps physics steps of MuJoCo's position actuators "
                          f"({files['mjcf']}, the humanoid's MJCF with this timestep); a fraction pd_unclamped_damping "
                          "of each actuator's kv acts as joint damping outside its torque limit (moved in the MJCF)",
                    "loop": "from start: each control step, action = graph(state); MjData.ctrl = the PD targets of "
                            "the action; mj_step substeps times",
                    "pd_unclamped_damping": config.physics.pd_unclamped_damping},
        "policy": {
            "experiment": policy.name, "source": policy.source, "mode": config.mode,
            "mirrored_hand": policy.mirrored_hand,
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

    from deixis.sim.config import SimConfig

    path, side = check_onnx_output(path, force)
    paths = bundle_paths(path)
    config = SimConfig.from_stored(policy.sim_config)
    module = _graph_module(policy)
    info = describe(policy, path.name)
    # the graphs, the MJCF and the sidecar move in together (or none of them)
    with atomic_paths([path, side, paths["state"], paths["mjcf"]]) as (tmp_onnx, tmp_side, tmp_state, tmp_mjcf):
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
        _export_state_graph(policy, config, tmp_state, info)
        tmp_mjcf.write_text(trained_mjcf(config))
        tmp_side.write_text(json.dumps(info, indent=1) + "\n")
    return path, side


def _export_state_graph(policy, config, path: Path, info: dict) -> None:
    """The state graph (``_state_graph_module``) as ONNX at ``path``."""
    import onnx
    import torch

    names = state_inputs(policy, config)
    k = config.context.context_objects or 0
    shapes = {"qpos": (1, 35), "qvel": (1, 34), "target": (1, 3), "hand": (1, 2), "phase": (1, 1),
              "context": (1, k, 3), "context_mask": (1, k), "withdrawn": (1, 1), "tempo": (1, 2)}
    example = tuple(torch.zeros(shapes[n], dtype=torch.float64) for n in names)
    example[0][:, 3] = 1.0  # a unit quaternion
    example[3][:, 0] = 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(_state_graph_module(policy, config), example, str(path), dynamo=False, input_names=names,
                          output_names=["action", "obs"], opset_version=OPSET,
                          dynamic_axes={n: {0: "batch"} for n in (*names, "action", "obs")})
    model = onnx.load(str(path))
    model.doc_string = (f"deixis policy {policy.name} on raw MuJoCo state: {', '.join(names)} -> action (N, 28) in "
                        f"[-1, 1] and the observation it built; see {info['bundle']['sidecar']}")
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
