"""Load and save motion files by extension: ``.npz`` (native), ``.bvh``, ``.txt``/``.json`` (DeepMimic) and
``.c3d`` (markers). The one place that maps extensions to readers and writers."""

from __future__ import annotations

import importlib
import zipfile
import zlib
from pathlib import Path
from typing import Any, Callable

from deixis.errors import DeixisError, FormatError
from deixis.fileio import atomic_path
from deixis.motion.c3d import MarkerTake
from deixis.motion.clip import MotionClip

#: Extension -> (format name, what it holds).
FORMATS = {
    ".npz": ("deixis npz", "motion clip or marker take"),
    ".bvh": ("BVH", "motion clip"),
    ".txt": ("DeepMimic motion", "motion clip"),
    ".json": ("DeepMimic motion", "motion clip"),
    ".c3d": ("C3D", "marker take"),
}


def supported() -> str:
    return ", ".join(FORMATS)


def format_of(path: str | Path) -> str:
    """The format name for a path's extension; unknown extensions are a user error listing the known ones."""
    ext = Path(path).suffix.lower()
    if ext not in FORMATS:
        raise DeixisError(f"{path}: unknown file extension {ext or '(none)'!r}; supported: {supported()}")
    return FORMATS[ext][0]


def _bvh():
    # Imported on demand: BVH retargeting pulls in mink and its QP solver.
    return importlib.import_module("deixis.motion.bvh")


def _reader(ext: str) -> Callable[[Path], MotionClip | MarkerTake]:
    if ext == ".npz":
        from deixis.motion.npz import read_npz

        return read_npz
    if ext == ".bvh":
        return _bvh().read_bvh
    if ext in (".txt", ".json"):
        from deixis.motion.deepmimic import read_deepmimic

        return read_deepmimic
    from deixis.motion.c3d import read_c3d

    return read_c3d


def load(path: str | Path, **bvh_options: Any) -> MotionClip | MarkerTake:
    """Read any supported file; every way a file can be unreadable becomes a FormatError naming it.
    ``bvh_options`` (joint_map, unit, up, fps) go to ``read_bvh``; other formats refuse them."""
    path = Path(path)
    name = format_of(path)
    if bvh_options and path.suffix.lower() != ".bvh":
        raise DeixisError(f"{path}: {', '.join('--' + k.replace('_', '-') for k in bvh_options)} apply to BVH files "
                          f"only, and this is {name}")
    if not path.exists():
        raise FormatError(path, "no such file")
    if not path.is_file():
        raise FormatError(path, "not a regular file")
    reader = _reader(path.suffix.lower())
    try:
        return reader(path, **bvh_options)
    except DeixisError:
        raise
    # Readers check what they can name; this net turns anything else a damaged file provokes into one line.
    except (OSError, EOFError, ValueError, KeyError, IndexError, TypeError, AttributeError, RuntimeError,
            zipfile.BadZipFile, zlib.error) as err:
        raise FormatError(path, f"cannot read as {name} ({type(err).__name__}: {err})") from None


def _writer(ext: str, obj: MotionClip | MarkerTake) -> Callable:
    if isinstance(obj, MarkerTake) and ext not in (".c3d", ".npz"):
        raise DeixisError(f"a marker take can be written as .c3d or .npz, not {ext} "
                          "(fitting the humanoid to markers is a separate step)")
    if isinstance(obj, MotionClip) and ext == ".c3d":
        raise DeixisError("a motion clip cannot be written as .c3d (C3D holds marker trajectories); "
                          "use .npz, .bvh or .txt")
    if ext == ".npz":
        from deixis.motion.npz import write_npz

        return write_npz
    if ext == ".bvh":
        return _bvh().write_bvh
    if ext in (".txt", ".json"):
        from deixis.motion.deepmimic import write_deepmimic

        return write_deepmimic
    from deixis.motion.c3d import write_c3d

    return write_c3d


def save(obj: MotionClip | MarkerTake, path: str | Path) -> None:
    """Write ``obj`` in the format of ``path``'s extension; on any error no file is left at ``path``."""
    path = Path(path)
    format_of(path)
    writer = _writer(path.suffix.lower(), obj)
    try:
        with atomic_path(path) as tmp:
            writer(obj, tmp)
    except FormatError:
        raise
    except DeixisError as err:
        raise DeixisError(f"{path}: cannot write: {err}") from None
