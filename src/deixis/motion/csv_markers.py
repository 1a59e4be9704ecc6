"""Marker and rigid-body trajectories exported as CSV (OptiTrack Motive, Vicon Nexus, Unity loggers) as a
``MarkerTake``, and the lab-frame -> actor-frame mapping shared with the targets.

Three layouts, told apart by the first line (``csv_layout``):

- **One header row** (a logger, a flattened export) with a time column (``time``, ``t``, ``timestamp``,
  ``time_s``, ``seconds``, ``Time (Seconds)``; ``*_ms`` columns are milliseconds) and coordinate columns
  ``NAME.X/.Y/.Z``, ``NAME_x/_y/_z`` or ``NAME X/Y/Z`` (any case). Other columns (frame numbers, rotations
  ``NAME.qx``..., events) are ignored.
- **OptiTrack Motive** (format 1.2x/1.3x): ``Format Version,1.23,...,Export Frame Rate,120,...,Length Units,
  Meters,...``, a blank line, the ``Type``, ``Name`` and ``ID`` rows, a row naming each column's quantity
  (Rotation, Position, Mean Marker Error...), then ``Frame,Time (Seconds),X,Y,Z,...`` and the data. Every
  asset's Position X/Y/Z is a marker (markers, rigid bodies by their pivot, rigid-body and bone markers);
  rotations and quality columns are ignored. Where a labelled marker and an asset's expected marker share a
  name, the labelled one is read (``meta["csv_dropped"]`` names the other). Rate: Export Frame Rate; unit:
  Length Units; up: y.
- **Vicon Nexus**: sections (``Devices``, ``Joints``, ``Model Outputs``, ``Trajectories``...) separated by
  blank lines, each a title, the rate (``100``), the names (``,,Subject:RFIN,,,Subject:RHAND,,,``),
  ``Frame,Sub Frame,X,Y,Z,...``, the units (``,,mm,mm,mm,...``) and data rows; the Trajectories section is
  read, time = frame / rate. Unit: the units row; up: z.

Subject prefixes are stripped (``Subject:RFIN`` -> ``RFIN``; the subjects are in ``meta["csv_subjects"]``)
unless two markers would then share a name. An empty cell is an occluded sample (NaN). Irregular timestamps
(a game loop's frame times) are resampled by linear interpolation to a fixed rate (``rate``; default the rate
the file states, else the median rate); a sample bracketed by a hole of more than 3 median frame times stays
NaN. Units: metres, centimetres or millimetres, from the file (Motive, Vicon), detected from the positions'
extent (beyond 20 units: centimetres, beyond 600: millimetres, said in a warning) or given (``unit``). A truncated header, a ragged row or a non-numeric cell is a one-line
``FormatError`` with the file and the line.

Axes (``lab_to_actor``): ours are x forward, y left, z up (right-handed). ``up`` names the file's up axis
(``z`` by default and for Vicon, ``y`` for Motive and Unity), optionally signed; ``handedness="left"`` for a
left-handed frame (Unity: x right, y up, z forward). A right-handed y-up file is taken as x right, y up,
z backward (the actor faces -z), a z-up file as x forward, y left, z up.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from deixis.errors import DeixisError, FormatError, GuessWarning
from deixis.fileio import csv_reader
from deixis.limits import check_frames
from deixis.motion.c3d import UNIT_SCALE, MarkerTake

TIME_COLUMNS = ("time", "t", "timestamp", "time_s", "times", "seconds", "time (seconds)", "time_sec", "elapsed",
                "time_ms", "timestamp_ms", "t_ms")
_COORD = re.compile(r"^(?P<name>.+?)(?:[._ ]|(?<=[a-z0-9])(?=[XYZ]$))(?P<axis>[xyzXYZ])$")
#: Column stems that are orientations, not positions (``HMD_rot_x``, ``Hand.euler.y``...).
_ROTATION_WORDS = ("rot", "rotation", "quat", "euler", "angle", "angles", "ori", "orientation", "q", "eul",
                   "vel", "velocity", "acc", "scale")
#: A coordinate beyond this (in the file's numbers) means millimetres.
MAX_METRES = 20.0
#: Over this many units the positions are centimetres (a person's markers span about 2 m, 200 cm, 2000 mm).
MAX_CENTIMETRES = 600.0
#: A position farther than this from the origin (in metres, once read) is a broken cell, not a lab.
MAX_POSITION_M = 100.0
#: A median step this long between rows (under 2 Hz, if seconds) is a time column in other units.
MAX_FRAME_S = 0.5
#: Section titles of a Vicon Nexus CSV export (a lone cell on its own line).
VICON_SECTIONS = ("trajectories", "devices", "model outputs", "joints", "segments", "trajectory count")
#: Motive's Length Units.
MOTIVE_UNITS = {"meters": "m", "metres": "m", "millimeters": "mm", "millimetres": "mm", "centimeters": "cm",
                "centimetres": "cm", "inches": "in", "m": "m", "mm": "mm", "cm": "cm"}
#: Which of two Motive assets with one name is read: a labelled marker before a rigid body, a bone, or an
#: asset's expected marker (Rigid Body Marker, Bone Marker...).
MOTIVE_PRIORITY = {"marker": 0, "rigid body": 1, "bone": 2}


def lab_to_actor(up: str | None = None, handedness: str | None = None) -> np.ndarray:
    """The 3x3 matrix M with actor = M @ lab for a lab frame with ``up`` (x, y, z, optionally signed) and
    ``handedness`` (right, left); see the module docstring."""
    up = (up or "z").strip().lower()
    handedness = (handedness or "right").strip().lower()
    if handedness not in ("right", "left"):
        raise DeixisError(f"--handedness must be right or left, got {handedness!r}")
    sign = -1.0 if up.startswith("-") else 1.0
    axis = up.lstrip("+-")
    if axis not in ("x", "y", "z"):
        raise DeixisError(f"--up must be x, y or z (optionally signed), got {up!r}")
    e = np.eye(3)
    x, y, z = e
    # Rows: actor forward, left, up, in the lab's (right-handed) coordinates.
    if axis == "z":
        rows, mirror = [x, y, z], 1  # left-handed z-up (Unreal: y right): mirror y
    elif axis == "y":
        rows, mirror = [-z, -x, y], 2  # left-handed y-up (Unity: z forward): mirror z
    else:
        rows, mirror = [-y, -z, x], 2
    m = np.array(rows)
    if handedness == "left":
        flip = np.eye(3)
        flip[mirror, mirror] = -1.0
        m = m @ flip
    if sign < 0:
        m = np.diag([1.0, -1.0, -1.0]) @ m  # upside down: turn 180 deg about forward
    return m


def unit_scale(unit: str | float | None) -> float | None:
    """Metres per unit for ``m``/``mm``/``cm``/... or a number; None for "detect"."""
    if unit is None:
        return None
    if isinstance(unit, (int, float)):
        if not unit > 0:
            raise DeixisError(f"--unit must be positive, got {unit}")
        return float(unit)
    key = str(unit).strip().lower()
    if key not in UNIT_SCALE:
        try:
            return unit_scale(float(key))
        except ValueError:
            raise DeixisError(f"--unit {unit!r}: expected one of {', '.join(UNIT_SCALE)} or metres per unit") from None
    return UNIT_SCALE[key]


def csv_header(path: Path) -> list[str]:
    """The first row of a CSV file (stripped; a byte-order mark is accepted), [] for an empty file."""
    with csv_reader(path) as reader:
        return [h.strip() for h in next(reader, [])]


def coordinate_columns(header: list[str]) -> dict[str, dict[str, int]]:
    """{marker name: {axis: column}} of the columns that look like positions."""
    out: dict[str, dict[str, int]] = {}
    for i, h in enumerate(header):
        m = _COORD.match(h.strip())
        if not m:
            continue
        name = m.group("name").strip(" ._")
        last = re.split(r"[._ ]", name)[-1].lower()
        if not name or last in _ROTATION_WORDS or name.lower() in TIME_COLUMNS:
            continue
        out.setdefault(name, {})[m.group("axis").lower()] = i
    return out


def looks_like_marker_csv(header: list[str]) -> bool:
    """A time column or position columns, and not a transcript (take,word,start,end)."""
    lower = [h.lower() for h in header]
    if "word" in lower and "take" in lower:
        return False
    return bool(coordinate_columns(header))


@dataclass
class _Header:
    """What the header rows of a marker CSV say: the layout, the positions' columns, how to get times, and the
    rate, unit and up axis the file states (None where it states none)."""

    layout: str  # plain, motive, vicon
    ncols: int
    markers: dict[str, dict[str, int]]
    labels: dict[int, str]  # column -> its name in messages
    tcol: int
    tscale: float  # seconds per unit of the time column
    rate: float | None = None
    unit: str | None = None
    up: str = "z"
    meta: dict = field(default_factory=dict)


def csv_layout(first_row: list[str]) -> str:
    """``motive`` (first cell ``Format Version``), ``vicon`` (a lone section title such as ``Trajectories``) or
    ``plain`` (one header row), from the first row of a file."""
    cells = [c.strip() for c in first_row]
    if cells and cells[0].lower() == "format version":
        return "motive"
    if cells and cells[0].lower() in VICON_SECTIONS and not any(cells[1:]):
        return "vicon"
    return "plain"


def is_marker_csv(path: str | Path) -> bool:
    """A Motive or Vicon export, or a one-header CSV with coordinate columns (not a transcript)."""
    header = csv_header(Path(path))
    return csv_layout(header) != "plain" or looks_like_marker_csv(header)


def csv_defaults(path: str | Path) -> dict[str, str | None]:
    """The up axis and unit a marker CSV states or implies (``{"up": "y", "unit": "m"}`` for a Motive export in
    metres; unit None: detected from the numbers), read from its header rows only."""
    path = Path(path)
    with csv_reader(path) as reader:
        h = _read_header(path, reader)
    return {"up": h.up, "unit": h.unit}


def _strip_subjects(groups: list[str]) -> tuple[list[str], list[str]]:
    """``Subject:RFIN`` -> ``RFIN`` (unless two groups would then share a name), and the subjects seen."""
    short = [g.rsplit(":", 1)[-1].strip() if ":" in g else g for g in groups]
    subjects = sorted({g.rsplit(":", 1)[0].strip() for g in groups if ":" in g})
    owners: dict[str, set[str]] = {}
    for g, s in zip(groups, short):
        owners.setdefault(s, set()).add(g)
    out = [s if s and len(owners[s]) == 1 else g for g, s in zip(groups, short)]
    return out, subjects


def _header_row(path: Path, reader, what: str) -> list[str]:
    row = next(reader, None)
    if row is None:
        raise FormatError(path, f"line {reader.line_num + 1}: the file ends in the header; expected {what} "
                                "(a truncated export?)")
    return [c.strip() for c in row]


def _read_header(path: Path, reader) -> _Header:
    """The header of a marker CSV, leaving ``reader`` at its first data row."""
    first = [h.strip() for h in next(reader, [])]
    layout = csv_layout(first)
    if layout == "motive":
        return _motive_header(path, first, reader)
    if layout == "vicon":
        return _vicon_header(path, first, reader)
    return _plain_header(path, first)


def _plain_header(path: Path, header: list[str]) -> _Header:
    for sep, name in ((";", "';'"), ("\t", "tabs")):
        if len(header) == 1 and sep in header[0]:
            raise FormatError(path, f"line 1: its columns are separated by {name}, not commas; save it as a "
                                    "comma-separated CSV")
    markers = coordinate_columns(header)
    if not markers:
        raise FormatError(path, "line 1: no coordinate columns (NAME.X/.Y/.Z, NAME_x/_y/_z or NAME X/Y/Z), and "
                                "not a Motive (Format Version,...) or Vicon (Trajectories) export")
    lower = [h.lower() for h in header]
    tcol = next((lower.index(c) for c in TIME_COLUMNS if c in lower), None)
    if tcol is None:
        raise FormatError(path, f"line 1: no time column (one of {', '.join(TIME_COLUMNS[:7])}); "
                                f"columns: {', '.join(header[:8])}{', ...' if len(header) > 8 else ''}")
    seen: dict[tuple[str, str], int] = {}
    for i, h in enumerate(header):
        m = _COORD.match(h.strip())
        if m and m.group("name").strip(" ._") in markers:
            key = (m.group("name").strip(" ._"), m.group("axis").lower())
            if key in seen:
                raise FormatError(path, f"line 1: columns {seen[key] + 1} and {i + 1} both hold {key[0]} "
                                        f"{key[1].upper()}; keep one of them")
            seen[key] = i
    for name, axes in markers.items():
        if set(axes) != {"x", "y", "z"}:
            lacking = "/".join(a.upper() for a in "xyz" if a not in axes)
            raise FormatError(path, f"line 1: marker {name!r} has no {lacking} column")
    return _Header("plain", len(header), markers, dict(enumerate(header)), tcol,
                   1e-3 if header[tcol].lower().endswith("ms") else 1.0)


def _motive_header(path: Path, first: list[str], reader) -> _Header:
    """OptiTrack Motive (format 1.2x/1.3x): ``Format Version,1.23,...,Export Frame Rate,120,...,Length Units,
    Meters,...``, a blank line, rows ``Type``, ``Name``, ``ID`` (label in the first or second cell), a row
    naming each column's quantity (Rotation, Position, Mean Marker Error...), then ``Frame,Time (Seconds),X,Y,
    Z,...``. Positions of every asset (markers, rigid bodies, bones...) are read; rotations are ignored."""
    meta = {first[i].lower(): first[i + 1] for i in range(0, len(first) - 1, 2) if first[i]}
    rate = None
    for key in ("export frame rate", "capture frame rate"):
        if meta.get(key):
            try:
                rate = float(meta[key])
            except ValueError:
                raise FormatError(path, f"line 1: {key.title()} {meta[key]!r} is not a number") from None
            if not (np.isfinite(rate) and rate > 0):
                raise FormatError(path, f"line 1: {key.title()} {meta[key]!r} must be positive")
            break
    unit = None
    if meta.get("length units"):
        unit = MOTIVE_UNITS.get(meta["length units"].lower())
        if unit is None:
            raise FormatError(path, f"line 1: Length Units {meta['length units']!r} is not one of "
                                    f"{', '.join(sorted(set(k.title() for k in MOTIVE_UNITS if len(k) > 2)))}")
    labelled: dict[str, list[str]] = {}
    kind: list[str] | None = None
    while True:
        row = _header_row(path, reader, "the Type, Name, ID and Frame,Time (Seconds),X,Y,Z,... rows")
        if not any(row):
            continue
        if row[0].lower() == "frame":
            frame_row, line = row, reader.line_num
            break
        label = next((c.lower() for c in row[:2] if c), "")
        if label in ("type", "name", "id"):
            labelled[label] = row
        elif not label:
            kind = row  # ,,Rotation,Rotation,...,Position,...,Mean Marker Error
        else:
            raise FormatError(path, f"line {reader.line_num}: unexpected header row starting {','.join(row[:3])!r}; "
                                    "expected Type, Name, ID, the Rotation/Position row or Frame,Time (Seconds),...")
    if "name" not in labelled:
        raise FormatError(path, f"line {line}: no Name row before the Frame row (a truncated export?)")
    if kind is None:
        raise FormatError(path, f"line {line}: no Rotation/Position row before the Frame row (a truncated export?)")
    lower = [c.lower() for c in frame_row]
    if "time (seconds)" not in lower:
        raise FormatError(path, f"line {line}: no Time (Seconds) column in the Frame row")
    tcol = lower.index("time (seconds)")

    def cell(r: list[str] | None, i: int) -> str:
        return r[i] if r is not None and i < len(r) else ""

    groups: dict[tuple[str, str, str], dict[str, int]] = {}
    for i, axis in enumerate(lower):
        if i == tcol or axis not in ("x", "y", "z") or cell(kind, i).lower() != "position":
            continue
        name = cell(labelled["name"], i)
        if not name:
            raise FormatError(path, f"line {line}: column {i + 1} is a position with no name in the Name row")
        key = (name, cell(labelled.get("id"), i), cell(labelled.get("type"), i))
        groups.setdefault(key, {})[axis] = i
    if not groups:
        raise FormatError(path, f"line {line}: no Position X/Y/Z columns (export markers or rigid bodies)")
    for (name, _, _), axes in groups.items():
        if set(axes) != {"x", "y", "z"}:
            lacking = "/".join(a.upper() for a in "xyz" if a not in axes)
            raise FormatError(path, f"line {line}: {name!r} has no Position {lacking} column")
    # A real marker before a rigid body, a bone, or an asset's expected (solved) marker of the same name.
    order = sorted(groups, key=lambda k: MOTIVE_PRIORITY.get(k[2].lower(), len(MOTIVE_PRIORITY)))
    names, subjects = _strip_subjects([k[0] for k in order])
    markers: dict[str, dict[str, int]] = {}
    dropped = []
    for key, name in zip(order, names):
        if name in markers and key[2] == order[names.index(name)][2]:
            name = f"{name} ({key[1]})"  # two assets of one type and name: tell them by their ID
        if name in markers:
            dropped.append(f"{key[0]} ({key[2]})")
            continue
        markers[name] = groups[key]
    labels = {c: f"{n} {a.upper()}" for n, axes in markers.items() for a, c in axes.items()}
    labels[tcol] = frame_row[tcol]
    extra = {"csv_subjects": subjects, "csv_format_version": meta.get("format version", ""),
             "csv_take_name": meta.get("take name", "")}
    if dropped:
        extra["csv_dropped"] = dropped
    return _Header("motive", len(frame_row), markers, labels, tcol, 1.0, rate, unit, "y", extra)


def _vicon_header(path: Path, first: list[str], reader) -> _Header:
    """Vicon Nexus: sections (``Devices``, ``Joints``, ``Model Outputs``, ``Trajectories``...) separated by a
    blank line, each a title, the rate (``100``), names (``,,Subject:RFIN,,,Subject:RHAND,,,``), ``Frame,Sub
    Frame,X,Y,Z,...``, units (``,,mm,mm,mm,...``) and data rows. The Trajectories section is read."""
    title, line = first, 1
    seen = [title[0]]
    while title[0].lower() != "trajectories":
        for row in reader:  # skip to the next section title: a lone cell after a blank line
            cells = [c.strip() for c in row]
            if cells and cells[0].lower() in VICON_SECTIONS and not any(cells[1:]):
                title, line = cells, reader.line_num
                break
        else:
            raise FormatError(path, f"no Trajectories section (sections: {', '.join(seen)}); export trajectories")
        seen.append(title[0])
    row = _header_row(path, reader, "the frame rate")
    try:
        rate = float(row[0])
    except (ValueError, IndexError):
        raise FormatError(path, f"line {reader.line_num}: the frame rate {','.join(row[:2])!r} after "
                                f"{title[0]} (line {line}) is not a number") from None
    if not (np.isfinite(rate) and rate > 0):
        raise FormatError(path, f"line {reader.line_num}: the frame rate {rate:g} must be positive")
    names = _header_row(path, reader, "the marker names (,,Subject:RFIN,,,...)")
    axes_row = _header_row(path, reader, "Frame,Sub Frame,X,Y,Z,...")
    line = reader.line_num
    lower = [c.lower() for c in axes_row]
    if not lower or lower[0] != "frame":
        raise FormatError(path, f"line {line}: expected Frame,Sub Frame,X,Y,Z,..., got {','.join(axes_row[:4])!r}")
    units = _header_row(path, reader, "the units (,,mm,mm,mm,...)")
    groups: dict[str, dict[str, int]] = {}
    name = ""
    for i, axis in enumerate(lower):
        if i < len(names) and names[i]:
            name = names[i]
        if i < 1 or axis not in ("x", "y", "z"):
            continue
        if not name:
            raise FormatError(path, f"line {line - 1}: column {i + 1} ({axes_row[i]}) has no marker name")
        if axis in groups.setdefault(name, {}):
            raise FormatError(path, f"line {line}: marker {name!r} has two {axis.upper()} columns")
        groups[name][axis] = i
    if not groups:
        raise FormatError(path, f"line {line}: no X/Y/Z columns in the Trajectories section")
    for n, axes in groups.items():
        if set(axes) != {"x", "y", "z"}:
            lacking = "/".join(a.upper() for a in "xyz" if a not in axes)
            raise FormatError(path, f"line {line}: marker {n!r} has no {lacking} column")
    found = {units[c].lower() for axes in groups.values() for c in axes.values() if c < len(units) and units[c]}
    if len(found) > 1:
        raise FormatError(path, f"line {reader.line_num}: mixed units {', '.join(sorted(found))}")
    unit = found.pop() if found else None
    if unit is not None and unit not in UNIT_SCALE:
        raise FormatError(path, f"line {reader.line_num}: unit {unit!r} is not one of {', '.join(UNIT_SCALE)}")
    short, subjects = _strip_subjects(list(groups))
    markers = dict(zip(short, groups.values()))
    labels = {c: f"{n} {a.upper()}" for n, axes in markers.items() for a, c in axes.items()}
    labels[0] = axes_row[0]
    return _Header("vicon", len(axes_row), markers, labels, 0, 1.0 / rate, rate, unit or "mm", "z",
                   {"csv_subjects": subjects})


def read_marker_csv(path: str | Path, rate: float | None = None, unit: str | float | None = None,
                    up: str | None = None, handedness: str | None = None) -> MarkerTake:
    """A MarkerTake (metres, actor axes, ``rate`` Hz) from a marker CSV (one header row, a Motive or a Vicon
    export); every problem is a one-line FormatError naming the file and line. ``up`` and ``unit`` default to
    what the file states (Motive: y up, its Length Units; Vicon: z up, its units row)."""
    path = Path(path)
    lab_to_actor(up, handedness)  # check the options before reading
    scale = unit_scale(unit)
    if rate is not None and not rate > 0:
        raise DeixisError(f"--rate must be positive, got {rate}")
    with csv_reader(path) as reader:
        h = _read_header(path, reader)
        names = list(h.markers)
        cols = np.array([[h.markers[n][a] for a in "xyz"] for n in names])  # (M, 3)
        times: list[float] = []
        rows: list[np.ndarray] = []
        lines: list[int] = []
        n_rows = 0
        for values in reader:
            if not any(v.strip() for v in values):
                if h.layout == "vicon" and times:
                    break  # the end of the Trajectories section
                continue
            line = reader.line_num
            if len(values) < h.ncols or any(v.strip() for v in values[h.ncols:]):
                raise FormatError(path, f"line {line}: {len(values)} values but the header has {h.ncols} "
                                        "columns (a ragged row)")
            cell = values[h.tcol].strip()
            try:
                t = float(cell) * h.tscale
            except ValueError:
                what = "time" if h.layout == "plain" else h.labels[h.tcol]
                raise FormatError(path, f"line {line}: {what} {cell!r} is not a number") from None
            if not np.isfinite(t):
                raise FormatError(path, f"line {line}: time is not finite")
            if times and t < times[-1]:
                raise FormatError(path, f"line {line}: time {t:g} goes backwards (previous {times[-1]:g})")
            n_rows += 1
            if times and t == times[-1]:
                continue  # a repeated frame
            row = np.full(cols.shape, np.nan)
            for (m, a), c in np.ndenumerate(cols):
                v = values[c].strip()
                if v == "" or v.lower() in ("nan", "na", "null", "none"):
                    continue
                try:
                    row[m, a] = float(v)
                except ValueError:
                    raise FormatError(path, f"line {line}: {h.labels[c]} {v!r} is not a number") from None
                if not np.isfinite(row[m, a]):
                    raise FormatError(path, f"line {line}: {h.labels[c]} is not finite")
            times.append(t)
            rows.append(row)
            lines.append(line)
    if len(times) < 2:
        if n_rows >= 2:
            raise FormatError(path, f"its {n_rows} data rows all share one time ({times[0]:g} s in column "
                                    f"{h.labels[h.tcol]!r}); a take needs at least 2 distinct times")
        raise FormatError(path, f"has {n_rows} data row(s); a take needs at least 2")
    t = np.asarray(times)
    up = up or h.up
    matrix = lab_to_actor(up, handedness)
    pos = np.stack(rows)  # (T, M, 3)
    dt = float(np.median(np.diff(t)))
    if h.rate is None and not rate and dt >= MAX_FRAME_S:
        raise FormatError(path, f"its time column {h.labels[h.tcol]!r} steps {dt:g} (median) between rows, "
                                f"{1 / dt:.3g} Hz if seconds: if it is in milliseconds, name it {h.labels[h.tcol]}_ms; "
                                "else pass --rate HZ")
    rate = float(rate) if rate else (h.rate or 1.0 / dt)
    if scale is None and h.unit is not None:
        scale, detected = UNIT_SCALE[h.unit], f"{h.unit} (from the file)"
    elif scale is None:
        scale, detected = guess_unit(pos, path)
    else:
        detected = str(unit)
    pos = pos * scale
    far = np.abs(pos) > MAX_POSITION_M
    if far.any():
        i, m, a = np.argwhere(far)[0]
        raise FormatError(path, f"line {lines[i]}: {names[m]} {'XYZ'[a]} is {pos[i, m, a]:.3g} m from the origin "
                                f"(read as {detected}); a lab is under {MAX_POSITION_M:g} m: correct the cell, or "
                                "pass --unit")
    pos = np.einsum("ij,tmj->tmi", matrix, pos)
    regular = abs(rate * dt - 1.0) < 1e-3 and np.allclose(np.diff(t), dt, rtol=0.01, atol=0)
    if not regular:
        check_frames(t[-1] - t[0], rate, f"{path}: its time column resampled")
        pos = _resample(t, pos, rate, 3.0 * dt)
    return MarkerTake(rate, names, pos, source=str(path),
                      meta={"csv_layout": h.layout, "csv_units": detected, "csv_up": up,
                            "csv_handedness": handedness or "right", "csv_resampled": not regular,
                            "csv_start_time": float(t[0]), **h.meta})


def guess_unit(pos: np.ndarray, path: Path) -> tuple[float, str]:
    """Metres per unit of positions whose file states no unit, from their extent (the 1st to 99th percentile,
    so that one broken cell does not decide): up to 20 metres, up to 600 centimetres, else millimetres. A
    guess other than metres is said in a warning naming ``--unit``."""
    finite = np.abs(pos[np.isfinite(pos)])
    extent = float(np.percentile(finite, 99)) if finite.size else 0.0
    if extent <= MAX_METRES:
        return 1.0, "m (detected)"
    unit = "cm" if extent <= MAX_CENTIMETRES else "mm"
    warnings.warn(f"{path}: positions read as {unit} (they reach {extent:.4g} units, 99th percentile); pass "
                  "--unit m, cm or mm if that is wrong", GuessWarning, stacklevel=2)
    return UNIT_SCALE[unit], f"{unit} (detected)"


def _resample(t: np.ndarray, pos: np.ndarray, rate: float, max_hole: float) -> np.ndarray:
    """Linear interpolation of (T, M, 3) at times t onto t[0] + k / rate; NaN next to a NaN or across a hole."""
    n = int(np.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
    new = t[0] + np.arange(n) / rate
    i1 = np.clip(np.searchsorted(t, new, side="right"), 1, len(t) - 1)
    i0 = i1 - 1
    w = ((new - t[i0]) / (t[i1] - t[i0]))[:, None, None]
    out = (1 - w) * pos[i0] + w * pos[i1]  # NaN on either side propagates
    out[(t[i1] - t[i0]) > max_hole] = np.nan
    return out
