"""Hard limits on the sizes that a flag, a config or a file implies (targets, frames, environments, network
parameters, samples), checked before anything of that size is allocated, so that a typo or a hostile file is a
one-line refusal instead of the kernel's out-of-memory kill. Each limit is far above what the project's own
work needs and can be raised on purpose with its environment variable (``DEIXIS_MAX_FRAMES=2000000``)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from deixis.errors import DeixisError


#: Seeds are stored as unsigned 32-bit numbers (numpy, torch and MuJoCo all take them).
MAX_SEED = 2**32 - 1


@dataclass(frozen=True)
class Limit:
    default: int
    env: str
    why: str  # what the default keeps a laptop within


LIMITS = {
    # A sweep or referential target costs a rollout and about 0.4 MB of records: 5,000 are ~2 GB and minutes.
    "targets": Limit(5_000, "DEIXIS_MAX_TARGETS", "about 2 GB and an hour of rollouts"),
    # A motion frame costs about 6 kB all told (qpos, markers, the analysis curves of generate: 160,000 frames
    # took 1.26 GB there): 100,000 are ~0.6 GB, 14 minutes at 120 Hz.
    "frames": Limit(100_000, "DEIXIS_MAX_FRAMES", "about 0.6 GB; 14 minutes at 120 Hz"),
    # Each simulated environment holds a MuJoCo model and data (~0.5 MB) and its share of the rollout buffer.
    "environments": Limit(4_096, "DEIXIS_MAX_ENVS", "about 2 GB of simulation state"),
    # Parameters of one network: float32 weights plus Adam's two moments are 12 bytes each.
    "network parameters": Limit(50_000_000, "DEIXIS_MAX_PARAMETERS", "about 600 MB with the optimiser's state"),
    # Rendered frames are held until encoded: 3 bytes a pixel; 10^9 pixels are 30 s at 1280x720.
    "video pixels": Limit(1_000_000_000, "DEIXIS_MAX_PIXELS", "about 3 GB of frames held for encoding"),
    # Samples of one rollout (envs x steps) or one batch, each an observation and its bookkeeping (~2 kB).
    "samples": Limit(1_000_000, "DEIXIS_MAX_SAMPLES", "about 2 GB of rollout buffer"),
}


def limit(kind: str) -> int:
    """The limit in force for ``kind``: its environment variable if set (a whole number), else the default."""
    spec = LIMITS[kind]
    text = os.environ.get(spec.env, "").strip()
    if not text:
        return spec.default
    try:
        value = int(text)
    except ValueError:
        raise DeixisError(f"{spec.env}={text!r} must be a whole number (the most {kind} allowed)") from None
    if value < 1:
        raise DeixisError(f"{spec.env}={text!r} must be at least 1")
    return value


def check_size(kind: str, n: float, what: str) -> int:
    """Refuse ``n`` of ``kind`` (e.g. 3,240,000 targets) beyond the limit, naming ``what`` asked for them (a
    flag, a config key, a file) and how to go beyond it on purpose. Returns ``n`` as an int."""
    spec = LIMITS[kind]
    most = limit(kind)
    if not math.isfinite(n) or n > most:
        shown = f"{n:,.0f}" if math.isfinite(n) else str(n)
        raise DeixisError(f"{what} implies {shown} {kind}, over the limit of {most:,} ({spec.why}); ask for fewer, "
                          f"or set {spec.env}={shown.replace(',', '') if math.isfinite(n) else 'N'} to go beyond it "
                          "on purpose")
    return int(n)


def check_frames(duration: float, fps: float, what: str) -> int:
    """The frames of ``duration`` seconds sampled at ``fps`` (first and last included), refused beyond the limit;
    ``what`` names the file or flag that asked for them."""
    n = math.floor(duration * fps + 1e-9) + 1 if math.isfinite(duration * fps) else math.inf
    return check_size("frames", n, f"{what} ({duration:.6g} s at {fps:g} fps)")
