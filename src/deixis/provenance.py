"""Where a result came from: the software, code revision, machine and command behind a trained policy.

``environment_record()`` collects what can change a number without any change to deixis' inputs: the versions
of deixis, Python, torch, MuJoCo and numpy, the git commit of the source tree (or "unknown" for an installed
package), the CPU model and the SIMD level torch dispatches to (AVX2 and AVX-512 kernels round differently,
so training on another CPU type drifts apart after a few iterations; docs/training.md "Reproducibility").
"""

from __future__ import annotations

import platform
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

UNKNOWN = "unknown"


def package_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return UNKNOWN


def git_commit(start: Path | None = None) -> str:
    """The commit of the git work tree holding this source file ("+dirty" when it has uncommitted changes
    to tracked files), or "unknown" for an installed copy that lives in no work tree."""
    here = Path(start or __file__).resolve().parent
    try:
        def git(*args: str) -> str:
            return subprocess.run(["git", "-C", str(here), *args], capture_output=True, text=True, timeout=10,
                                  check=True).stdout.strip()

        top = Path(git("rev-parse", "--show-toplevel"))
        if not (top / "src" / "deixis").is_dir():  # a git tree that merely contains a site-packages copy
            return UNKNOWN
        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return UNKNOWN
    return commit + ("+dirty" if dirty else "")


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or UNKNOWN


def environment_record() -> dict[str, Any]:
    """Versions, code revision and machine: everything besides the inputs that a number may depend on."""
    import mujoco
    import numpy
    import torch

    return {
        "deixis": package_version("deixis"),
        "git_commit": git_commit(),
        "python": platform.python_version(),
        "torch": str(torch.__version__),  # a str subclass that weights-only loading refuses
        "mujoco": str(mujoco.__version__),
        "numpy": str(numpy.__version__),
        "cpu": cpu_model(),
        "cpu_count": _cpu_count(),
        "torch_cpu_capability": str(torch.backends.cpu.get_cpu_capability()),
        "platform": platform.platform(),
    }


def command_line(argv: list[str] | None = None) -> str:
    """The command as typed: ``deixis train ...`` when run through the CLI."""
    argv = list(sys.argv if argv is None else argv)
    if not argv:
        return UNKNOWN
    program = Path(argv[0]).name
    if program in ("__main__.py", "cli.py", "-m", "-c"):
        program = "deixis"
    return shlex.join([program, *argv[1:]])


def _cpu_count() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
