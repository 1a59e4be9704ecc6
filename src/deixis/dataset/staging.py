"""Build a whole dataset folder beside its destination and move it into place only when complete, so an
error or Ctrl-C never leaves a half-written dataset behind."""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from pathlib import Path
from typing import Iterator

from deixis.errors import DeixisError
from deixis.fileio import check_writable_folder, locked_folder, make_folder, sigint_deferred


def check_destination(out: str | Path, force: bool = False) -> None:
    """Refuse, before any work, an ``out`` that exists, is not empty and (with ``force``) holds no dataset."""
    out = Path(out).expanduser()
    if out.exists():
        if not out.is_dir():
            raise DeixisError(f"{out} exists and is not a folder")
        if any(out.iterdir()) and not force:
            raise DeixisError(f"{out} exists and is not empty; choose another --out or pass --force to replace it")
        if force and any(out.iterdir()) and not (out / "dataset.json").is_file():
            raise DeixisError(f"{out} is not empty and holds no dataset.json; refusing to replace it even with --force")
    check_writable_folder(out.parent, f"--out {out}")


@contextlib.contextmanager
def staged_folder(out: str | Path, force: bool = False) -> Iterator[Path]:
    """Yield an empty temporary folder; on success it replaces ``out``.

    ``out`` must not exist, or be empty, or (with ``force``) hold a previous dataset that is then replaced.
    """
    out = Path(out).expanduser()
    check_destination(out, force)
    make_folder(out.parent)
    try:
        with sigint_deferred():  # the finally below must know of every folder made
            tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as err:
        raise DeixisError(f"{out}: cannot write in {out.parent} ({err.strerror}); choose a writable location") from None
    try:
        yield tmp
        with sigint_deferred(), locked_folder(out.parent):
            # Checked again under the lock: a second command writing the same folder at the same time must
            # not replace what the first one just put there (unless --force asks for that).
            if not force and out.exists() and (not out.is_dir() or any(out.iterdir())):
                raise DeixisError(f"{out} was written by another command while this one ran; choose another --out "
                                  "or pass --force to replace it")
            check_destination(out, force)
            _move_into_place(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _move_into_place(tmp: Path, out: Path) -> None:
    if out.exists():
        old = out.with_name(f".{out.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        out.rename(old)
        tmp.rename(out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        tmp.rename(out)
