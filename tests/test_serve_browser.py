"""`deixis serve` in a real browser: headless Chromium (software WebGL, SwiftShader) loads the page from
127.0.0.1 and its screenshot must show the character (a blob of its blue shirt) and the red target.

Needs Debian's `chromium` (apt-get install chromium; `.ci/run` installs it). Without it the test skips, except
on CI (CI=true), where it fails. Chromium may resolve no host but 127.0.0.1: the page needs nothing else.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from screen_checks import free_port, largest_blob, need, stop

pytest.importorskip("viser")


def chromium() -> str:
    return need("chromium", "chromium", "chromium-browser")


def screenshot(browser: str, url: str, out, budget_ms: int = 4000) -> subprocess.CompletedProcess:
    return subprocess.run(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
         f"--screenshot={out}", "--window-size=1024,768", f"--virtual-time-budget={budget_ms}",
         "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1", "--no-first-run", "--disable-extensions",
         f"--user-data-dir={out.parent / 'chromium-profile'}", url],
        capture_output=True, text=True, timeout=120)


@pytest.mark.slow  # a headless Chromium
def test_the_page_shows_the_character_pointing(tmp_path):
    browser = chromium()
    port = free_port()
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    started = time.perf_counter()
    server = subprocess.Popen([sys.executable, "-m", "deixis.cli", "serve", "amp-fr", "--port", str(port),
                               "--seconds", "90"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = server.stdout.readline()
        assert f"http://127.0.0.1:{port}" in line, line + server.stderr.read()
        ready = time.perf_counter() - started
        shot = tmp_path / "shot.png"
        result = None
        for budget in (4000, 12000, 25000):  # a slow machine: give the page longer to build its scene
            result = screenshot(browser, f"http://127.0.0.1:{port}", shot, budget)
            if shot.exists():
                import imageio.v3 as iio

                image = iio.imread(shot)[..., :3].astype(int)
                r, g, b = image[..., 0], image[..., 1], image[..., 2]
                # cloth 0.25 0.40 0.65, shaded (as pale as 181 199 230 where the sky light is brightest).
                # Left of viser's panel (x >= 689), whose buttons are this blue before the page is connected.
                shirt = largest_blob(((b > r + 35) & (b > g + 20) & (b > 120))[:, :680])
                target = largest_blob((r > 150) & (g < 90) & (b < 90))  # 242 38 26 (not the orange of a notice)
                if shirt >= 800 and target >= 60:
                    break
        assert shot.exists(), f"no screenshot: {result.stderr[-1000:]}"
        print(f"server ready after {ready:.1f} s, screenshot after {time.perf_counter() - started:.1f} s; "
              f"shirt blob {shirt} px, target blob {target} px")
        assert shirt >= 800, f"no character in the page's screenshot (largest blue blob {shirt} px)"
        assert target >= 60, f"no target in the page's screenshot (largest red blob {target} px)"
    finally:
        stop(server, timeout=20)
