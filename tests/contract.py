"""The error contract as test helpers, shared by the hostile-input probes and the fuzz suite: one stderr line
that is not a traceback, and a folder left as it was (``tree``); ``ProbeServer`` runs commands in forked
processes under a memory limit (``tests/probe_server.py``)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from deixis.body import N_JOINTS
from deixis.motion import MotionClip

TESTS = Path(__file__).parent


def tiny_clip(n: int = 10) -> MotionClip:
    """A still clip: n frames at 30 fps ((n - 1) / 30 s)."""
    return MotionClip(30.0, np.tile([0, 0, 0.89], (n, 1)), np.tile([1.0, 0, 0, 0], (n, 1)), np.zeros((n, N_JOINTS)))


def assert_one_line_error(rc: int, err: str, phrase: str | None = None) -> str:
    assert rc != 0
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and not any(re.match(r"\s+File", line) for line in lines), err
    assert lines[0].startswith("deixis: error: "), err
    if phrase:
        assert phrase in lines[0], lines[0]
    return lines[0]


def tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None for folders): what a refusal must leave as it was."""
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


def src_env() -> dict[str, str]:
    """The environment for a ``deixis`` subprocess that imports this checkout's package."""
    src = str(TESTS.parent / "src")
    return {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}


class ProbeServer:
    """One ``tests/probe_server.py`` process; ``run(argv, cwd)`` forks a child per command."""

    def __init__(self):
        self.proc = subprocess.Popen([sys.executable, str(TESTS / "probe_server.py")], env=src_env(), text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        ready = self.proc.stdout.readline()
        assert json.loads(ready) == {"ready": True}, ready

    def run(self, argv, cwd: Path, memory_bytes: int, timeout_s: float = 60, env: dict | None = None) -> dict:
        request = {"argv": [str(a) for a in argv], "cwd": str(cwd), "memory_bytes": memory_bytes,
                   "timeout_s": timeout_s, "env": env or {}}
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)
