"""Build a dataset folder from recordings: BVH (or native npz) motion takes, C3D and CSV marker takes, a
targets CSV and optional transcript CSVs.

targets CSV (``targets.csv``): columns ``take,target_id,x,y,z[,onset]``; metres in the actor frame (x forward,
y left, z up), or, for a folder of marker CSVs, in their lab frame and units (converted like the markers);
onset in seconds from the take's start. Other ``*.csv`` files: a marker CSV when its header has coordinate
columns (``NAME.X/.Y/.Z``...) or it is an OptiTrack Motive or Vicon Nexus export (``deixis.motion.csv_markers``),
else a transcript with columns ``take,word,start,end`` (seconds). A take's name is its file name without the
extension.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from deixis.dataset.folder import Dataset, check_take_name
from deixis.dataset.staging import check_destination, staged_folder
from deixis.errors import DeixisError, FormatError
from deixis.fileio import csv_reader
from deixis.motion.clip import MotionClip, SpeechEvent, Target
from deixis.motion.csv_markers import guess_unit

MOTION_EXTENSIONS = (".bvh", ".c3d", ".npz")
TARGET_COLUMNS = ("take", "target_id", "x", "y", "z")
TRANSCRIPT_COLUMNS = ("take", "word", "start", "end")
#: A coordinate beyond this (m) is taken for millimetres or centimetres.
MAX_TARGET_DISTANCE = 20.0
#: A target this far below the floor (m) is a wrong up axis, not a calibration's noise.
FLOOR_TOLERANCE_M = 0.05


def _rows(path: Path, required: tuple[str, ...], optional: tuple[str, ...]) -> list[tuple[int, dict[str, str]]]:
    """The rows of a CSV file as (line number, {column: value}); a UTF-8 byte-order mark (Excel's "CSV UTF-8")
    is accepted. A duplicated or unknown column, a missing one, or a row longer than the header is refused."""
    expected = f"expected {','.join(required)}" + (f"[,{','.join(optional)}]" if optional else "")
    with csv_reader(path) as reader:
        raw = next(reader, None)
        header = [h.strip() for h in (raw or [])]
        twice = sorted({h for h in header if header.count(h) > 1})
        if twice:
            raise FormatError(path, f"line 1: column(s) {', '.join(twice)} appear more than once ({expected})")
        unknown = [h for h in header if h not in required + optional]
        missing = [h for h in required if h not in header]
        if unknown or missing:
            problem = []
            if unknown:
                problem.append(f"unknown column(s) {', '.join(unknown)}")
            if missing:
                problem.append(f"missing column(s) {', '.join(missing)}")
            raise FormatError(path, "; ".join(problem) + f" ({expected})")
        rows = []
        for values in reader:
            if not any(v.strip() for v in values):
                continue  # a blank line
            if len(values) > len(header):
                raise FormatError(path, f"line {reader.line_num}: {len(values)} values but the header has "
                                        f"{len(header)} columns ({','.join(header)}); remove the extra values")
            short = [key for key in header[len(values):] if key in required]
            if short:
                raise FormatError(path, f"line {reader.line_num}: {len(values)} values but the header has "
                                        f"{len(header)} columns; the row lacks {', '.join(short)}")
            row = {key: "" for key in header}  # a short row's optional cells are empty
            row.update({key: v.strip() for key, v in zip(header, values)})
            rows.append((reader.line_num, row))
        return rows


def _number(path: Path, line: int, row: dict[str, str], key: str) -> float:
    try:
        value = float(row[key])
    except ValueError:
        raise FormatError(path, f"line {line}: {key} {row[key]!r} is not a number") from None
    if not np.isfinite(value):
        raise FormatError(path, f"line {line}: {key} is not finite")
    return value


def _read_targets(path: Path, lab: tuple[np.ndarray, float | None] | None = None) -> dict[str, list[tuple[int, Target]]]:
    """The targets per take, each with its line in the file. ``lab`` = (matrix, metres per unit or None to
    detect): the positions are in the lab frame and units of the marker takes, and are mapped to ours."""
    out: dict[str, list[tuple[int, Target]]] = {}
    rows = _rows(path, TARGET_COLUMNS, ("onset",))
    scale = 1.0
    if lab is not None:
        raw = [abs(_number(path, line, row, k)) for line, row in rows for k in ("x", "y", "z")]
        scale = lab[1] if lab[1] is not None else guess_unit(np.array(raw), path)[0]
    for line, row in rows:
        take, tid = row["take"], row["target_id"]
        if not take or not tid:
            raise FormatError(path, f"line {line}: take and target_id must not be empty")
        p = np.array([_number(path, line, row, k) for k in ("x", "y", "z")])
        if lab is not None:
            p = lab[0] @ (p * scale)
        if np.abs(p).max() > MAX_TARGET_DISTANCE:
            raise FormatError(path, f"line {line}: target {tid!r} lies {np.abs(p).max():.0f} m away; positions must be "
                              "in metres (these look like millimetres or centimetres: divide them)")
        if p[2] < -FLOOR_TOLERANCE_M:
            raise FormatError(path, f"line {line}: target {tid!r} lies {-p[2]:.2f} m below the floor (z is the height "
                                    "above it; check the up axis with --up)")
        onset = _number(path, line, row, "onset") if row.get("onset") else None
        if onset is not None and onset < 0:
            raise FormatError(path, f"line {line}: onset {onset:g} s of target {tid!r} is negative; give seconds from "
                                    "the take's start")
        if any(t.id == tid for _, t in out.get(take, [])):
            raise FormatError(path, f"line {line}: duplicate target id {tid!r} in take {take!r}")
        out.setdefault(take, []).append((line, Target(tid, p, onset)))
    return out


def _read_transcript(path: Path) -> dict[str, list[tuple[int, SpeechEvent]]]:
    """The words per take, each with its line in the file."""
    out: dict[str, list[tuple[int, SpeechEvent]]] = {}
    for line, row in _rows(path, TRANSCRIPT_COLUMNS, ()):
        if not row["take"]:
            raise FormatError(path, f"line {line}: take must not be empty")
        if not row["word"]:
            raise FormatError(path, f"line {line}: word is empty; give the spoken word or remove the row")
        start, end = _number(path, line, row, "start"), _number(path, line, row, "end")
        if start < 0:
            raise FormatError(path, f"line {line}: word {row['word']!r} starts at {start:g} s, before the take; "
                                    "give seconds from the take's start")
        if end < start:
            raise FormatError(path, f"line {line}: word {row['word']!r} ends before it starts")
        out.setdefault(row["take"], []).append((line, SpeechEvent(row["word"], start, end)))
    return out


def _check_times(take: str, duration: float, targets: list[tuple[int, Target]], targets_csv: Path,
                 words: list[tuple[Path, int, SpeechEvent]]) -> None:
    """Refuse a target onset or a word that lies after the end of its take (``duration`` s)."""
    limit = duration + 1e-6
    for line, t in targets:
        if t.onset is not None and t.onset > limit:
            raise FormatError(targets_csv, f"line {line}: onset {t.onset:g} s of target {t.id!r} is after the end of "
                                           f"take {take!r} ({duration:.3f} s)")
    for path, line, w in words:
        if w.end > limit:
            raise FormatError(path, f"line {line}: word {w.word!r} ({w.start:g}-{w.end:g} s) goes past the end of "
                                    f"take {take!r} ({duration:.3f} s)")


def _is_marker_csv(path: Path) -> bool:
    """A marker CSV (time and NAME.X/Y/Z columns, or a Motive or Vicon export) rather than a transcript
    (take,word,start,end)."""
    from deixis.motion.csv_markers import is_marker_csv

    return is_marker_csv(path)


def _csv_hint(path: Path) -> str:
    """Why a CSV's first line does not look like a marker CSV's, when it can be told."""
    try:
        with open(path, encoding="utf-8-sig", errors="replace") as f:
            first = f.readline()
    except OSError:
        return ""
    if ";" in first and "," not in first:
        return " (its columns are separated by ';': save it with ',' separators)"
    if "\t" in first and "," not in first:
        return " (its columns are separated by tabs: save it with ',' separators)"
    return " (its first line has no NAME.X/.Y/.Z columns, and it is not a Motive or Vicon export)"


def _lab_frame(marker_csvs: list[Path], csv_options: dict) -> tuple[str | None, str | float | None]:
    """The up axis and unit of the targets given in the lab frame: the user's, else what the marker CSVs state
    (a Motive export: y up and its Length Units; Vicon: z up, millimetres) when they agree."""
    from deixis.motion.csv_markers import csv_defaults

    up, unit = csv_options.get("up"), csv_options.get("unit")
    if up is not None and unit is not None:
        return up, unit
    stated = {p: csv_defaults(p) for p in marker_csvs}
    if up is None:
        ups = {d["up"] for d in stated.values()}
        if len(ups) > 1:
            which = ", ".join(f"{p.name}: {d['up']}" for p, d in stated.items())
            raise DeixisError(f"the marker CSVs have different up axes ({which}); targets.csv is in the lab "
                              "frame: give --up, or --targets-frame actor")
        up = ups.pop() if ups else None
    if unit is None:
        units = {d["unit"] for d in stated.values()}
        unit = units.pop() if len(units) == 1 else None  # none stated or they differ: detected
    return up, unit


def import_folder(src: str | Path, out: str | Path, task: str = "single", force: bool = False,
                  progress: bool = True, bvh_options: dict | None = None, csv_options: dict | None = None,
                  targets_frame: str | None = None) -> Dataset:
    """Import every take in ``src`` with its targets and speech into a new dataset at ``out``. ``bvh_options``
    (joint_map, unit, up) steer how the BVH takes are read; ``csv_options`` (rate, unit, up, handedness) how the
    marker CSV takes are (``deixis.motion.csv_markers``). ``targets_frame``: ``actor`` (metres, x forward,
    y left, z up) or ``lab`` (the marker CSVs' axes and units, converted like them); default ``lab`` when every
    take is a marker CSV, else ``actor``."""
    from tqdm import tqdm

    from deixis.motion.c3d import MarkerTake
    from deixis.motion.csv_markers import lab_to_actor, read_marker_csv, unit_scale
    from deixis.motion.io import load

    src = Path(src).expanduser()
    check_destination(out, force)
    if not src.is_dir():
        raise DeixisError(f"{src} is not a folder of recordings")
    if targets_frame not in (None, "actor", "lab"):
        raise DeixisError(f"--targets-frame must be actor or lab, got {targets_frame!r}")
    csv_options = {k: v for k, v in (csv_options or {}).items() if v is not None}
    targets_csv = src / "targets.csv"
    marker_csvs = sorted(p for p in src.glob("*.csv") if p.is_file() and p != targets_csv and _is_marker_csv(p))
    takes = sorted([p for p in src.iterdir() if p.suffix.lower() in MOTION_EXTENSIONS and p.is_file()] + marker_csvs)
    if not takes:
        other = sorted(p for p in src.glob("*.csv") if p.is_file() and p != targets_csv)
        if other:
            raise FormatError(other[0], f"not recognised as a marker CSV{_csv_hint(other[0])} and {src} holds no "
                                        f"other recordings ({', '.join(MOTION_EXTENSIONS)} files or marker CSVs)")
        raise DeixisError(f"{src} holds no recordings ({', '.join(MOTION_EXTENSIONS)} files or marker CSVs)")
    names = [p.stem for p in takes]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise DeixisError(f"{src}: several files share the take name(s) {', '.join(dupes)}; rename them")
    for n in names:
        check_take_name(n)
    if not targets_csv.is_file():
        raise DeixisError(f"{src} has no targets.csv (columns {','.join(TARGET_COLUMNS)}[,onset], metres)")
    frame = targets_frame or ("lab" if marker_csvs and len(marker_csvs) == len(takes) else "actor")
    lab = None
    if frame == "lab":
        up, unit = _lab_frame(marker_csvs, csv_options)
        lab = (lab_to_actor(up, csv_options.get("handedness")), unit_scale(unit))
    targets = _read_targets(targets_csv, lab)
    unknown = sorted(set(targets) - set(names))
    if unknown:
        raise FormatError(targets_csv, f"names take(s) {', '.join(unknown)} with no recording in {src}")
    speech: dict[str, list[tuple[Path, int, SpeechEvent]]] = {}
    for path in sorted(src.glob("*.csv")):
        if path != targets_csv and path not in marker_csvs:
            for take, events in _read_transcript(path).items():
                if take not in names:
                    raise FormatError(path, f"names take {take!r}, which has no recording in {src}")
                speech.setdefault(take, []).extend((path, line, e) for line, e in events)
    with staged_folder(out, force=force) as tmp:
        ds = Dataset.create(tmp, name=Path(out).name, synthetic=False, description=f"imported from {src}")
        for path in tqdm(takes, desc="import", unit="take", disable=not progress):
            if path.suffix.lower() == ".csv":
                obj = read_marker_csv(path, **csv_options)
            else:
                options = bvh_options if bvh_options and path.suffix.lower() == ".bvh" else {}
                obj = load(path, **options)
            _check_times(path.stem, obj.duration, targets.get(path.stem, []), targets_csv, speech.get(path.stem, []))
            take_targets = [t for _, t in targets.get(path.stem, [])]
            words = sorted((e for _, _, e in speech.get(path.stem, [])), key=lambda s: s.start)
            if isinstance(obj, MarkerTake):
                ds.add_markers(path.stem, obj, take_targets, words)
                continue
            assert isinstance(obj, MotionClip)
            clip = MotionClip(obj.fps, obj.root_pos, obj.root_quat, obj.joints, take_targets, [],
                              words, source=str(path), meta=obj.meta)
            ds.add_take(path.stem, clip, task)
        ds.save()
    return Dataset.open(out)
