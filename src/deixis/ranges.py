"""Valid values of configuration fields: the ``RANGES`` table each config dataclass keeps beside its fields
(``SimConfig``, ``PPOConfig``, ``AMPConfig``, ``TrainConfig``), and the check that applies it.

Every numeric field must be a real number (not a string, not a boolean), finite (no NaN, no infinity) and in
its range; an ``int`` field must be a whole number. ``None`` passes only where ``optional`` says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from deixis.errors import DeixisError, short_repr


@dataclass(frozen=True)
class Range:
    """``low <= value <= high`` (``<`` where ``low_open`` / ``high_open``); a bound of None is unbounded."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    optional: bool = False  # None allowed (e.g. "not set")

    def contains(self, v: float) -> bool:
        if self.low is not None and (v <= self.low if self.low_open else v < self.low):
            return False
        if self.high is not None and (v >= self.high if self.high_open else v > self.high):
            return False
        return True

    def describe(self) -> str:
        kind = "a whole number" if self.integer else "a finite number"
        if self.low is not None and self.high is not None:
            text = f"{kind} in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}"
        elif self.low is not None:
            text = f"{kind} {'>' if self.low_open else '>='} {self.low:g}"
        elif self.high is not None:
            text = f"{kind} {'<' if self.high_open else '<='} {self.high:g}"
        else:
            text = kind
        return text + (" or null" if self.optional else "")


def positive(**kw: Any) -> Range:
    return Range(0.0, low_open=True, **kw)


def non_negative(**kw: Any) -> Range:
    return Range(0.0, **kw)


def at_least(n: int, **kw: Any) -> Range:
    return Range(float(n), integer=True, **kw)


def fraction(**kw: Any) -> Range:
    """A probability or share: [0, 1]."""
    return Range(0.0, 1.0, **kw)


def discount(**kw: Any) -> Range:
    """A discount factor (gamma, GAE lambda): (0, 1]."""
    return Range(0.0, 1.0, low_open=True, **kw)


def check_value(name: str, value: Any, spec: Range) -> None:
    """Refuse ``value`` for field ``name`` unless it is a number of the right kind in ``spec``."""
    if value is None and spec.optional:
        return
    want = spec.describe()
    if isinstance(value, str):
        raise DeixisError(f"{name} must be {want}, got the text {short_repr(value)} (write numbers without quotes; "
                          "NaN and infinity are not allowed)")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DeixisError(f"{name} must be {want}, got {short_repr(value)}")
    if not math.isfinite(value):
        raise DeixisError(f"{name} must be {want}, got {short_repr(value)}")
    if spec.integer and not float(value).is_integer():
        raise DeixisError(f"{name} must be {want}, got {short_repr(value)}")
    if not spec.contains(value):
        raise DeixisError(f"{name} must be {want}, got {short_repr(value)}")


def check_ranges(config: Any, ranges: dict[str, Range], section: str) -> None:
    """Check every field of ``config`` named in ``ranges``; messages name ``section.field``."""
    for name, spec in ranges.items():
        check_value(f"{section}.{name}", getattr(config, name), spec)


def check_choice(name: str, value: Any, allowed: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in allowed:
        raise DeixisError(f"{name} must be one of {', '.join(allowed)}, got {short_repr(value)}")


def check_layers(name: str, value: Any) -> None:
    """Hidden-layer sizes: a non-empty list of whole numbers >= 1."""
    if (not isinstance(value, (list, tuple)) or not value
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in value)):
        raise DeixisError(f"{name} must be a non-empty list of layer sizes (whole numbers >= 1), got {short_repr(value)}")
