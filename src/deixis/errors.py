"""User-facing errors: one clear message naming what went wrong, where, and how to fix it."""

from __future__ import annotations

from pathlib import Path


class DeixisError(Exception):
    """An error caused by the user's input (a file, a flag, a config). The CLI prints it as one line."""


class FormatError(DeixisError):
    """A file that cannot be read: names the file and the problem."""

    def __init__(self, path: str | Path, problem: str):
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


def short_repr(value: object) -> str:
    """``repr(value)`` cut to a few dozen characters, without building the whole of it first (a 300-byte YAML
    alias chain expands to a value whose full repr is hundreds of megabytes)."""
    import reprlib

    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxstring, r.maxother = 2, 6, 6, 4, 60, 60
    return r.repr(value)


class DeprecatedKeyWarning(FutureWarning):
    """A config key under its old name, read as the new one; the message names the new key. The CLI prints it
    as one ``deixis: warning: ...`` line."""


class GuessWarning(UserWarning):
    """Data read by a guess (a unit, a rate): the message states the guess and the flag that overrides it. The
    CLI prints it as one ``deixis: warning: ...`` line."""
