"""C3D marker takes (via ezc3d): the ``MarkerTake`` type (labelled 3-D marker trajectories at a rate, in
metres, NaN where a marker was occluded) and its reader and writer.

Positions keep the lab axes of the recording (C3D files carry no agreed up axis); units are converted
from the file's POINT:UNITS to metres. A sample counts as occluded when it is NaN or its residual is
negative (the C3D convention for an invalid point).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from deixis.errors import DeixisError, FormatError
from deixis.fileio import atomic_path

#: Metres per unit for the POINT:UNITS strings seen in practice.
UNIT_SCALE = {"mm": 1e-3, "cm": 1e-2, "dm": 1e-1, "m": 1.0, "in": 0.0254, "inch": 0.0254, "inches": 0.0254}


@dataclass
class MarkerTake:
    """Marker trajectories: ``positions`` (T, M, 3) in metres for ``labels`` (M), sampled at ``rate`` Hz."""

    rate: float
    labels: list[str]
    positions: np.ndarray
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.labels = [str(label) for label in self.labels]
        self.positions = np.asarray(self.positions, dtype=float)
        if not (self.rate > 0):
            raise DeixisError(f"marker take rate must be positive, got {self.rate}")
        if self.positions.ndim != 3 or self.positions.shape[1:] != (len(self.labels), 3):
            raise DeixisError(
                f"marker positions have shape {self.positions.shape}, expected (T, {len(self.labels)}, 3) "
                f"for {len(self.labels)} labels"
            )
        if len(set(self.labels)) != len(self.labels):
            dupes = sorted({label for label in self.labels if self.labels.count(label) > 1})
            raise DeixisError(f"marker labels must be unique, repeated: {', '.join(dupes)}")
        if np.isinf(self.positions).any():
            raise DeixisError("marker positions contain infinite values (use NaN for occluded samples)")

    @property
    def n_frames(self) -> int:
        return len(self.positions)

    @property
    def n_markers(self) -> int:
        return len(self.labels)

    @property
    def duration(self) -> float:
        return max(self.n_frames - 1, 0) / self.rate

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.n_frames) / self.rate

    def occluded_fraction(self) -> float:
        if self.positions.size == 0:
            return 0.0
        return float(np.isnan(self.positions[..., 0]).mean())

    def index(self, label: str) -> int:
        """Column of a marker by its label, with the available labels in the error when it is missing."""
        try:
            return self.labels.index(label)
        except ValueError:
            raise DeixisError(
                f"no marker {label!r} in {self.source or 'this take'}; available: {', '.join(self.labels) or '(none)'}"
            ) from None

    def marker(self, label: str) -> np.ndarray:
        """Trajectory (T, 3) of one marker, metres, NaN where occluded."""
        return self.positions[:, self.index(label)]

    def copy(self) -> "MarkerTake":
        return MarkerTake(self.rate, list(self.labels), self.positions.copy(), self.source, copy.deepcopy(self.meta))


def _labels(point_params: dict[str, Any], n_markers: int) -> list[str]:
    """POINT:LABELS, continued in LABELS2, LABELS3... when a file has more than 255 markers."""
    labels = list(point_params.get("LABELS", {}).get("value", []))
    k = 2
    while f"LABELS{k}" in point_params:
        labels += list(point_params[f"LABELS{k}"]["value"])
        k += 1
    labels = [str(s).strip() for s in labels[:n_markers]]
    # Unlabelled markers get stable names; repeated labels are made unique so lookups stay unambiguous.
    labels += [f"M{i:03d}" for i in range(len(labels), n_markers)]
    seen: dict[str, int] = {}
    out, renamed = [], []
    for i, label in enumerate(labels):
        label = label or f"M{i:03d}"
        if label in seen:
            seen[label] += 1
            renamed.append(f"{label} -> {label}_{seen[label]}")
            label = f"{label}_{seen[label]}"
        else:
            seen[label] = 0
        out.append(label)
    if renamed:  # said, not silent: the marker roles see only the first of each repeated label
        import warnings

        from deixis.errors import GuessWarning

        warnings.warn(f"C3D POINT:LABELS repeats {len(renamed)} label(s); the later ones are renamed "
                      f"({', '.join(renamed[:4])}{', ...' if len(renamed) > 4 else ''}) and only the first of each "
                      "counts for the hand and body roles; give every marker its own label to use them",
                      GuessWarning, stacklevel=2)
    return out


def _unit_scale(path: Path, point_params: dict[str, Any]) -> tuple[float, str]:
    values = point_params.get("UNITS", {}).get("value", [])
    unit = str(values[0]).strip().lower() if len(values) else ""
    if not unit:
        return UNIT_SCALE["mm"], "mm (assumed: the file gives no POINT:UNITS)"
    if unit not in UNIT_SCALE:
        raise FormatError(path, f"unknown POINT:UNITS {unit!r}; expected one of {', '.join(UNIT_SCALE)}")
    return UNIT_SCALE[unit], unit


def _announced_frames(path: Path) -> int | None:
    """The frame count of a C3D file's own header (first and last frame, 16-bit words 4 and 5, in the byte
    order its parameter section names), or None where the header cannot say (over 65535 frames, unreadable).
    ezc3d reads a truncated file's frames without a word; this is what it should have held."""
    import struct

    try:
        with open(path, "rb") as f:
            head = f.read(512)
            f.seek(max(0, (head[0] - 1) * 512) + 3)
            processor = f.read(1)
        first, last = struct.unpack((">" if processor == b"\x56" else "<") + "HH", head[6:10])
    except (OSError, IndexError, struct.error):
        return None
    n = last - first + 1
    return n if 0 < n < 65535 else None


