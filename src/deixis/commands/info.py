"""``deixis info FILE``: a short summary of any supported motion file (frames, rate, duration, joints or
markers, annotations), or of a policy file (``.pt`` or a bundled name): how it was trained and on what."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("info", help="summarise a motion file (.npz, .bvh, .txt/.json DeepMimic, .c3d) or a policy "
                                    "(.pt, or a bundled name): its training record")
    p.add_argument("file", help="the file to summarise (a policy: policy.pt or a bundled name such as amp-fr)")
    p.set_defaults(func=run)


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:.2f}" for x in v) + ")"


def clip_lines(clip) -> list[str]:
    """Summary lines of a MotionClip."""
    import numpy as np

    from deixis import transforms as tf
    from deixis.body import humanoid
    from deixis.pointing import quadrant, quadrant_height

    heading = np.rad2deg(tf.heading_angle(clip.root_quat[[0, -1]]))
    lines = [
        f"  frames     {clip.n_frames} at {clip.fps:g} fps, {clip.duration:.3f} s",
        f"  joints     {clip.joints.shape[1]} ({humanoid().joint_names[0]} ... {humanoid().joint_names[-1]})",
        f"  root       start {_vec(clip.root_pos[0])} m, end {_vec(clip.root_pos[-1])} m, "
        f"heading {heading[0]:.0f} -> {heading[1]:.0f} deg",
    ]
    if clip.source:
        lines.insert(0, f"  source     {clip.source}")
    lines.append(f"  hand       {clip.hand or ('mixed' if clip.movements else '-')}")
    if clip.meta.get("pointing_rule"):  # deixis generate's: the rule its policy aims by
        from deixis.pointing import RULE_RAYS

        rule = clip.meta["pointing_rule"]
        lines.append(f"  rule       {rule} ({RULE_RAYS.get(rule, '?')}): the pointing_angle_deg curve's; "
                     "pointing_angle_deg_by_rule has every rule's")
    lines.append(f"  targets    {len(clip.targets)}" + "".join(
        f"\n             {t.id}: {_vec(t.position)} m, {quadrant(t.position)} ({quadrant_height(t.position)})"
        + ("" if t.onset is None else f", shown at {t.onset:.2f} s") for t in clip.targets))
    lines.append(f"  movements  {len(clip.movements)}" + "".join(
        f"\n             {m.hand} {m.start:.2f}-{m.end:.2f} s (rise {m.rise_time:.2f} s, hold to {m.hold_end:.2f} s)"
        + (f" -> {m.target_id}" if m.target_id else "") for m in clip.movements))
    if clip.speech:
        words = " ".join(s.word for s in clip.speech)
        lines.append(f'  speech     "{words}" ({len(clip.speech)} words, {clip.speech[0].start:.2f}-{clip.speech[-1].end:.2f} s)')
    else:
        lines.append("  speech     -")
    notes = clip.meta.get("import_notes", [])
    other = sorted(k for k in clip.meta if k != "import_notes")
    if other:
        lines.append(f"  meta       {', '.join(other)}")
    lines += [f"  note       {n}" for n in notes]
    return lines


def take_lines(take) -> list[str]:
    """Summary lines of a MarkerTake."""
    shown = ", ".join(take.labels[:12]) + (f", ... ({take.n_markers - 12} more)" if take.n_markers > 12 else "")
    lines = [
        f"  frames     {take.n_frames} at {take.rate:g} Hz, {take.duration:.3f} s",
        f"  markers    {take.n_markers}: {shown}",
        f"  occluded   {100 * take.occluded_fraction():.1f}% of samples",
    ]
    if "c3d_units" in take.meta:
        lines.append(f"  units      file in {take.meta['c3d_units']}, shown in metres")
    return lines


def spread_lines(name: str | None) -> list[str]:
    """How far one seed's numbers are to be trusted: the spread of a bundled policy's recipe over seeds."""
    from deixis.rl.policy import bundled_seed_spread

    if name is None:
        return []
    spread = bundled_seed_spread(name)
    if spread is None:
        return ["  seeds      this seed only: the recipe's spread over seeds is not measured yet (its numbers are "
                "one draw)"]
    lines = [f"  seeds      {spread['seeds']} seeds of the recipe, same budget, {spread['split']!r} split "
             "(mean ± sd [Student-t 95 % interval]; this file is the first seed):"]
    for metric in ("r_max", "r_mean", "fall_rate"):
        s, own = spread["over_seeds"][metric], spread["bundled_seed"][metric]
        ci = "" if s["ci95"] is None else f" [{s['ci95'][0]:.3f}, {s['ci95'][1]:.3f}]"
        lines.append(f"             {metric:<9} {s['mean']:.3f} ± {s['sd']:.3f}{ci}; this seed {own:.3f}")
    if spread.get("how"):
        lines.append(f"             how: {spread['how']}")
    return lines


def policy_lines(policy, bundled: str | None = None) -> list[str]:
    """Summary lines of a policy file: its training, the record of how it was made, what evaluation's held-out
    guard knows of its targets, and (a bundled policy, ``bundled`` its name) its recipe's spread over seeds."""
    from deixis.pointing import RULE_RAYS, rule_label
    from deixis.sim.config import recorded

    meta = policy.meta
    sim = recorded(meta.get("sim_config", {}))  # what the file recorded, flat or by section
    record = meta.get("training")
    lines = [f"  experiment {meta.get('experiment', '?')}"
             + (f" (trained as {meta['trained_as']})" if meta.get("trained_as") else ""),
             f"  trained    {meta.get('samples', '?'):,} samples, {meta.get('iterations', '?')} iterations, "
             f"{meta.get('wall_seconds', '?')} s, seed {meta.get('seed', '?')}"]
    goal = f"{sim.get('target_source', '?')} targets"
    if sim.get("target_source") == "region":
        goal += " in region " + " x ".join(f"[{lo:g}, {hi:g}]" for lo, hi in sim.get("target_region", []))
    elif sim.get("target_source") == "space":
        (a0, a1), (d0, d1), (h0, h1) = (sim.get(k, ("?", "?")) for k in (
            "target_azimuth_deg", "target_distance", "target_height"))
        elevation = sim.get("target_elevation_deg") or ()
        spread = (f"elevation {elevation[0]:g}..{elevation[1]:g} deg from the eye" if elevation else
                  f"height {h0:g}-{h1:g} m")
        goal += (f" anywhere: azimuth {a0:g}..{a1:g} deg, distance {d0:g}-{d1:g} m, {spread}, "
                 f"{sim.get('clip_target_fraction', 0):.0%} of them the clips' own")
    if sim.get("target_jitter"):
        goal += f", jittered in a {sim['target_jitter']:g} m cube"
    lines.append(f"  goal       {goal}; {len(meta.get('train_targets', []))} training targets recorded")
    rule = sim.get("pointing_rule", "forearm")
    lines.append(f"  rule       {rule_label(rule)} ({RULE_RAYS[rule]}); hand {sim.get('hand', 'clip')}")
    if policy.mirrored_hand:
        lines.append(f"  mirrored hand: {policy.mirrored_hand} (its episodes run as the mirror image of the other hand's; "
                     "`deixis mirror`, docs/design.md D57)")
    lines += spread_lines(bundled)
    if record is None:
        lines.append("  record     none: trained before deixis wrote training records (no command, code revision, "
                     "dataset hash or machine)")
        return lines
    data = record.get("dataset", {})
    env = record.get("environment", {})
    lines += [
        f"  record     {record.get('note', 'written by the trainer')}",
        f"  command    {record.get('command', '?')}",
        *([f"  started    from policy {start.get('policy', '?')} ({start.get('samples', 0):,} samples, sha256 "
           f"{str(start.get('sha256', '?'))[:16]})"] if (start := record.get("init_policy")) else []),
        f"  code       deixis {env.get('deixis', '?')}, git {env.get('git_commit', '?')}",
        f"  dataset    {data.get('name', '?')} ({'synthetic' if data.get('synthetic') else 'recorded'}, generator "
        f"version {data.get('generator_version', '-')}), {data.get('content_hash', '?')}",
        f"  clips      selection {data.get('selection', '?')!r}: {len(data.get('movements', []))} movements",
        f"  checked on {record.get('eval_split', '?')!r} during training",
        f"  software   python {env.get('python', '?')}, torch {env.get('torch', '?')}, mujoco {env.get('mujoco', '?')}, "
        f"numpy {env.get('numpy', '?')}",
        f"  machine    {env.get('cpu', '?')} ({env.get('cpu_count', '?')} CPUs, torch kernels "
        f"{env.get('torch_cpu_capability', '?')})",
    ]
    for resumed in record.get("resumed", []):
        lines.append(f"  resumed    {resumed.get('started', '?')}: {resumed.get('command', '?')}")
    config = record.get("config")
    if config:
        import yaml

        lines.append("  config     (resolved, as trained)")
        lines += ["    " + line for line in yaml.safe_dump(config, sort_keys=False).splitlines()]
    return lines


def run(args: argparse.Namespace) -> int:
    from deixis.motion.c3d import MarkerTake
    from deixis.motion.io import format_of, load
    from deixis.rl.policy import bundled_name, load_policy

    if args.file.lower().endswith(".pt") or bundled_name(args.file) is not None and not Path(args.file).exists():
        policy = load_policy(args.file)
        print(f"{args.file}: policy ({policy.source or 'deixis policy file'})")
        bundled = bundled_name(args.file) if not Path(args.file).exists() else None
        print("\n".join(policy_lines(policy, bundled)))
        return 0
    obj = load(args.file)
    if isinstance(obj, MarkerTake):
        print(f"{args.file}: marker take ({format_of(args.file)})")
        print("\n".join(take_lines(obj)))
    else:
        print(f"{args.file}: motion clip ({format_of(args.file)})")
        print("\n".join(clip_lines(obj)))
    return 0
