"""`deixis view` in a real window: MuJoCo's passive viewer (GLFW) on a virtual X server (Xvfb), for a few
seconds. The policy must advance (the reward changes, the fingertip moves toward the target) on the wall clock
(a slow software GL drops drawn frames; the motion keeps time, or the window says it cannot), and screenshots
of the display, taken from the start as fast as they come, must show the character and the target sphere in
every picture the window draws, from its first on. `--clip` mode plays a generated file with its own status line
and keys.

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
import threading
import time

import numpy as np
import pytest
from screen_checks import largest_blob, need, on_ci, stop

from deixis.outputs.live import CLIP_KEY_HELP, KEY_HELP
from deixis.outputs.viewer import REALTIME_ENOUGH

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


def screenshot(display, env, path):
    subprocess.run(["import", "-display", display, "-window", "root", str(path)], env=env, check=True, timeout=60,
                   capture_output=True)
    return path


def rgb(path) -> np.ndarray:
    import imageio.v2 as imageio

    image = imageio.imread(path)
    return np.repeat(image[..., None], 3, axis=-1) if image.ndim == 2 else image[..., :3]  # a blank screen is grey


def blank(path) -> bool:
    return rgb(path).reshape(-1, 3).std(axis=0).max() <= 20  # black, or sky only


def complete(path) -> bool:
    """A picture with MuJoCo's textures drawn: its top right (right of the status line) is the blue sky, not the
    white of a render before its skybox is up."""
    top = rgb(path)[:40, 600:850].reshape(-1, 3).astype(float)
    top = top[top.sum(axis=1) > 30]  # the drawn part of the window
    return len(top) > 0 and top[:, 2].mean() - top[:, 0].mean() > 28 and top.mean() < 235


def run_view(display, args, shots, tmp_path):
    """Run `deixis view ARGS --report` in the window. From the moment it starts, screenshot the display as fast
    as ImageMagick can, until the window's first complete picture is up (MuJoCo's textures drawn) after its
    keys are printed; then again after each of ``shots`` seconds. Returns the report, every screenshot in which
    the window had drawn the model (the "loading" screens before it are blank), and the output."""
    env = dict(os.environ, DISPLAY=display, MUJOCO_GL="glfw")
    env.pop("WAYLAND_DISPLAY", None)
    report = tmp_path / "report.json"
    command = [sys.executable, "-m", "deixis.cli", "view", *map(str, args), "--report", str(report)]
    view = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output, early = [], []
    keys_printed, stop_early = threading.Event(), threading.Event()

    def screenshots_from_the_start():
        for k in range(600):
            if stop_early.is_set():
                return
            try:
                early.append(screenshot(display, env, tmp_path / f"early{k:03d}.png"))
            except subprocess.CalledProcessError:  # no window mapped yet
                pass
            if keys_printed.is_set() and early and complete(early[-1]):
                return
            time.sleep(0.1)  # leave the window's software GL some of the CPU

    shooter = threading.Thread(target=screenshots_from_the_start, daemon=True)
    shooter.start()
    images = []
    try:
        for line in view.stdout:  # the window is up, on its first frame, once the keys are printed
            output.append(line)
            if line.startswith((KEY_HELP[:20], CLIP_KEY_HELP[:20])):
                break
        keys_printed.set()
        assert view.poll() is None, "deixis view ended before its window opened:\n" + "".join(output)
        shooter.join(timeout=120)
        stop_early.set()
        images = [path for path in early if not blank(path)]
        for k, wait in enumerate(shots):
            time.sleep(wait)
            images.append(screenshot(display, env, tmp_path / f"shot{k}.png"))
        # A deadlocked viewer never returns: it is killed, and the test fails, instead of hanging the suite.
        rest, _ = view.communicate(timeout=120)
        output.append(rest)
    finally:
        stop_early.set()
        if view.poll() is None:
            view.kill()
            view.communicate()
    text = "".join(output)
    assert view.returncode == 0, text
    assert "Traceback" not in text and "Segmentation" not in text, text
    assert len(images) > len(shots), "no screenshot caught the window's first pictures"
    return json.loads(report.read_text()), images, text


def assert_shows_target_and_character(path):
    image = rgb(path)
    assert image.shape[:2] == (800, 1280)
    assert not blank(path), path.name
    assert largest_blob(near(image, TARGET_RED, 45)) >= 80, f"{path.name}: the target sphere is not in view"
    assert largest_blob(near(image, SHIRT_BLUE, 40)) >= 300, f"{path.name}: the character is not in view"


def assert_keeps_time(summary):
    """The motion follows the wall clock: a window drawing under the control rate advances several steps a
    frame (it drops frames, not slows the motion), and the status line says when it still lags."""
    dt = 1 / 30
    assert summary["motion_seconds"] == pytest.approx(summary["real_time_factor"] * summary["seconds"], rel=1e-3)
    if summary["frames_per_second"] < 20:
        assert summary["motion_seconds"] > 1.3 * (summary["frames"] - 1) * dt, summary
    status = summary["last"]["status"]
    assert "frames/s" in status
    if summary["recent"]["real_time_factor"] < REALTIME_ENOUGH:
        assert f"motion at {summary['recent']['real_time_factor']:.2f}x real time" in status, summary
    else:
        assert "motion in real time" in status, summary


def test_view_runs_the_policy_in_a_real_window(display, synthetic_dataset, tmp_path):
    summary, shots, _ = run_view(display, ["amp-fr", "--target", *TARGET, "--dataset", synthetic_dataset.root,
                                           "--seconds", "12"], [2.0], tmp_path)
    first, last = summary["first"], summary["last"]
    assert summary["frames"] >= 5, summary  # it kept drawing (a slow software GL still does a few per second)
    assert "amp-fr: your target, right hand, target (2.00, -0.90, 1.45) m" in last["status"]
    assert last["reward"] != first["reward"] and last["best_reward"] > first["reward"] + 0.05, summary
    assert last["fingertip_to_target_m"] < first["fingertip_to_target_m"] - 0.1, summary  # toward the target
    assert 11.5 < summary["seconds"] < 60
    assert "Up / Down" in summary["keys"]
    assert_keeps_time(summary)
    # The first frame's camera frames the character at rest and the target (view_camera of both).
    from deixis.body import humanoid
    from deixis.outputs.viewer import view_camera

    h = humanoid()
    chest = h.fk(*h.standing_root(), h.rest_pose()).body_pos[h.body("chest")]
    lookat, distance, azimuth, _ = view_camera(chest, np.array(TARGET))
    camera = summary["camera"]
    np.testing.assert_allclose(camera["lookat"], lookat, atol=0.02)
    assert camera["distance"] == pytest.approx(distance, rel=0.05) and camera["azimuth"] == pytest.approx(azimuth, abs=1)
    for shot in shots:  # the first frame already frames the character and the target, and later ones still do
        assert_shows_target_and_character(shot)


def test_view_clip_plays_a_generated_file_with_its_own_status_and_keys(display, tmp_path):
    from deixis import cli

    clip = tmp_path / "that.npz"
    # Longer than the 12 s the window plays, so that the clip's loop never brings its rest (no target yet) back
    # under the last shot: with the default 2.4 s it did whenever the first pictures took 2 s to come. And the
    # window plays 12 s, as the other views do, so that a first picture slow to come on a loaded machine still
    # leaves the window open for the shot after it (at 6 s the shot once came after the window had closed, beside
    # three trainings).
    assert cli.main(["generate", "--target", *map(str, TARGET), "--apex-at", "1.0", "--policy", "anywhere",
                     "--duration", "12", "--out", str(clip)]) == 0
    summary, shots, text = run_view(display, ["--clip", clip, "--seconds", "12"], [1.0], tmp_path)
    assert CLIP_KEY_HELP in text
    assert summary["keys"] == ["Space", "Backspace", "Tab / Shift+Tab"]  # no targets or hands to pick
    first, last = summary["first"]["status"], summary["last"]["status"]
    assert first.startswith("that.npz: t = 0.00 / ") and "rest" in first and "Up/Down" not in first + last
    assert summary["camera"]["lookat"][1] < -0.3  # framed with the file's target (on the right), before it shows
    # Later the arm moves, and the status line says in which phase, under the file's rule (anywhere's).
    if "right hand" in last:
        assert any(p in last for p in ("rising (apex at 1.00 s)", "holding (apex at 1.00 s)", "returning"))
        assert "eye-fingertip-target angle" in last and "forearm" not in last, last
    assert_keeps_time(summary)
    assert_shows_target_and_character(shots[-1])


def test_without_xvfb_it_skips_but_fails_on_ci(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda tool: None)
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="apt-get install xvfb"):
        need("Xvfb", "xvfb")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI must run this test"):
        need("Xvfb", "xvfb")
