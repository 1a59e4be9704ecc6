"""The default dataset: the synthetic pointing set (seed 0) as shipped with the package, copied into a cache
on first use.

The package ships the generator's output instead of generating it on the user's machine, because the
generator's output depends on the CPU: its Table II fit (SLSQP over a few hundred variables) lands on other
durations when numpy's BLAS kernels round differently (OpenBLAS's Haswell kernels gave other durations from
the first movement on), and every number downstream moves with it. The shipped copy is the same everywhere;
``deixis data synth --seed 0`` regenerates it (bit-identical on the CPU type it was made on, named in its
index). When the package has no shipped copy, or it was made by another generator version, the set is
generated as before.

It sits above both ``deixis.dataset`` and ``deixis.synth`` (the generator writes dataset folders), so that
neither of those imports the other's way.

Location: ``$DEIXIS_DATA`` when set (any dataset folder, e.g. an imported one), else
``~/.cache/deixis/synthetic-v<FORMAT_VERSION>-seed0`` (``$XDG_CACHE_HOME`` is honoured).

The sphere distribution (``deixis.synth``: elevations all around, skewed strokes) is a second built-in
dataset, named ``synthetic:sphere`` wherever a dataset folder is asked for (``--dataset``, a config's
``data.dataset``), shipped and cached the same way (``synthetic-sphere-v<FORMAT_VERSION>-seed0``);
``synthetic:sighting`` is the paper's movements with sighting apexes (the arm line and the eye line agree),
shipped and cached alike. ``synthetic:paper`` names the default explicitly. ``$DEIXIS_DATA`` replaces only the default.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Iterator

from deixis.dataset.folder import FORMAT_VERSION, INDEX_FILE, Dataset

DEFAULT_SEED = 0
#: The built-in datasets' names, and the synthetic distribution each is.
BUILTIN_DATASETS = {"synthetic:paper": "paper", "synthetic:sphere": "sphere", "synthetic:sighting": "sighting"}
_FOLDER_NAMES = {"paper": "synthetic", "sphere": "synthetic-sphere", "sighting": "synthetic-sighting"}


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "deixis"


def default_dataset_path(distribution: str = "paper") -> Path:
    env = os.environ.get("DEIXIS_DATA")
    if env and distribution == "paper":
        return Path(env).expanduser()
    return cache_dir() / f"{_FOLDER_NAMES[distribution]}-v{FORMAT_VERSION}-seed{DEFAULT_SEED}"


def default_dataset(progress: bool = True, distribution: str = "paper") -> Dataset:
    """Open the built-in dataset of ``distribution`` ("paper", the default, or "sphere"), generating the
    synthetic set first if it is not cached yet (or was made by an older generator). A ``$DEIXIS_DATA`` folder
    is only opened, never generated into.
    """
    path = default_dataset_path(distribution)
    if os.environ.get("DEIXIS_DATA") and distribution == "paper":
        return Dataset.open(path)
    with _exclusive(path):  # two commands started together must not both generate into the cache
        return _open_or_generate(path, progress, distribution)


@contextlib.contextmanager
def _exclusive(path: Path) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # no POSIX locks (Windows): generation is still atomic, only maybe done twice
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.parent / f".{path.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def shipped_dataset_path(distribution: str = "paper") -> Path:
    """Where the package keeps its copy of the seed-0 synthetic dataset of ``distribution`` (it may be absent)."""
    from importlib import resources

    name = f"{_FOLDER_NAMES[distribution]}-seed{DEFAULT_SEED}"
    return Path(str(resources.files("deixis").joinpath("shipped", name)))


def _shipped(distribution: str = "paper") -> Dataset | None:
    """The shipped dataset, if the package has one made by this generator version."""
    from deixis.synth.version import DISTRIBUTION_VERSIONS

    path = shipped_dataset_path(distribution)
    if not (path / INDEX_FILE).is_file():
        return None
    ds = Dataset.open(path)
    return ds if ds.info.get("generator_version") == DISTRIBUTION_VERSIONS[distribution] else None


def _open_or_generate(path: Path, progress: bool, distribution: str = "paper") -> Dataset:
    from deixis.synth import generate_dataset
    from deixis.synth.version import DISTRIBUTION_VERSIONS

    version = DISTRIBUTION_VERSIONS[distribution]
    shipped = _shipped(distribution)
    if (path / INDEX_FILE).is_file():
        ds = Dataset.open(path)
        if not ds.synthetic:
            return ds
        if shipped is not None:
            if ds.info.get("shipped") == shipped.info.get("shipped"):
                missing = sorted(set(shipped.selections) - set(ds.selections))
                if not missing:
                    return ds
                reason = f"lacks the shipped copy's selection(s) {', '.join(missing)}; replacing it with it"
            else:
                reason = "not the shipped copy (made by another version or on this machine); replacing it with it"
        elif ds.info.get("generator_version") == version:
            return ds
        else:
            reason = "made by an older generator; regenerating"
    else:
        reason = "copying the shipped copy once" if shipped is not None else "generating it once"

    if progress:
        print(f"deixis: synthetic {'default' if distribution == 'paper' else distribution} dataset {path}: {reason}")
    if shipped is not None:
        return _copy_into_place(shipped.root, path)
    return generate_dataset(path, seed=DEFAULT_SEED, progress=progress, force=path.exists(), distribution=distribution)


def _copy_into_place(source: Path, path: Path) -> Dataset:
    """Copy a dataset folder to ``path`` through a temporary sibling, so that no half copy is ever opened."""
    import shutil
    import tempfile

    path.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        shutil.copytree(source, staging / "copy")
        if path.exists():
            shutil.rmtree(path)
        (staging / "copy").rename(path)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return Dataset.open(path)


def open_dataset(path: str | Path | None, progress: bool = True) -> Dataset:
    """A dataset given by a command-line option (a folder or a ``BUILTIN_DATASETS`` name), or the default one
    when None."""
    if path is None:
        return default_dataset(progress)
    if str(path) in BUILTIN_DATASETS:
        return default_dataset(progress, BUILTIN_DATASETS[str(path)])
    return Dataset.open(path)
