"""`deixis generate`'s BVH as another tool reads it: bvhio (an independent PyPI reader, not the pybvh our importer
uses) parses the file and does its own forward kinematics. Its eye and fingertip must be where the simulation
has them, its frame rate exactly `--fps`, and the stroke's apex at `--apex-at`."""

import bvhio
import numpy as np
import pytest

from deixis import cli
from deixis.motion import io
from deixis.motion.bvh import BVH_FROM_OURS

TARGET = (2.0, -0.9, 1.45)
APEX_AT = 1.2


@pytest.mark.parametrize("fps", [30, 60])
def test_another_reader_sees_our_eye_fingertip_rate_and_apex(tmp_path, capsys, fps):
    flags = ["generate", "--target", *map(str, TARGET), "--apex-at", str(APEX_AT), "--fps", str(fps)]
    for out in (tmp_path / "g.bvh", tmp_path / "g.npz"):
        assert cli.main([*flags, "--out", str(out)]) == 0, capsys.readouterr().err
    ours = io.load(tmp_path / "g.npz")
    pose = ours.fk()
    from deixis.body import humanoid

    h = humanoid()
    container = bvhio.readAsBvh(str(tmp_path / "g.bvh"))
    assert 1.0 / container.FrameTime == fps  # exactly: Blender's "Update Scene FPS" then sets fps, fps_base 1
    assert container.FrameCount == ours.n_frames
    root = bvhio.readAsHierarchy(str(tmp_path / "g.bvh"))
    joints = {joint.Name: joint for joint, _, _ in root.layout()}
    assert {"head_top", "eye", "right_fingertip", "left_fingertip"} <= set(joints)
    theirs = {name: np.empty((ours.n_frames, 3)) for name in ("eye", "right_fingertip", "head_top")}
    for frame in range(ours.n_frames):
        root.loadPose(frame)
        for name, track in theirs.items():
            p = joints[name].PositionWorld
            track[frame] = (p.x, p.y, p.z)
    for name in ("eye", "right_fingertip"):
        expected = pose.site_pos[:, h.site(name)] @ BVH_FROM_OURS.T  # our world in BVH axes (Y up)
        np.testing.assert_allclose(theirs[name], expected, atol=1e-4)
    # The head top is the head sphere's top: 10 cm above its centre, the centre 13 cm above the neck joint.
    assert theirs["head_top"][0, 1] == pytest.approx(pose.body_pos[0, h.body("neck"), 2] + 0.23, abs=1e-4)
    # The apex by the reader's own kinematics: where the fingertip's speed, after its peak, first falls under 5 %
    # of the peak (our definition, on the segmenter's smoothed speed, lands within a frame or two of it).
    speed = np.linalg.norm(np.diff(theirs["right_fingertip"], axis=0), axis=1) * fps
    peak = int(np.argmax(speed))
    apex = peak + int(np.flatnonzero(speed[peak:] < 0.05 * speed[peak])[0])
    assert apex / fps == pytest.approx(APEX_AT, abs=0.1)
    # The character stands still until the target's onset, and moves after it.
    onset = int(round(ours.targets[0].onset * fps))
    assert speed[: onset - 1].max() < 1e-6 < speed[onset:peak + 1].max()
