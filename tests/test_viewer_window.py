"""`deixis view` in a real window: MuJoCo's passive viewer (GLFW) on a virtual X server (Xvfb), for a few
seconds. The policy must advance (the reward changes, the fingertip moves toward the target) and a screenshot
of the display must show the character and the target sphere.

Needs Xvfb and ImageMagick's `import` (Debian: apt-get install xvfb imagemagick; `.ci/run` installs them).
Without them the test skips, except on CI (CI=true), where it fails.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from screen_checks import largest_blob, need, on_ci, stop

from deixis.viewer import KEY_HELP

pytestmark = pytest.mark.slow  # a real X server and window

TARGET = (2.0, -0.9, 1.45)
#: What the window has to be on the screen: the target sphere's red and the character's blue shirt (sRGB 0-255).
TARGET_RED = (255 * 0.95, 255 * 0.15, 255 * 0.1)
SHIRT_BLUE = (255 * 0.25, 255 * 0.40, 255 * 0.65)


@pytest.fixture
def display():
    """A fresh Xvfb server; yields its DISPLAY (":N"), the number Xvfb picked itself (-displayfd)."""
    need("Xvfb", "xvfb")
    need("import", "imagemagick")
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(write)
    try:
        ready, _, _ = select.select([read], [], [], 30.0)
        number = os.read(read, 64).decode().strip() if ready else ""
        if not number:
            server.kill()
            message = f"Xvfb did not start: {server.communicate(timeout=10)[1].decode(errors='replace')[-500:]}"
            if on_ci():
                pytest.fail(message)
            pytest.skip(message)
        yield f":{number}"
    finally:
        os.close(read)
        stop(server)


def near(image: np.ndarray, rgb, tolerance: float) -> np.ndarray:
    return np.linalg.norm(image[..., :3].astype(float) - np.array(rgb), axis=-1) < tolerance


def test_view_runs_the_policy_in_a_real_window(display, synthetic_dataset, tmp_path):
    import imageio.v2 as imageio

    env = dict(os.environ, DISPLAY=display, MUJOCO_GL="glfw")
    env.pop("WAYLAND_DISPLAY", None)
    report, shot = tmp_path / "report.json", tmp_path / "shot.png"
    command = [sys.executable, "-m", "deixis.cli", "view", "amp-fr", "--target", *map(str, TARGET),
               "--dataset", str(synthetic_dataset.root), "--seconds", "6", "--report", str(report)]
    view = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output = []
    try:
        for line in view.stdout:  # the window is up once the keys are printed
            output.append(line)
            if line.startswith(KEY_HELP[:20]):
                break
        assert view.poll() is None, "deixis view ended before its window opened:\n" + "".join(output)
        time.sleep(3.0)  # a few frames in: a window frozen on its first frame would show the rest pose
        subprocess.run(["import", "-display", display, "-window", "root", str(shot)], env=env, check=True,
                       timeout=60, capture_output=True)
        # A deadlocked viewer never returns: it is killed, and the test fails, instead of hanging the suite.
        rest, _ = view.communicate(timeout=120)
        output.append(rest)
    finally:
        if view.poll() is None:
            view.kill()
            view.communicate()
    text = "".join(output)
    assert view.returncode == 0, text
    assert "Traceback" not in text and "Segmentation" not in text, text

    summary = json.loads(report.read_text())
    first, last = summary["first"], summary["last"]
    assert summary["frames"] >= 5, summary  # it kept drawing (a slow software GL still does a few per second)
    assert "amp-fr: your target, right hand, target (2.00, -0.90, 1.45) m" in last["status"]
    assert last["reward"] != first["reward"] and last["best_reward"] > first["reward"] + 0.05, summary
    assert last["fingertip_to_target_m"] < first["fingertip_to_target_m"] - 0.1, summary  # toward the target
    assert 5.5 < summary["seconds"] < 60

    image = imageio.imread(shot)[..., :3]
    assert image.shape[:2] == (800, 1280)
    assert image.reshape(-1, 3).std(axis=0).max() > 20  # not a blank (black, or sky-only) screen
    assert largest_blob(near(image, TARGET_RED, 45)) >= 80, "the target sphere is not in view"
    assert largest_blob(near(image, SHIRT_BLUE, 40)) >= 300, "the character is not in view"


def test_without_xvfb_it_skips_but_fails_on_ci(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda tool: None)
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="apt-get install xvfb"):
        need("Xvfb", "xvfb")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI must run this test"):
        need("Xvfb", "xvfb")
