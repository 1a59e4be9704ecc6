"""`deixis generate`'s BVH in Blender itself, imported by `examples/blender_import_bvh.py` with the settings that
docs/outputs.md gives: the scene's rate is the file's exactly, its frames are exactly the file's (the file's
time t on frame 1 + t x fps), the eye and fingertip bones sit where the simulation has them (in Blender's axes),
and the eye-fingertip angle to the target, frame by frame, is the one the npz records.

Needs Blender (Debian: apt-get install blender; `.ci/run` installs it). Without it the test skips, except on CI
(CI=true), where it fails.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from screen_checks import need

from deixis import cli
from deixis.body import humanoid
from deixis.motion import io

pytestmark = pytest.mark.slow  # Blender starts in 5-20 s

SCRIPT = Path(__file__).resolve().parents[1] / "examples" / "blender_import_bvh.py"
TARGET = (2.0, -0.9, 1.45)
APEX_AT = 1.2


def test_blender_imports_the_gesture_on_time_and_on_target(tmp_path, capsys):
    blender = need("blender", "blender")
    for out in (tmp_path / "g.bvh", tmp_path / "g.npz"):
        assert cli.main(["generate", "--target", *map(str, TARGET), "--apex-at", str(APEX_AT),
                         "--out", str(out)]) == 0, capsys.readouterr().err
    report = tmp_path / "blender.json"
    run = subprocess.run([blender, "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python",
                          str(SCRIPT), "--", str(tmp_path / "g.bvh"), "--target", *map(str, TARGET),
                          "--json", str(report)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    theirs = json.loads(report.read_text())
    ours = io.load(tmp_path / "g.npz")
    assert theirs["fps"] == 30.0  # exactly: an apex at 1.2 s is not shown at 1.54 s
    assert (theirs["frame_start"], theirs["frame_end"]) == (1, ours.n_frames)
    pose, h = ours.fk(), humanoid()
    for bone, site in (("eye", "eye"), ("right_fingertip", "right_fingertip")):
        x, y, z = pose.site_pos[:, h.site(site)].T
        np.testing.assert_allclose(theirs["tracks"][bone], np.stack([y, -x, z], axis=1), atol=1e-4)
    np.testing.assert_allclose(theirs["target"], [TARGET[1], -TARGET[0], TARGET[2]])
    # The angle Blender's bones give is the npz's (anywhere aims by the eye-fingertip rule), at every frame.
    assert ours.meta["pointing_rule"] == "eye_fingertip"
    np.testing.assert_allclose(theirs["angles_deg"], ours.meta["pointing_angle_deg"], atol=0.01)
    # At the apex (file time 1.2 s, Blender frame 1 + 1.2 x 30 = 37) it points within a few degrees.
    apex_frame = 1 + round(APEX_AT * theirs["fps"])
    assert theirs["angles_deg"][apex_frame - 1] < 3.0
    assert f"frames 1-{ours.n_frames} at 30 fps" in run.stdout
