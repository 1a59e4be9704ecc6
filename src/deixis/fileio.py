"""Atomic file output: write to a temporary name beside the target, rename when complete (a set of files all
together, or none); the checks that refuse an output (it exists, or cannot be written there) before any
expensive work, and the lock that makes a second command writing the same output refuse rather than silently
win; and CSV input that accepts a byte-order mark and turns an unreadable file into one line."""

from __future__ import annotations

import contextlib
import csv
import os
import signal
import tempfile
import threading
from pathlib import Path
from typing import Iterator, Sequence

from deixis.errors import DeixisError, FormatError, short_repr


@contextlib.contextmanager
def csv_reader(path: str | Path) -> Iterator:
    """A ``csv.reader`` over ``path`` (UTF-8, a byte-order mark such as Excel's "CSV UTF-8" accepted); a file that
    cannot be opened, decoded or parsed, while reading it, becomes a one-line ``FormatError``."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            yield csv.reader(f)
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise FormatError(path, f"cannot be read as CSV ({err})") from None


def _os_reason(err: OSError) -> str:
    return err.strerror or str(err) or type(err).__name__


def make_folder(path: str | Path, what: str | None = None) -> Path:
    """``mkdir -p path``, an OSError turned into one line naming the folder and the OS reason."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise DeixisError(f"{what or path}: {_nearest_file(path)} is a file, not a folder; choose another location") from None
    except OSError as err:
        raise DeixisError(f"{what or path}: cannot create the folder ({_os_reason(err)}); choose a writable location") from None
    return path


def _nearest_file(path: Path) -> Path:
    for p in (path, *path.parents):
        if p.exists():
            return p
    return path


#: Outputs checked as new (``check_output_file`` without ``force``, ``claim_new``): when they are moved into place
#: they must still not exist, or another command wrote them meanwhile and this one refuses rather than replace it.
_NEW_OUTPUTS: set[Path] = set()


def claim_new(paths: Sequence[str | Path]) -> None:
    """Record that ``paths`` did not exist when checked: committing one that exists by then is refused."""
    _NEW_OUTPUTS.update(Path(p).absolute() for p in paths)


@contextlib.contextmanager
def locked_folder(folder: str | Path) -> Iterator[None]:
    """An exclusive ``flock`` on ``folder`` itself, the lock every output is moved into place under (nothing is
    left behind; a no-op without POSIX locks)."""
    try:
        import fcntl

        fd = os.open(folder, os.O_RDONLY)
    except (ImportError, OSError):
        yield
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


