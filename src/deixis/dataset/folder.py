"""A dataset folder: the ``dataset.json`` index (takes, their annotations, named selections) beside
``takes/<name>.npz`` MotionClips, and for synthetic sets a ``ground_truth.json``.

The index is the source of truth for annotations: a take's targets, speech events and movement segments
are read from it, so the analysis can write new segments without rewriting the motion files.
"""

from __future__ import annotations

import copy
import hashlib
import json
import re
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable

from deixis.dataset.refs import PHASES, MovementRef, Selection
from deixis.dataset.selections import standard_selections
from deixis.errors import DeixisError, FormatError
from deixis.fileio import write_text_atomic
from deixis.motion.clip import MotionClip, Movement, SpeechEvent, Target

FORMAT_VERSION = 1
FORMAT_NAME = "deixis-dataset"
INDEX_FILE = "dataset.json"
GROUND_TRUTH_FILE = "ground_truth.json"
TAKES_DIR = "takes"
#: "sphere": single-target movements at generated elevations (the synthetic sphere distribution).
TASKS = ("single", "selection", "point_and_place", "sphere")
_TAKE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


@dataclass
class TakeEntry:
    """What the index records about one take."""

    name: str
    task: str
    fps: float
    n_frames: int
    targets: list[Target] = field(default_factory=list)
    speech: list[SpeechEvent] = field(default_factory=list)
    movements: list[Movement] = field(default_factory=list)
    movement_source: str = "none"
    source: str = ""
    kind: str = "motion"  # "motion": a humanoid MotionClip; "markers": a C3D MarkerTake (not yet fitted)

    @property
    def file(self) -> str:
        return f"{TAKES_DIR}/{self.name}.npz"

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) / self.fps

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "file": self.file,
            "task": self.task,
            "kind": self.kind,
            "fps": self.fps,
            "n_frames": self.n_frames,
            "source": self.source,
            "targets": [t.to_dict() for t in self.targets],
            "speech": [s.to_dict() for s in self.speech],
            "movement_source": self.movement_source,
            "movements": [m.to_dict() for m in self.movements],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "TakeEntry":
        return cls(
            name=str(d["name"]),
            task=str(d["task"]),
            fps=float(d["fps"]),
            n_frames=int(d["n_frames"]),
            targets=[Target.from_dict(t) for t in d.get("targets", [])],
            speech=[SpeechEvent.from_dict(s) for s in d.get("speech", [])],
            movements=[Movement.from_dict(m) for m in d.get("movements", [])],
            movement_source=str(d.get("movement_source", "none")),
            source=str(d.get("source", "")),
            kind=str(d.get("kind", "motion")),
        )


def check_take_name(name: str) -> str:
    if not _TAKE_NAME.match(name):
        raise DeixisError(
            f"take name {name!r} is not usable as a file name: use letters, digits, '_', '-' and '.' "
            "(starting with a letter or digit)"
        )
    return name