#: The C3D format allows parameters of at most this many dimensions.
MAX_C3D_DIMENSIONS = 7


def _check_parameters(path: Path) -> None:
    """Walk a C3D file's parameter section (groups and parameters, each with the offset to the next) and
    refuse one whose records do not fit it: ezc3d reads such a file out of bounds and crashes the process
    (a segmentation fault, no message), where this is one line."""
    import struct

    try:
        data = path.read_bytes()
    except OSError as err:
        raise FormatError(path, f"cannot be read ({err.strerror})") from None
    if len(data) < 512 or data[1] != 0x50:
        raise FormatError(path, "not a readable C3D file (its header's second byte is not 0x50)")
    start = (data[0] - 1) * 512
    if data[0] < 2 or start + 4 > len(data):
        raise FormatError(path, f"not a readable C3D file (its header points at a parameter section, block "
                                f"{data[0]}, beyond the file)")
    end = min(len(data), start + max(1, data[start + 2]) * 512)
    order = ">" if data[start + 3] == 86 else "<"
    pos = start + 4
    while pos + 2 <= end:
        n, group = struct.unpack_from("bb", data, pos)
        if n == 0:
            return
        here = pos + 2 + abs(n)
        if here + 2 > end:
            break
        (offset,) = struct.unpack_from(order + "h", data, here)
        record_end = here + offset if offset > 0 else end
        if group > 0:  # a parameter: type, dimensions, data
            if here + 4 > end:
                break
            kind, ndims = struct.unpack_from("bB", data, here + 2)
            if kind not in (-1, 1, 2, 4) or ndims > MAX_C3D_DIMENSIONS or here + 4 + ndims > record_end:
                raise FormatError(path, f"damaged parameter at byte {pos}: type {kind}, {ndims} dimensions; "
                                        "export the file again")
            size = abs(kind)
            for d in data[here + 4:here + 4 + ndims]:
                size *= d
            if here + 4 + ndims + size > record_end:
                raise FormatError(path, f"damaged parameter at byte {pos}: its {size} bytes of data overrun the "
                                        "next record; export the file again")
        if offset <= 0:
            return
        pos = here + offset
    raise FormatError(path, "not a readable C3D file, truncated or damaged (its parameter section ends early); "
                            "export it again")


def read_c3d(path: str | Path) -> MarkerTake:
    """Read the labelled marker trajectories of a C3D file into a MarkerTake (metres, NaN = occluded)."""
    import ezc3d

    path = Path(path)
    _check_parameters(path)
    try:
        c3d = ezc3d.c3d(str(path))
        point_params = c3d["parameters"]["POINT"]
        points = np.asarray(c3d["data"]["points"], dtype=float)  # (4, M, T)
        residuals = np.asarray(c3d["data"]["meta_points"]["residuals"], dtype=float) if points.shape[1] else None
        rate = float(c3d["header"]["points"]["frame_rate"])
    except (OSError, RuntimeError, ValueError, IndexError, KeyError, TypeError) as err:
        raise FormatError(path, f"not a readable C3D file, truncated or damaged ({err})") from None
    if points.ndim != 3 or points.shape[1] == 0 or points.shape[2] == 0:
        raise FormatError(path, "the C3D file has no marker points (POINT:USED is 0 or there are no frames)")
    announced = _announced_frames(path)
    if announced is not None and points.shape[2] < announced:
        raise FormatError(path, f"truncated: its header announces {announced} frames, the file holds "
                                f"{points.shape[2]}; export it again")
    if not (rate > 0):
        rates = point_params.get("RATE", {}).get("value", [])
        rate = float(rates[0]) if len(rates) else 0.0
    if not (rate > 0):
        raise FormatError(path, "the C3D file gives no positive point rate (header and POINT:RATE)")
    scale, unit = _unit_scale(path, point_params)
    positions = np.transpose(points[:3], (2, 1, 0)) * scale  # (T, M, 3)
    if residuals is not None and residuals.shape[1:] == points.shape[1:]:
        positions[np.transpose(residuals[0] < 0)] = np.nan
    positions[~np.isfinite(positions).all(axis=-1)] = np.nan
    labels = _labels(point_params, points.shape[1])
    return MarkerTake(rate, labels, positions, source=str(path), meta={"c3d_units": unit})


def write_c3d(take: MarkerTake, path: str | Path) -> None:
    """Write a MarkerTake as C3D (millimetres, occluded samples as NaN), atomically."""
    import ezc3d

    if take.n_markers == 0 or take.n_frames == 0:
        raise DeixisError("cannot write a C3D file without markers or frames")
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(take.rate)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(take.labels)
    c3d.add_parameter("POINT", "UNITS", ["mm"])
    points = np.ones((4, take.n_markers, take.n_frames))
    points[:3] = np.transpose(take.positions, (2, 1, 0)) * 1e3
    c3d["data"]["points"] = points
    with atomic_path(path) as tmp:
        c3d.write(str(tmp))