@contextlib.contextmanager
def sigint_deferred() -> Iterator[None]:
    """Hold a Ctrl-C until the block ends (a few renames): a set of outputs is moved in whole, never half."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list = []
    previous = signal.signal(signal.SIGINT, lambda *a: caught.append(a))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            raise KeyboardInterrupt


@contextlib.contextmanager
def atomic_paths(paths: Sequence[str | Path]) -> Iterator[list[Path]]:
    """Yield one temporary path per output (same suffix, beside it); move them all onto ``paths`` only when the
    block succeeds, under the lock of their folders and with Ctrl-C held for those few renames.

    A failure (or Ctrl-C) leaves no partial file behind and every existing output untouched: a set of outputs
    (a video and its strip, a sweep's JSON and figure, a graph and its sidecar) is replaced whole or not at all.
    An output claimed new (``claim_new``) that another command wrote meanwhile is refused, not replaced.
    """
    paths = [Path(p) for p in paths]
    tmps: list[Path] = []
    try:
        for path in paths:
            make_folder(path.parent, str(path))
            with sigint_deferred():  # a temporary made is a temporary recorded, to be removed
                try:
                    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix="".join(path.suffixes) or ".tmp",
                                               dir=path.parent)
                except OSError as err:
                    raise DeixisError(f"{path}: cannot write there ({_os_reason(err)}); choose a writable "
                                      "location") from None
                os.close(fd)
                tmps.append(Path(tmp))
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual permissions
        yield list(tmps)
        with contextlib.ExitStack() as stack:
            stack.enter_context(sigint_deferred())
            for folder in sorted({p.parent.absolute() for p in paths}):
                stack.enter_context(locked_folder(folder))
            taken = [p for p in paths if p.absolute() in _NEW_OUTPUTS and (p.exists() or p.is_symlink())]
            if taken:
                raise DeixisError(f"{taken[0]} was written by another command while this one ran; choose another "
                                  "name or pass --force to replace it")
            for tmp, path in zip(tmps, paths):
                os.replace(tmp, path)
                _NEW_OUTPUTS.discard(path.absolute())
    except OSError as err:
        raise DeixisError(f"{paths[0] if paths else '?'}: cannot write ({_os_reason(err)})") from None
    finally:
        with sigint_deferred():
            for tmp in tmps:
                if tmp.exists():
                    tmp.unlink()


@contextlib.contextmanager
def staged_files(folder: str | Path) -> Iterator[Path]:
    """Yield an empty hidden folder inside ``folder`` to write a set of outputs into (files that may be read
    back and appended to while the set is made); when the block succeeds, move every file of it into
    ``folder`` together (``atomic_paths``: under the lock, Ctrl-C held), replacing files of those names and
    leaving others. A failure or Ctrl-C leaves ``folder`` as it was."""
    folder = make_folder(folder)
    with sigint_deferred():
        try:
            stage = Path(tempfile.mkdtemp(prefix=".stage.", dir=folder))
        except OSError as err:
            raise DeixisError(f"{folder}: cannot write in it ({_os_reason(err)}); choose a writable location") from None
    try:
        yield stage
        files = sorted(p for p in stage.rglob("*") if p.is_file() and not p.name.startswith("."))
        with atomic_paths([folder / p.relative_to(stage) for p in files]) as tmps:
            for staged, tmp in zip(files, tmps):
                os.replace(staged, tmp)
    finally:
        with sigint_deferred():
            import shutil

            shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path with the same suffix as ``path``; move it onto ``path`` only on success.

    A failure (or Ctrl-C) leaves no partial file behind, and an existing file at ``path`` untouched. A location
    that cannot be written raises a DeixisError naming ``path`` and the OS reason.
    """
    with atomic_paths([path]) as (tmp,):
        yield tmp


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def check_writable_folder(folder: str | Path, what: str) -> None:
    """Refuse, before any work, a folder that cannot be created or written in: create it (and its missing
    parents) if need be, write and delete a probe file, then remove what was created. ``what`` names the output
    in the message (e.g. ``--out video.mp4``)."""
    folder = Path(folder)
    missing = [p for p in (folder, *folder.parents) if not p.exists()]
    if folder.exists() and not folder.is_dir():
        raise DeixisError(f"{what}: {folder} is a file, not a folder; choose another location")
    try:
        make_folder(folder, what)
        fd, probe = tempfile.mkstemp(prefix=".deixis-probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise DeixisError(f"{what}: cannot write in {folder} ({_os_reason(err)}); choose a writable location") from None
    finally:
        for p in missing:  # deepest first
            with contextlib.suppress(OSError):
                p.rmdir()


#: Figure formats the figure writers (matplotlib) are asked for, by extension.
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def check_figure_name(path: str | Path, flag: str = "--out") -> Path:
    """Refuse, before any work, a figure file name whose extension is not one of ``FIGURE_SUFFIXES``."""
    path = Path(path)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        found = f"extension {path.suffix!r}" if path.suffix else "no extension"
        raise DeixisError(f"{flag} {path}: unsupported image format ({found}); use one of {', '.join(FIGURE_SUFFIXES)}")
    return path


def check_output_file(path: str | Path, force: bool = False, flag: str | None = None) -> Path:
    """Refuse, before any work, an output file that exists (unless ``force``), is a folder, or cannot be written.
    ``flag`` is the option that named it (``--out``), for the message."""
    path = Path(path)
    what = f"{flag} {path}" if flag else str(path)
    if path.is_dir():
        raise DeixisError(f"{what} is a folder; give a file name")
    if path.exists() and not force:
        raise DeixisError(f"{what} exists; choose another name or pass --force to replace it")
    check_writable_folder(path.parent, what)
    if force:
        _NEW_OUTPUTS.discard(path.absolute())
    else:
        claim_new([path])
    return path


def load_yaml(text: str):
    """``yaml.safe_load``, except that a key given twice in one mapping is an error (YAML says keys are unique;
    PyYAML would silently keep the last). Errors are ``yaml.YAMLError`` with the line of the second key."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        pass

    def mapping(loader, node, deep=False):
        seen: dict = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = loader.construct_object(key_node, deep=True)
            try:
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {short_repr(key)} (first on line {seen[key] + 1}); give each key "
                        "once", key_node.start_mark)
                seen[key] = key_node.start_mark.line
            except TypeError:  # an unhashable key: construct_mapping refuses it
                continue
        return loader.construct_mapping(node, deep)

    UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return yaml.load(text, Loader=UniqueKeyLoader)


def yaml_problem(err: Exception) -> str:
    """A YAML error in one line: where (line, column) and what."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or (str(err).splitlines() or [type(err).__name__])[0]
    context = getattr(err, "context", None)
    text = f"not valid YAML: {problem}" + (f" ({context})" if context else "")
    if mark is not None:
        text = f"line {mark.line + 1}, column {mark.column + 1}: {text}"
    return " ".join(text.split()) + "; correct the file there"