class Dataset:
    """A dataset folder opened for reading (and for writing segments and selections back)."""

    def __init__(self, root: Path, index: dict[str, Any], takes: list[TakeEntry], selections: dict[str, Selection]):
        self.root = Path(root)
        self.info: dict[str, Any] = index
        self._takes: dict[str, TakeEntry] = {t.name: t for t in takes}
        self.selections: dict[str, Selection] = selections

    # ----- opening and creating -----------------------------------------------------------------
    @classmethod
    def open(cls, path: str | Path) -> "Dataset":
        root = Path(path).expanduser()
        index_path = root / INDEX_FILE
        if root.exists() and not root.is_dir():
            raise DeixisError(f"{root} is a file, not a dataset folder; give the folder that holds {INDEX_FILE}")
        if not root.is_dir():
            raise DeixisError(f"dataset folder {root} does not exist (make one with `deixis data synth --out {root}` "
                              "or `deixis data import SRC --out DIR`)")
        if not index_path.is_file():
            raise FormatError(index_path, "missing: this folder is not a deixis dataset (no dataset.json index)")
        try:
            index = json.loads(index_path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise FormatError(index_path, f"cannot be read as JSON ({err})") from None
        if not isinstance(index, dict) or index.get("format") != FORMAT_NAME:
            raise FormatError(index_path, f"not a deixis dataset index (expected \"format\": \"{FORMAT_NAME}\")")
        version = index.get("format_version")
        if version != FORMAT_VERSION:
            raise FormatError(index_path, f"dataset format version {version!r} is not supported (this deixis reads "
                              f"version {FORMAT_VERSION}); regenerate or re-import the dataset")
        try:
            takes = [TakeEntry.from_dict(t) for t in index.get("takes", [])]
            selections = {name: Selection.from_dict(name, s) for name, s in index.get("selections", {}).items()}
        except (KeyError, TypeError, ValueError, DeixisError) as err:
            raise FormatError(index_path, f"malformed index entry ({err})") from None
        ds = cls(root, {k: v for k, v in index.items() if k not in ("takes", "selections")}, takes, selections)
        ds._check_selections(index_path)
        return ds

    @classmethod
    def create(cls, path: str | Path, name: str = "", synthetic: bool = False, description: str = "",
               **info: Any) -> "Dataset":
        """A new, empty dataset at ``path`` (the folder may exist but must not hold a dataset yet)."""
        root = Path(path).expanduser()
        if (root / INDEX_FILE).exists():
            raise DeixisError(f"{root} already holds a dataset; choose another folder or remove it first")
        (root / TAKES_DIR).mkdir(parents=True, exist_ok=True)
        index = {"format": FORMAT_NAME, "format_version": FORMAT_VERSION, "name": name or root.name,
                 "synthetic": bool(synthetic), "description": description, **info}
        return cls(root, index, [], {})

    def _check_selections(self, where: Path) -> None:
        for sel in self.selections.values():
            for ref in sel.refs:
                entry = self._takes.get(ref.take)
                if entry is None or not (0 <= ref.index < len(entry.movements)):
                    raise FormatError(where, f"selection {sel.name!r} names movement {ref.take}[{ref.index}], "
                                      "which the index does not hold")

    # ----- takes --------------------------------------------------------------------------------
    @property
    def synthetic(self) -> bool:
        return bool(self.info.get("synthetic", False))

    @property
    def name(self) -> str:
        return str(self.info.get("name", self.root.name))

    def take_names(self, task: str | None = None) -> list[str]:
        return [n for n, t in self._takes.items() if task is None or t.task == task]

    def take_entry(self, name: str) -> TakeEntry:
        try:
            return self._takes[name]
        except KeyError:
            raise DeixisError(f"dataset {self.root} has no take {name!r}") from None

    def task(self, name: str) -> str:
        return self.take_entry(name).task

    def load_take(self, name: str) -> MotionClip:
        """The take's motion with the index's targets, speech and movement segments attached."""
        from deixis.motion.npz import read_npz

        entry = self.take_entry(name)
        path = self.root / entry.file
        if entry.kind == "markers":
            raise DeixisError(f"take {name!r} holds C3D markers, not humanoid motion; read them with "
                              "Dataset.load_markers (fitting the humanoid to markers is a separate step)")
        if not path.is_file():
            raise FormatError(path, f"take {name!r} is listed in {INDEX_FILE} but its motion file is missing")
        clip = read_npz(path)
        if not isinstance(clip, MotionClip):
            raise FormatError(path, f"take {name!r} holds {type(clip).__name__}, not a humanoid MotionClip; "
                              "retarget marker takes before adding them to a dataset")
        return replace(clip, targets=copy.deepcopy(entry.targets), speech=list(entry.speech),
                       movements=list(entry.movements), source=clip.source or entry.source,
                       meta={**clip.meta, "take": name, "task": entry.task})

    def add_take(self, name: str, clip: MotionClip, task: str, movement_source: str = "none") -> TakeEntry:
        """Write a take's motion file and record it (with the clip's annotations) in the index."""
        from deixis.motion.npz import write_npz

        check_take_name(name)
        if task not in TASKS:
            raise DeixisError(f"take {name!r}: task must be one of {TASKS}, got {task!r}")
        if name in self._takes:
            raise DeixisError(f"dataset already has a take named {name!r}")
        ids = [t.id for t in clip.targets]
        if len(set(ids)) != len(ids):
            raise DeixisError(f"take {name!r} has duplicate target ids: {sorted({i for i in ids if ids.count(i) > 1})}")
        entry = TakeEntry(name, task, float(clip.fps), clip.n_frames, copy.deepcopy(clip.targets), list(clip.speech),
                          list(clip.movements), movement_source if clip.movements else "none", clip.source)
        self._check_movements(entry, entry.movements)
        path = self.root / entry.file
        path.parent.mkdir(parents=True, exist_ok=True)
        write_npz(clip, path)
        self._takes[name] = entry
        return entry

    def add_markers(self, name: str, take, targets: list[Target], speech: list[SpeechEvent],
                    task: str = "single") -> TakeEntry:
        """Store a C3D MarkerTake (marker trajectories) with its targets and speech."""
        from deixis.motion.npz import write_npz

        check_take_name(name)
        if name in self._takes:
            raise DeixisError(f"dataset already has a take named {name!r}")
        entry = TakeEntry(name, task, float(take.rate), take.n_frames, copy.deepcopy(targets), list(speech), [],
                          "none", take.source, kind="markers")
        write_npz(take, self.root / entry.file)
        self._takes[name] = entry
        return entry

    def load_markers(self, name: str):
        """The MarkerTake of a C3D take."""
        from deixis.motion.npz import read_npz

        return read_npz(self.root / self.take_entry(name).file)

    # ----- movements ----------------------------------------------------------------------------
    def movements(self, selection: str | None = None) -> list[MovementRef]:
        if selection is None:
            return [MovementRef(n, i) for n, t in self._takes.items() for i in range(len(t.movements))]
        return list(self.selection(selection).refs)

    def selection(self, name: str) -> Selection:
        try:
            return self.selections[name]
        except KeyError:
            known = ", ".join(sorted(self.selections)) or "none"
            raise DeixisError(f"dataset {self.root} has no selection {name!r} (it has: {known})") from None

    def movement(self, ref: MovementRef) -> Movement:
        entry = self.take_entry(ref.take)
        if not (0 <= ref.index < len(entry.movements)):
            raise DeixisError(f"take {ref.take!r} has {len(entry.movements)} movements; there is no movement {ref.index}")
        return entry.movements[ref.index]

    def movement_target(self, ref: MovementRef) -> Target:
        move = self.movement(ref)
        entry = self.take_entry(ref.take)
        target = next((t for t in entry.targets if t.id == move.target_id), None)
        if target is None:
            raise DeixisError(f"movement {ref.take}[{ref.index}] names target {move.target_id!r}, which take "
                              f"{ref.take!r} does not have")
        return target

    def movement_clip(self, ref: MovementRef, phase: str = "full", pad: float = 0.25,
                      take: MotionClip | None = None) -> MotionClip:
        """One movement cut from its take (``pad`` s of rest either side; "raise" ends ``pad`` s after the apex).

        The clip starts at t=0 and carries exactly this movement and its target. For "raise" the movement's
        hold_end and end are clamped to the clip's end. Pass ``take`` to reuse an already loaded take.
        """
        if phase not in PHASES:
            raise DeixisError(f"phase must be one of {PHASES}, got {phase!r}")
        move = self.movement(ref)
        target = self.movement_target(ref)
        clip = take if take is not None else self.load_take(ref.take)
        t_end = move.end if phase == "full" else move.rise_end
        t0 = max(0.0, move.start - pad)
        t1 = min(clip.duration, t_end + pad)
        cut = clip.slice(t0, t1)
        shift = cut.meta["sliced_from"][0]
        m = move.shifted(-shift)
        if phase == "raise":
            m = replace(m, hold_end=min(m.hold_end, cut.duration), end=min(m.end, cut.duration))
        onset = None if target.onset is None else target.onset - shift
        return replace(cut, movements=[m], targets=[Target(target.id, target.position.copy(), onset)],
                       meta={**cut.meta, "take": ref.take, "movement_index": ref.index, "phase": phase,
                             "task": self.task(ref.take)})

    def selection_clips(self, name: str) -> list[MotionClip]:
        """The movement clips of a selection, each cut to the selection's phase (takes loaded once)."""
        sel = self.selection(name)
        cache: dict[str, MotionClip] = {}
        clips = []
        for ref in sel.refs:
            if ref.take not in cache:
                cache[ref.take] = self.load_take(ref.take)
            clips.append(self.movement_clip(ref, sel.phase, take=cache[ref.take]))
        return clips

    def _check_movements(self, entry: TakeEntry, movements: Iterable[Movement]) -> None:
        ids = {t.id for t in entry.targets}
        for m in movements:
            if m.target_id is not None and m.target_id not in ids:
                raise DeixisError(f"take {entry.name!r}: movement names target {m.target_id!r}, which the take "
                                  f"does not have (it has {sorted(ids)})")
            if m.start < -1e-9 or m.end > entry.duration + 1e-6:
                raise DeixisError(f"take {entry.name!r}: movement [{m.start:.3f}, {m.end:.3f}] s lies outside the "
                                  f"take (0 to {entry.duration:.3f} s)")

    def set_movements(self, take: str, movements: list[Movement], source: str = "segmentation") -> None:
        """Replace a take's movement segments (call ``save()`` to write the index).

        Selections that name this take's movements are carried over by target id: a selected movement is
        mapped to the new movement with the same target whose start is nearest; one with no match is dropped.
        """
        entry = self.take_entry(take)
        new = sorted(movements, key=lambda m: m.start)
        self._check_movements(entry, new)
        old = entry.movements
        for sel in self.selections.values():
            refs = []
            for ref in sel.refs:
                if ref.take != take:
                    refs.append(ref)
                    continue
                was = old[ref.index]
                same = [i for i, m in enumerate(new) if m.target_id == was.target_id and m.hand == was.hand]
                same = same or [i for i, m in enumerate(new) if m.target_id == was.target_id]
                if same:
                    refs.append(MovementRef(take, min(same, key=lambda i: abs(new[i].start - was.start))))
            sel.refs = list(dict.fromkeys(refs))
        entry.movements = new
        entry.movement_source = source

    def set_selection(self, name: str, refs: list[MovementRef], phase: str = "full", description: str = "") -> None:
        for ref in refs:
            self.movement(ref)
        self.selections[name] = Selection(name, list(refs), phase, description)

    def make_standard_selections(self, seed: int = 0) -> None:
        """(Re)build train/test/front/dm*/amp_fr and the task and hand selections from the current movements."""
        self.selections.update(standard_selections(self, seed))

    # ----- ground truth and saving --------------------------------------------------------------
    def ground_truth(self) -> dict[str, Any] | None:
        """The generator's true movement parameters (synthetic sets only), else None."""
        path = self.root / GROUND_TRUTH_FILE
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise FormatError(path, f"cannot be read as JSON ({err})") from None

    def write_ground_truth(self, data: dict[str, Any]) -> None:
        write_text_atomic(self.root / GROUND_TRUTH_FILE, json.dumps(data, indent=1) + "\n")

    def content_hash(self) -> str:
        """SHA-256 of the takes: the index's take entries and annotations (canonical JSON) and every take's arrays,
        so that two folders with the same hash hold the same data whatever their paths or file times. Selections
        are left out (rebuilding them changes no data); a training record lists its movements instead."""
        takes = [t.to_dict() for t in self._takes.values()]
        digest = hashlib.sha256(json.dumps(takes, sort_keys=True).encode())
        for entry in self._takes.values():
            digest.update(entry.file.encode())
            path = self.root / entry.file
            try:  # the arrays, not the zip's bytes: npz members carry their write time
                with zipfile.ZipFile(path) as zf:
                    for member in sorted(zf.namelist()):
                        digest.update(member.encode())
                        digest.update(zf.read(member))
            except (OSError, zipfile.BadZipFile) as err:
                raise FormatError(path, f"take {entry.name!r} cannot be read for the dataset's hash ({err})") from None
        return "sha256:" + digest.hexdigest()

    def index_dict(self) -> dict[str, Any]:
        return {**self.info, "takes": [t.to_dict() for t in self._takes.values()],
                "selections": {n: s.to_dict() for n, s in self.selections.items()}}

    def save(self) -> None:
        """Write ``dataset.json`` atomically."""
        write_text_atomic(self.root / INDEX_FILE, json.dumps(self.index_dict(), indent=1) + "\n")

    def __repr__(self) -> str:
        n_moves = sum(len(t.movements) for t in self._takes.values())
        return f"Dataset({str(self.root)!r}, {len(self._takes)} takes, {n_moves} movements)"
