"""BVH files: export of clips on the humanoid's own BVH skeleton, and import of any BVH.

Export (``write_bvh``) writes the "deixis skeleton": one BVH joint per humanoid body, named after it,
with the MJCF offsets, so that it opens in Blender at the right size. Conventions, chosen so that the
hinge angles map exactly:
- Y up (the BVH convention): BVH x = our left (+y), BVH y = up (+z), BVH z = our forward (+x). The
  character faces +Z; Blender's importer defaults (forward -Z, up Y) show it standing upright.
- Units: metres (Blender's unit; import with scale 1).
- Every joint has channels ``Zrotation Xrotation Yrotation``. Under the axis map above these are our
  hinges x, y, z in MuJoCo's order, so each angle is written verbatim (knee = +X rotation, elbow =
  -X rotation, since the elbow hinge is about -y). The root has 6 channels (position, then the same
  rotations). Wrists are fixed, so their channels stay zero. Four fixed joints (``TIP_JOINTS``, rotations
  always zero) sit where the model has its points: ``head_top`` (the head sphere's top), ``eye`` (the eye
  site that the eye-fingertip rule aims from) and ``right_fingertip`` / ``left_fingertip`` (the fingertip
  sites), so that animation tools, which make bones of joints and drop End Sites, show them; each ends in
  a short End Site (up, forward, along the finger). End Sites also mark the toes.
- Frame Time: ``1 / fps`` written with every digit (Python's shortest round trip), so that a reader's
  ``1 / Frame Time`` is the rate exactly.
Clip annotations (targets, movements, speech) have no place in BVH and are not written.

Import (``read_bvh``) parses with pybvh (pinned 0.9.0). A file on the deixis skeleton is decoded
exactly. Any other skeleton, with any hierarchy, rotation order per joint, unit (m, cm, mm, inches:
detected from leg length, or given) and up axis (detected, or given), is retargeted onto the humanoid
by ``motion/retarget.py``: the file's own forward kinematics gives world joint positions, which the
humanoid is fitted to by IK. Bad files raise FormatError naming the file and the problem.

pybvh 0.9.0 reads only a root with 3 position channels (X, Y, Z order) and exactly 3 rotation channels
per joint; other common layouts (6 channels on every joint, a static "Reference" root above 6-channel
hips, 1-channel knees, other root position orders) are rewritten here before pybvh parses them
(``_normalised_channels``) and joint translations are applied by our own FK. pybvh ignores the root's
OFFSET in its forward kinematics; it is added here.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from deixis import transforms as tf
from deixis.body import N_JOINTS, humanoid
from deixis.errors import DeixisError, FormatError
from deixis.fileio import atomic_path
from deixis.limits import check_frames
from deixis.motion import retarget as rt
from deixis.motion.clip import MotionClip

#: v_bvh = BVH_FROM_OURS @ v_ours (a proper rotation: BVH x = our y, BVH y = our z, BVH z = our x).
BVH_FROM_OURS = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
#: BVH channel order whose three angles are our hinges x, y, z (see the module docstring).
EXPORT_ORDER = "ZXY"
#: End Sites of the deixis skeleton's joints (in the body frame, ours, m): toe tips, and the tip joints' ends.
END_SITES = {
    "right_ankle": (0.135, 0.0, -0.058),
    "left_ankle": (0.135, 0.0, -0.058),
    "head_top": (0.0, 0.0, 0.03),
    "eye": (0.03, 0.0, 0.0),
    "right_fingertip": (0.0, 0.0, -0.02),
    "left_fingertip": (0.0, 0.0, -0.02),
}
#: The fixed joints of the deixis skeleton beyond the humanoid's bodies: name -> (parent body, the model's
#: point it marks: a site, or "head_top", the top of the head geom).
TIP_JOINTS = {"head_top": ("neck", "head_top"), "eye": ("neck", "eye"),
              "right_fingertip": ("right_wrist", "right_fingertip"), "left_fingertip": ("left_wrist", "left_fingertip")}
FORMAT_NAME = "deixis-bvh"


# ----- the deixis skeleton --------------------------------------------------------------------------
def _hinge_slots() -> list[tuple[int, int, int, float]]:
    """(joint index, body index, slot in the ZXY triple, sign) for each of the 28 hinges."""
    h = humanoid()
    out = []
    for j in range(N_JOINTS):
        axis = h.joint_axes[j]
        k = int(np.argmax(np.abs(axis)))  # our x, y, z -> slot 0, 1, 2 of the ZXY triple
        out.append((j, int(h.joint_body[j]) - 1, k, float(np.sign(axis[k]))))
    return out


def _body_parents() -> np.ndarray:
    return np.array(humanoid().model.body_parentid[1:], dtype=int) - 1


def _deixis_offsets() -> np.ndarray:
    """Offsets (15, 3) of the deixis skeleton's joints in BVH axes, metres; the root's is zero."""
    local = np.array(humanoid().model.body_pos[1:], dtype=float) @ BVH_FROM_OURS.T
    local[0] = 0.0
    return local


def tip_offsets() -> dict[str, np.ndarray]:
    """Each tip joint's offset (ours, m) in its parent body's frame: where the model has the point."""
    m = humanoid().model
    out = {}
    for name, (_, point) in TIP_JOINTS.items():
        if point == "head_top":
            g = m.geom("head")
            out[name] = np.array(m.geom_pos[g.id]) + np.array([0.0, 0.0, m.geom_size[g.id][0]])
        else:
            out[name] = np.array(m.site_pos[m.site(point).id], dtype=float)
    return out


def _deixis_nodes():
    from pybvh.bvhnode import BvhEndSite, BvhJoint, BvhRoot

    h = humanoid()
    parents = _body_parents()
    offsets = _deixis_offsets()
    nodes = []
    by_name = {}
    for b, name in enumerate(h.body_names):
        if parents[b] < 0:
            node = BvhRoot(name, offsets[b], list("XYZ"), list(EXPORT_ORDER), [], None)
        else:
            parent = by_name[h.body_names[parents[b]]]
            node = BvhJoint(name, offsets[b], list(EXPORT_ORDER), [], parent)
            parent.children = parent.children + [node]
        nodes.append(node)
        by_name[name] = node
    for name, offset in tip_offsets().items():
        parent = by_name[TIP_JOINTS[name][0]]
        node = BvhJoint(name, BVH_FROM_OURS @ offset, list(EXPORT_ORDER), [], parent)
        parent.children = parent.children + [node]
        nodes.append(node)
    # pybvh wants nodes in file (depth-first) order with End Sites right after their joint's subtree.
    ordered = []

    def visit(node) -> None:
        ordered.append(node)
        if node.name in END_SITES:
            tip = BvhEndSite(f"{node.name}_end", BVH_FROM_OURS @ np.array(END_SITES[node.name]), node)
            node.children = node.children + [tip]
        for child in list(node.children):
            if child.is_end_site():
                ordered.append(child)
            else:
                visit(child)

    visit(nodes[0])
    return ordered


def write_bvh(clip: MotionClip, path: str | Path) -> None:
    """Write ``clip`` on the deixis skeleton (Y up, metres, ZXY channels; see the module docstring)."""
    from pybvh import Bvh, write_bvh_file
    from pybvh.rotations import rotmat_to_euler

    h = humanoid()
    path = Path(path)
    if path.suffix.lower() != ".bvh":
        raise DeixisError(f"{path}: a BVH file name must end in .bvh")
    nodes = _deixis_nodes()
    names = [n.name for n in nodes if not n.is_end_site()]
    col = {name: i for i, name in enumerate(names)}
    angles = np.zeros((clip.n_frames, len(names), 3))
    # Root: R_bvh = C R C^T, whose ZXY angles are R's XYZ angles in our axes.
    angles[:, col["pelvis"]] = rotmat_to_euler(tf.quat_to_mat(clip.root_quat), "XYZ")
    for j, b, slot, sign in _hinge_slots():
        angles[:, col[h.body_names[b]], slot] = sign * clip.joints[:, j]
    bvh = Bvh(nodes=nodes, root_pos=clip.root_pos @ BVH_FROM_OURS.T, joint_angles=angles,
              frame_time=1.0 / clip.fps, world_up="+y")
    with atomic_path(path) as tmp:
        if tmp.suffix == ".bvh":
            write_bvh_file(bvh, tmp)
        else:  # pybvh insists on a lower-case ".bvh" name (e.g. for "CLIP.BVH")
            lower = tmp.with_suffix(".bvh")
            try:
                write_bvh_file(bvh, lower)
                lower.replace(tmp)
            finally:
                lower.unlink(missing_ok=True)
        # pybvh rounds Frame Time to 11 digits (30 fps read back as 29.9999999997): write it exactly.
        text = re.sub(r"^Frame Time:.*$", f"Frame Time: {1.0 / clip.fps!r}", tmp.read_text(), count=1, flags=re.M)
        tmp.write_text(text)


# ----- parsing and validation -----------------------------------------------------------------------
@dataclass
class _Layout:
    """What ``_normalised_channels`` changed: the rewritten text, notes, and the translation channels of
    non-root joints (joint -> (T, 3) local translation in x, y, z), which pybvh cannot hold."""

    text: str
    notes: list[str]
    translations: dict[str, np.ndarray]


def _normalised_channels(path: Path, text: str) -> _Layout | None:
    """The file rewritten into the channel layout pybvh 0.9.0 reads, or None if it already is one.

    pybvh reads a root with 3 position channels in X, Y, Z order and exactly 3 rotation channels on
    every joint. Files outside that are common (MotionBuilder and Vicon write 6 channels on every joint,
    some rigs hang the hips under a static "Reference" root, some give knees a single channel), so this
    rewrites them: root position columns are put in X, Y, Z order, missing rotation axes are added as
    zero columns (a zero angle is no rotation, so where it goes is immaterial), and the position channels
    of other joints are taken out and returned, to be applied by ``_world_joint_positions``. Problems it
    cannot mend are left for pybvh to report.
    """
    lines = text.splitlines()
    try:
        m = next(i for i, ln in enumerate(lines) if ln.strip() == "MOTION")
    except StopIteration:
        return None
    sources: list[int | None] = []  # per new column: the old column, or None for a zero column
    moved: dict[str, tuple[list[int], np.ndarray]] = {}  # joint -> (its x, y, z position columns, OFFSET)
    header: list[str] = []
    n_old = 0
    joint = ""
    offset = np.zeros(3)
    needed = False
    for ln in lines[:m]:
        tok = ln.split()
        if tok and tok[0] in ("ROOT", "JOINT") and len(tok) > 1:
            joint = tok[1]
        if tok and tok[0] == "OFFSET" and len(tok) == 4:
            try:
                offset = np.array([float(v) for v in tok[1:]])
            except ValueError:
                return None
        if not (tok and tok[0] == "CHANNELS"):
            header.append(ln)
            continue
        chans = tok[2:]
        try:
            if int(tok[1]) != len(chans):
                return None
        except ValueError:
            return None
        pos = {c[0].upper(): n_old + i for i, c in enumerate(chans) if c.lower().endswith("position")}
        rot = [(c[0].upper(), n_old + i) for i, c in enumerate(chans) if c.lower().endswith("rotation")]
        is_root = not sources
        if len(pos) + len(rot) != len(chans) or len(rot) > 3 or len({a for a, _ in rot}) != len(rot):
            return None
        if pos and sorted(pos) != ["X", "Y", "Z"]:
            return None
        if is_root:
            if not pos:
                return None
            needed |= [c[0].upper() for c in chans if c.lower().endswith("position")] != ["X", "Y", "Z"]
            sources += [pos["X"], pos["Y"], pos["Z"]]
        elif pos:
            moved[joint] = ([pos["X"], pos["Y"], pos["Z"]], offset)
            needed = True
        axes = [a for a, _ in rot] + [a for a in "XYZ" if a not in {a for a, _ in rot}]
        needed |= len(rot) < 3
        sources += [c for _, c in rot] + [None] * (3 - len(rot))
        indent = ln[: len(ln) - len(ln.lstrip())]
        kinds = (["Xposition", "Yposition", "Zposition"] if is_root else []) + [f"{a}rotation" for a in axes]
        header.append(f"{indent}CHANNELS {len(kinds)} {' '.join(kinds)}")
        n_old += len(chans)
    if not needed:
        return None
    data_start = next((i + 1 for i in range(m, len(lines)) if lines[i].strip().startswith("Frame Time")), None)
    if data_start is None:
        return None
    body, rows = [], []
    for k, ln in enumerate(lines[data_start:]):
        vals = ln.split()
        if not vals:
            continue
        if len(vals) != n_old:
            raise FormatError(path, f"malformed MOTION data: frame {k} (counting from 0) has {len(vals)} values, "
                                    f"the hierarchy declares {n_old} channels")
        body.append(" ".join("0" if src is None else vals[src] for src in sources))
        rows.append(vals)
    notes, translations = [], {}
    if moved:
        try:
            data = np.array(rows, dtype=float).reshape(len(rows), n_old)
        except ValueError as e:
            raise FormatError(path, f"malformed MOTION data: {e}") from None
        for name, (cols, off) in moved.items():
            values = data[:, cols]
            # Writers disagree on whether these channels hold the joint's translation (near its OFFSET)
            # or a displacement added to the OFFSET (near zero): take whichever the data is near.
            mean = values.mean(axis=0) if len(values) else np.zeros(3)
            translations[name] = values if np.linalg.norm(mean - off) <= np.linalg.norm(mean) else values + off
        notes.append(f"position channels of joints {', '.join(moved)} applied as their translations")
    if any(src is None for src in sources):
        notes.append("joints with fewer than 3 rotation channels padded with zero rotations")
    return _Layout("\n".join(header + lines[m:data_start] + body) + "\n", notes, translations)


def _check_hierarchy(path: Path, text: str) -> None:
    """Refuse, naming the line, what pybvh would read wrong or report in Python's words: unbalanced braces
    (a missing ``}`` hangs the next joints elsewhere), a joint name given twice, an OFFSET that is not three
    finite numbers, a CHANNELS count that is not a whole number or disagrees, a bad ``Frames:`` or ``Frame
    Time:`` line."""
    lines = text.splitlines()
    depth, names, motion = 0, {}, None
    for i, ln in enumerate(lines, start=1):
        tok = ln.split()
        if not tok:
            continue
        key = tok[0].upper()
        if key == "MOTION":
            motion = i
            break
        if key in ("ROOT", "JOINT"):
            name = " ".join(tok[1:])
            if name in names:
                raise FormatError(path, f"line {i}: joint {name!r} appears twice (first on line {names[name]}); "
                                        "joint names must be unique")
            names[name] = i
        elif key == "OFFSET":
            try:
                values = [float(v) for v in tok[1:]]
            except ValueError:
                values = []
            if len(values) != 3 or not all(np.isfinite(values)):
                raise FormatError(path, f"line {i}: OFFSET must be three finite numbers, got {' '.join(tok[1:])[:60]!r}")
        elif key == "CHANNELS":
            if len(tok) < 2 or not tok[1].isdigit() or int(tok[1]) != len(tok) - 2:
                raise FormatError(path, f"line {i}: CHANNELS must give its count and then that many channel names")
        depth += ln.count("{") - ln.count("}")
        if depth < 0:
            raise FormatError(path, f"line {i}: a '}}' closes no joint")
    if motion is None:
        return  # pybvh says what is missing
    if depth != 0:
        raise FormatError(path, f"line {motion}: the HIERARCHY ends with {depth} joint(s) not closed by '}}' (a "
                                "truncated or hand-edited file?)")
    for i, ln in enumerate(lines[motion:motion + 3], start=motion + 1):
        label, _, value = ln.partition(":")
        if label.strip().lower() == "frames" and not value.strip().isdigit():
            raise FormatError(path, f"line {i}: Frames must be a whole number, got {value.strip()[:40]!r}")
        if label.strip().lower() == "frame time":
            try:
                ok = float(value) > 0 and np.isfinite(float(value))
            except ValueError:
                ok = False
            if not ok:
                raise FormatError(path, f"line {i}: Frame Time must be a positive number of seconds, got "
                                        f"{value.strip()[:40]!r}")


def _parse(path: Path):
    """pybvh's Bvh for ``path`` and the layout changes made for it (or None), every problem a FormatError."""
    import tempfile

    from pybvh import read_bvh_file

    if not path.is_file():
        raise FormatError(path, "no such file")
    layout = None
    source = path
    try:
        text = path.read_text()
        _check_hierarchy(path, text)
        layout = _normalised_channels(path, text)
        with warnings.catch_warnings(), tempfile.TemporaryDirectory() as tmp:
            warnings.simplefilter("ignore")
            if layout is not None or path.suffix != ".bvh":  # pybvh also insists on a lower-case ".bvh"
                source = Path(tmp) / "normalised.bvh"
                source.write_text(text if layout is None else layout.text)
            bvh = read_bvh_file(source, world_up="+y", warn_on_world_up_disagreement=False)
    except (ValueError, IndexError, KeyError, TypeError, OSError, UnicodeDecodeError) as e:
        msg = " ".join(str(e).split())
        for name in {str(path), str(source)}:
            msg = re.sub(r",? in file " + re.escape(name), "", msg).replace(name, "the file")
        # numpy's loadtxt speaks of rows and columns: say what that means in a BVH file.
        ragged = re.search(r"number of columns changed from (\d+) to (\d+) at row (\d+)", msg)
        if ragged:
            msg = (f"malformed MOTION data: frame {int(ragged[3]) - 1} (counting from 0) has {ragged[2]} values, "
                   f"the frames before it {ragged[1]}")
        elif "could not convert" in msg:
            msg = f"malformed MOTION data: {msg}"
        raise FormatError(path, msg or type(e).__name__) from None
    moving = [bvh.root_pos, bvh.joint_angles.reshape(bvh.frame_count, -1)]
    moving += list(layout.translations.values()) if layout else []
    bad = ~np.isfinite(np.concatenate(moving, axis=1)).all(axis=1)
    if bad.any():
        frames = np.flatnonzero(bad)
        raise FormatError(path, f"NaN or infinite values in {len(frames)} frame(s), first at frame {frames[0]} "
                                f"(counting from 0)")
    if not (bvh.frame_time > 0 and np.isfinite(bvh.frame_time)):
        raise FormatError(path, f"Frame Time must be positive, got {bvh.frame_time}")
    return bvh, layout


