"""``deixis export POLICY --onnx out.onnx``: a policy as an ONNX bundle to run without deixis or torch: ``out.onnx``
(raw observations in, actions in [-1, 1] out), ``out.state.onnx`` (raw MuJoCo state in: the graph builds the
observation), ``out.xml`` (the MJCF it trained on) and the JSON sidecar ``out.onnx.json`` (the observation, the
start state, the action -> PD target mapping per joint, the control loop, the training record).
``examples/drive_onnx.py`` drives the character from it. Needs ``pip install 'deixis[export]'``."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="a policy as an ONNX bundle (graphs on observations and on MuJoCo state, "
                                      "the MJCF, a JSON sidecar)", description=__doc__)
    p.add_argument("policy", help="policy file or bundled name (e.g. amp-fr)")
    p.add_argument("--onnx", required=True, metavar="OUT.onnx",
                   help="the ONNX file to write; OUT.state.onnx, OUT.xml and the sidecar OUT.onnx.json beside it")
    p.add_argument("--force", action="store_true", help="replace the bundle's files if they exist")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from deixis.outputs.export import check_onnx_output, export_onnx, require_onnx
    from deixis.rl.policy import load_policy

    require_onnx()
    check_onnx_output(args.onnx, args.force)  # before loading anything
    policy = load_policy(args.policy)
    from deixis.outputs.export import bundle_paths

    model, sidecar = export_onnx(policy, args.onnx, force=args.force)
    paths = bundle_paths(model)
    print(f"wrote {model} (obs ({policy.obs_size},) float32 -> action (28,) in [-1, 1]), {paths['state']} (MuJoCo "
          f"qpos, qvel, target, hand -> action), {paths['mjcf']} and {sidecar}; drive it with examples/drive_onnx.py")
    return 0
