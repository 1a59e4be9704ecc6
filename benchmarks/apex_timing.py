"""Does ``deixis generate --apex-at T`` land the stroke's apex at T? (goal: within 0.1 s for 90 % of the held-out
targets.)

For the 12 targets of the default dataset's ``test`` selection (target = the clip's first target, hand = its
first movement's hand) and each T of ``--apex-at``: generates the motion as ``deixis generate`` does
(``deixis.outputs.gestures.generate``), writes it as npz, reads it back and measures its apex on the file with the same
definition (``deixis.outputs.gestures.measure_phases``). A T earlier than the policy's apex can come for a target is
refused by the command (with the earliest possible T); it is counted as refused, and as a miss in the fraction
over all targets. Prints one row per target and T and writes benchmarks/results/apex_timing.json.

    .venv/bin/python benchmarks/apex_timing.py [--policy amp-fr] [--apex-at 1.0,1.5,2.5,3.0] [--duration 2.4]
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TOLERANCE_S = 0.1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default=None, help="policy (default: the best bundled one)")
    parser.add_argument("--apex-at", default="1.0,1.5,2.5,3.0", help="comma-separated apex times T (s)")
    parser.add_argument("--duration", type=float, default=2.4, help="seconds simulated from the target's onset")
    parser.add_argument("--fps", type=float, default=30.0, help="frame rate of the files")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "apex_timing.json"))
    args = parser.parse_args()

    from deixis.default_data import default_dataset
    from deixis.errors import DeixisError
    from deixis.outputs.gestures import Request, generate, measure_phases
    from deixis.motion import io
    from deixis.rl.policy import default_policy_name, load_policy

    policy = load_policy(args.policy or default_policy_name())
    clips = default_dataset().selection_clips("test")
    requests = [Request(f"test{i:02d}", c.targets[0].position, c.movements[0].hand) for i, c in enumerate(clips)]
    apex_times = [float(v) for v in args.apex_at.split(",") if v.strip()]
    started = time.time()
    rise = {r.name: g.rise_time_s for r, g in zip(requests, generate(policy, requests, args.duration, args.fps))}
    rows = []
    print(f"policy {policy.name}, {len(requests)} targets of the test selection, duration {args.duration:g} s, "
          f"{args.fps:g} fps")
    print(f"{'target':8s} {'hand':5s} {'rise s':>7s} {'T s':>5s} {'apex s':>8s} {'error s':>8s}")
    with tempfile.TemporaryDirectory() as tmp:
        for T in apex_times:
            for req in requests:
                row = {"target": req.name, "position": [float(v) for v in req.target], "hand": req.hand,
                       "rise_time_s": rise[req.name], "apex_at_s": T}
                timed = Request(req.name, req.target, req.hand, T)
                try:
                    [result] = generate(policy, [timed], args.duration, args.fps)
                except DeixisError as err:
                    row.update(status="refused", reason=str(err))
                    print(f"{req.name:8s} {req.hand:5s} {rise[req.name]:7.3f} {T:5.2f} {'refused':>8s}")
                    rows.append(row)
                    continue
                path = Path(tmp) / f"{req.name}.npz"
                io.save(result.clip, path)
                back = io.load(path)
                phases = measure_phases(back, req.hand)  # on the written file, with the same definition
                apex = None if phases is None else phases["apex"]
                error = None if apex is None else apex - T
                row.update(status="ok" if error is not None else "no apex", apex_s=apex, error_s=error,
                           stored_apex_s=back.meta["apex_s"], rest_s=result.rest_s, frames=back.n_frames)
                print(f"{req.name:8s} {req.hand:5s} {rise[req.name]:7.3f} {T:5.2f} "
                      f"{'-' if apex is None else f'{apex:8.3f}':>8s} {'-' if error is None else f'{error:+8.3f}':>8s}")
                rows.append(row)
    done = [r for r in rows if r["status"] == "ok"]
    errors = np.array([abs(r["error_s"]) for r in done])
    within = int(np.sum(errors <= TOLERANCE_S))
    summary = {
        "runs": len(rows), "timed": len(done), "refused": sum(r["status"] == "refused" for r in rows),
        "no_apex": sum(r["status"] == "no apex" for r in rows),
        "within_0.1s_of_timed": within / len(done) if done else None,
        "within_0.1s_of_all": within / len(rows) if rows else None,
        "median_abs_error_s": float(np.median(errors)) if done else None,
        "max_abs_error_s": float(errors.max()) if done else None,
        "rise_time_s": {"min": min(rise.values()), "median": float(np.median(list(rise.values()))),
                        "max": max(rise.values())},
        "per_apex_at": {f"{T:g}": {"timed": sum(r["status"] == "ok" and r["apex_at_s"] == T for r in rows),
                                   "refused": sum(r["status"] == "refused" and r["apex_at_s"] == T for r in rows)}
                        for T in apex_times},
    }
    print(f"timed {summary['timed']} of {summary['runs']} (refused as too early: {summary['refused']}, no apex: "
          f"{summary['no_apex']}); within {TOLERANCE_S} s: {within}/{len(done)} timed "
          f"({summary['within_0.1s_of_timed']:.0%}), {within}/{len(rows)} of all; median |error| "
          f"{summary['median_abs_error_s']:.4f} s, max {summary['max_abs_error_s']:.4f} s")
    out = {"benchmark": "apex_timing", "policy": policy.name, "duration_s": args.duration, "fps": args.fps,
           "apex_at_s": apex_times, "tolerance_s": TOLERANCE_S, "summary": summary, "rows": rows,
           "machine": {"python": platform.python_version(), "cpu": platform.processor() or platform.machine()},
           "wall_s": round(time.time() - started, 1)}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