def _world_joint_positions(bvh, translations: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
    """(T, J, 3) world positions of the joints by the file's own FK, root OFFSET included.

    pybvh does the FK unless some joints carry translation channels (which it cannot hold); then it is
    done here, with those joints' per-frame translations in place of their OFFSETs.
    """
    if not translations:
        return bvh.joint_positions() + bvh.root.offset
    _, local = bvh.to_rotmat()
    n, nj = bvh.frame_count, bvh.joint_count
    pos = np.empty((n, nj, 3))
    rot = np.empty((n, nj, 3, 3))
    for j, name in enumerate(bvh.joint_names):  # parents come first
        node = bvh.nodes[bvh.node_index[name]]
        if node.parent is None:
            pos[:, j] = bvh.root_pos + node.offset
            rot[:, j] = local[:, j]
            continue
        p = bvh.joint_index[node.parent.name]
        step = translations.get(name, node.offset)
        pos[:, j] = pos[:, p] + np.einsum("tij,tj->ti", rot[:, p], np.broadcast_to(step, (n, 3)))
        rot[:, j] = rot[:, p] @ local[:, j]
    return pos


def _rest_joint_positions(bvh) -> np.ndarray:
    return bvh.rest_pose_positions()[[bvh.node_index[name] for name in bvh.joint_names]]


def _world_rotation(bvh, joint: str, local: np.ndarray) -> np.ndarray:
    """(T, 3, 3) world rotation of ``joint``: the product of the local rotations from the root down."""
    chain = []
    node = bvh.nodes[bvh.node_index[joint]]
    while node is not None:
        chain.append(bvh.joint_index[node.name])
        node = node.parent
    rot = np.broadcast_to(np.eye(3), (local.shape[0], 3, 3)).copy()
    for j in reversed(chain):
        rot = rot @ local[:, j]
    return rot


# ----- the exact path: our own skeleton -------------------------------------------------------------
def _deixis_scale(bvh) -> float | None:
    """Metres per file unit if the file is on the deixis skeleton (names and offsets), else None."""
    h = humanoid()
    extra = set(bvh.joint_names) - set(h.body_names)  # the tip joints (files written before them have none)
    if not set(h.body_names) <= set(bvh.joint_names) or not extra <= set(TIP_JOINTS):
        return None
    ours = _deixis_offsets()
    theirs = np.stack([bvh.nodes[bvh.node_index[name]].offset for name in h.body_names])
    theirs = theirs.copy()
    theirs[0] = 0.0
    unit = np.linalg.norm(theirs) / np.linalg.norm(ours)
    if unit <= 0 or np.abs(theirs / unit - ours).max() > 1e-4:
        return None
    parents = _body_parents()
    for b, name in enumerate(h.body_names[1:], start=1):
        if bvh.nodes[bvh.node_index[name]].parent.name != h.body_names[parents[b]]:
            return None
    return float(1.0 / unit)


def _hinges_from_rotation(r: np.ndarray, joints: list[int]) -> np.ndarray:
    """Hinge angles (T, len(joints)) of one body from its local rotation (T, 3, 3) in our axes.

    Three hinges: x-y-z Euler angles, choosing between the two equivalent solutions the one inside the
    joint ranges (pybvh returns only the one with |y| <= 90 degrees). One hinge: the angle about its axis.
    """
    from pybvh.rotations import rotmat_to_euler

    h = humanoid()
    if len(joints) == 1:
        j = joints[0]
        k = int(np.argmax(np.abs(h.joint_axes[j])))
        a, b = [(1, 2), (2, 0), (0, 1)][k]  # rotation about axis k maps a -> b
        angle = np.arctan2(r[:, b, a], r[:, a, a])
        return (np.sign(h.joint_axes[j][k]) * angle)[:, None]
    e = rotmat_to_euler(r, "XYZ")
    alt = np.stack([e[:, 0] + np.pi, np.pi - e[:, 1], e[:, 2] + np.pi], axis=1)
    alt = (alt + np.pi) % (2 * np.pi) - np.pi
    lo, hi = h.joint_ranges[joints, 0], h.joint_ranges[joints, 1]

    def violation(x: np.ndarray) -> np.ndarray:
        return (np.maximum(lo - x, 0) + np.maximum(x - hi, 0)).sum(axis=1)

    return np.where((violation(alt) < violation(e) - 1e-9)[:, None], alt, e)


def _read_deixis(bvh, path: Path, metres_per_unit: float) -> MotionClip:
    from pybvh.rotations import euler_to_rotmat

    h = humanoid()
    col = bvh.joint_index
    orders = bvh.euler_orders
    c = BVH_FROM_OURS
    n = bvh.frame_count
    root_pos = (bvh.root_pos + bvh.root.offset) @ c * metres_per_unit
    joints = np.zeros((n, N_JOINTS))
    if all(o == EXPORT_ORDER for o in orders):
        # Our own channel layout: the angles are the hinge angles, verbatim.
        ang = bvh.joint_angles
        for j, b, slot, sign in _hinge_slots():
            joints[:, j] = sign * ang[:, col[h.body_names[b]], slot]
        root_rot = c.T @ euler_to_rotmat(ang[:, col["pelvis"]], EXPORT_ORDER) @ c
    else:
        # Re-ordered channels (another tool re-exported the skeleton): decompose the local rotations.
        _, local = bvh.to_rotmat()
        local = c.T @ local @ c
        for b, name in enumerate(h.body_names):
            js = [j for j, jb, _, _ in _hinge_slots() if jb == b]
            if js:
                joints[:, js] = _hinges_from_rotation(local[:, col[name]], js)
        root_rot = local[:, col["pelvis"]]
    return MotionClip(
        fps=1.0 / bvh.frame_time, root_pos=root_pos, root_quat=tf.mat_to_quat(root_rot), joints=joints,
        source=str(path), meta={"format": FORMAT_NAME, "rig": "deixis", "retargeted": False,
                                "metres_per_unit": metres_per_unit},
    )


# ----- the general path: retargeting ----------------------------------------------------------------
def _resample_tracks(points: np.ndarray, rot: np.ndarray, fps_in: float, fps_out: float, what: str = "the BVH"):
    """Key-point tracks (T, K, 3) linearly and rotations (T, 3, 3) by slerp at a new rate."""
    n = points.shape[0]
    duration = (n - 1) / fps_in
    t = np.arange(check_frames(duration, fps_out, f"resampling {what}")) / fps_out
    x = t * fps_in
    i0 = np.minimum(np.floor(x).astype(int), n - 1)
    i1 = np.minimum(i0 + 1, n - 1)
    a = x - i0
    pts = (1 - a)[:, None, None] * points[i0] + a[:, None, None] * points[i1]
    q = tf.mat_to_quat(rot)
    return pts, tf.quat_to_mat(tf.slerp(q[i0], q[i1], a))


def _retarget(bvh, path: Path, joint_map, fps, unit, up, progress, translations=None) -> MotionClip:
    names = bvh.joint_names
    rest_all = _rest_joint_positions(bvh)
    parents = {}
    for name in names:
        parent = bvh.nodes[bvh.node_index[name]].parent
        parents[name] = None if parent is None else parent.name
    choice = rt.detect_joint_map(names, joint_map, path, parents=parents,
                                 rest={name: rest_all[bvh.joint_index[name]] for name in names})
    jm, found = choice.joint_map, choice.found
    col = [bvh.joint_index[found[k]] for k in found]
    rest = {k: rest_all[bvh.joint_index[j]] for k, j in found.items()}
    axes = rt.source_axes(rest, up)
    rest_ours = {k: axes @ v for k, v in rest.items()}
    if unit is None:
        unit = rt.detect_unit(rest_ours)
    metres_per_unit = rt.metres_per_unit(unit)
    body_scale = float(rt.leg_length(rt.our_rest_key_points()) / (rt.leg_length(rest_ours) * metres_per_unit))
    scale = metres_per_unit * body_scale

    world = _world_joint_positions(bvh, translations)[:, col] @ axes.T * scale  # (T, K, 3) ours
    _, local = bvh.to_rotmat()
    hips_rot = axes @ _world_rotation(bvh, found["pelvis"], local) @ axes.T
    fps_in = 1.0 / bvh.frame_time
    fps_out = fps_in if fps is None else float(fps)
    if fps_out <= 0:
        raise DeixisError(f"fps must be positive, got {fps}")
    if fps is not None and abs(fps_out - fps_in) > 1e-9:
        world, hips_rot = _resample_tracks(world, hips_rot, fps_in, fps_out, str(path))
    targets = {k: world[:, i] for i, k in enumerate(found)}
    source_rest = {k: v * scale for k, v in rest_ours.items()}
    result = rt.retarget_key_points(targets, source_rest, hips_rot, progress=progress)
    meta: dict[str, Any] = {
        "format": "bvh",
        "retargeted": True,
        "retarget_error_m": result.error_m,
        "retarget_error_by_keypoint_m": result.error_by_key_m,
        "source_keypoint_distance_m": result.source_error_m,
        "source_keypoint_distance_by_keypoint_m": result.source_error_by_key_m,
        "forearm_direction_error_deg": result.forearm_error_deg,
        "joint_map": jm.name,
        "joint_map_keypoints": dict(found),
        "joint_map_chosen_by": choice.how,
        "joint_map_rules": dict(choice.rules),
        "joint_map_filled_by_matcher": list(choice.filled),
        "missing_key_points": [k for k in rt.KEY_POINTS if k not in found],
        "inferred_key_points": {k: why for k, why in rt.INFERRED_WHEN_MISSING.items() if k not in found},
        "unit": next((u for u, v in rt.UNITS.items() if v == metres_per_unit), f"{metres_per_unit} m"),
        "metres_per_unit": metres_per_unit,
        "body_scale": body_scale,
        "source_axes": axes.tolist(),
        "source_fps": fps_in,
        "ik_iterations_per_frame": result.iterations,
    }
    return MotionClip(fps=fps_out, root_pos=result.root_pos, root_quat=result.root_quat, joints=result.joints,
                      source=str(path), meta=meta)


def read_bvh(
    path: str | Path,
    joint_map: str | Path | Mapping | rt.JointMap | None = None,
    *,
    fps: float | None = None,
    unit: str | float | None = None,
    up: str | None = None,
    progress: bool | None = None,
) -> MotionClip:
    """Read a BVH file as a MotionClip on the humanoid.

    joint_map: None (the deixis skeleton is read exactly; any other is matched against the built-in
        maps, then read by the rig matcher of ``motion/rig_match.py``), a built-in map's name ("cmu",
        "mixamo", "anatomical", "deixis"), "auto" (the rig matcher only), a YAML file or a dict
        {our key point: BVH joint}.
    fps: resample the source to this rate before fitting (fewer frames, faster IK).
    unit: the file's length unit ("m", "cm", "mm", "inch" or metres per unit); detected if None.
    up: the file's up axis ("y", "z", "-z", ...); detected from the rest pose if None.
    progress: show a progress bar (default: for clips of 600 frames or more).
    """
    path = Path(path)
    bvh, layout = _parse(path)
    notes = layout.notes if layout else []
    clip = None
    if joint_map is None and up is None:
        deixis_scale = _deixis_scale(bvh)
        if deixis_scale is not None:
            metres = deixis_scale if unit is None else rt.metres_per_unit(unit)
            clip = _read_deixis(bvh, path, metres)
            clip = clip if fps is None else clip.resample(fps)
    if clip is None:
        clip = _retarget(bvh, path, joint_map, fps, unit, up, progress, layout.translations if layout else None)
    return clip.with_meta(bvh_notes=notes) if notes else clip
