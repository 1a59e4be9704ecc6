"""Movement references and named selections of them: the index's vocabulary, below both the folder that
stores selections and ``deixis.dataset.selections``, which builds the standard ones (from any
``MovementIndex``, such as the folder's ``Dataset``, so that it need not know the folder)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from deixis.errors import DeixisError
from deixis.motion.clip import Movement, Target

PHASES = ("full", "raise")


@dataclass(frozen=True, order=True)
class MovementRef:
    """One movement of a dataset: the take it lives in and its index in that take's movement list."""

    take: str
    index: int

    @classmethod
    def from_name(cls, name: str) -> "MovementRef":
        """The movement a training record names as ``"take#index"``."""
        take, index = name.rsplit("#", 1)
        return cls(take, int(index))


@dataclass
class Selection:
    """A named, reproducible list of movements and the phase to cut them to ("full" or "raise")."""

    name: str
    refs: list[MovementRef]
    phase: str = "full"
    description: str = ""

    def __post_init__(self) -> None:
        if self.phase not in PHASES:
            raise DeixisError(f"selection {self.name!r}: phase must be one of {PHASES}, got {self.phase!r}")

    def __len__(self) -> int:
        return len(self.refs)

    def to_dict(self) -> dict[str, Any]:
        return {"description": self.description, "phase": self.phase, "movements": [[r.take, r.index] for r in self.refs]}

    @classmethod
    def from_dict(cls, name: str, d: dict[str, Any]) -> "Selection":
        refs = [MovementRef(str(take), int(index)) for take, index in d["movements"]]
        return cls(name, refs, d.get("phase", "full"), d.get("description", ""))


class MovementIndex(Protocol):
    """What building selections reads of a dataset: its movements, each one's take task, annotation and target."""

    def movements(self) -> list[MovementRef]: ...

    def task(self, name: str) -> str: ...

    def movement(self, ref: MovementRef) -> Movement: ...

    def movement_target(self, ref: MovementRef) -> Target: ...
