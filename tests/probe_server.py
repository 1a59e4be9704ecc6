"""Runs ``deixis`` commands for the fuzz suite, each in its own forked process under a memory limit.

Started once (``python tests/probe_server.py``), it imports the CLI and what the commands load (numpy, torch,
MuJoCo) one time, then reads one JSON request a line on stdin -- ``{"argv": [...], "cwd": DIR, "env": {...},
"memory_bytes": N, "timeout_s": S}`` -- forks, and in the child sets ``RLIMIT_AS`` to the memory already mapped
plus ``memory_bytes``, points stdout and stderr at files and runs ``deixis.cli.main(argv)``. It answers one JSON
line: the exit status (``signal`` where the child was killed), stdout, stderr, the child's peak resident memory
(``maxrss_kb``, from ``wait4``) and whether it ran past ``timeout_s``. A fork costs milliseconds where a fresh
interpreter costs seconds, which is what lets a few hundred probes run in CI's two minutes.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import sys
import tempfile
import time


def _mapped_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _child(request: dict, out_path: str, err_path: str) -> None:
    os.chdir(request["cwd"])
    os.environ.update(request.get("env", {}))
    limit = _mapped_bytes() + int(request["memory_bytes"])
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    for fd, path in ((1, out_path), (2, err_path)):
        os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC), fd)
    sys.stdout = os.fdopen(1, "w", buffering=1)
    sys.stderr = os.fdopen(2, "w", buffering=1)
    from deixis import cli

    try:
        rc = cli.main(request["argv"])
    except SystemExit as exit_:  # argparse
        rc = exit_.code if isinstance(exit_.code, int) else 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)


def serve() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    import numpy  # noqa: F401  what nearly every command loads: imported once, shared by every fork
    import torch

    torch.set_num_threads(1)
    import mujoco  # noqa: F401

    from deixis import cli

    cli.build_parser()  # imports every command module
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        request = json.loads(line)
        with tempfile.TemporaryDirectory(prefix="probe-") as tmp:
            out_path, err_path = os.path.join(tmp, "out"), os.path.join(tmp, "err")
            pid = os.fork()
            if pid == 0:
                try:
                    _child(request, out_path, err_path)
                finally:
                    os._exit(99)  # only reached if _child itself failed
            deadline = time.monotonic() + float(request.get("timeout_s", 60))
            timed_out = False
            while True:
                done, status, usage = os.wait4(pid, os.WNOHANG)
                if done:
                    break
                if time.monotonic() > deadline:
                    timed_out = True
                    os.kill(pid, signal.SIGKILL)
                    _, status, usage = os.wait4(pid, 0)
                    break
                time.sleep(0.005)
            reply = {"rc": os.waitstatus_to_exitcode(status), "timed_out": timed_out, "maxrss_kb": usage.ru_maxrss}
            for key, path in (("stdout", out_path), ("stderr", err_path)):
                with open(path, errors="replace") as f:
                    reply[key] = f.read()
        print(json.dumps(reply), flush=True)


if __name__ == "__main__":
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))
    serve()
