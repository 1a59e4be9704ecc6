"""How long `deixis serve` takes to show a pointing character in a browser, against how long the browser takes
to show a page at all.

A browser already open (headless Chromium, software WebGL, driven over the DevTools protocol on 127.0.0.1), as
a user's would be. Each repeat measures, with a clock started just before the page is asked for:

- ``blank``: a tiny static page (served here): the browser's own navigation and first paint;
- ``viser_empty``: viser's own page with an empty scene (a bare ``viser.ViserServer``): until its first WebGL
  frame (the orientation axes in the lower-left corner) and until it is connected (its panel says so): the part
  of the start that is viser's and the browser's;
- ``serve``: ``deixis serve`` launched with its clock started at launch: its URL read, the page opened, and
  screenshots taken until the first WebGL frame, the character (a blob of its blue shirt) and the character
  pointing (the yellow pointing ray reaching the red target).

Medians over the repeats go to benchmarks/results/serve_start.json, with every repeat's numbers. Software WebGL
on the CPU is far slower than a browser with a GPU: read ``serve`` against ``viser_empty`` and ``blank``.

    MUJOCO_GL=egl python benchmarks/serve_start.py [--repeats 3] [--seconds 10] [--port 8790]
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import http.server
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np

BLANK_PAGE = b"<!doctype html><html><body style='margin:0;background:#1f5eea'>deixis</body></html>"
TIMEOUT_S = 60.0
SHIRT_PX, TARGET_PX, RAY_PX = 800, 60, 40
#: The ray counts as reaching the target when one of its pixels lies this close to the target's centre: about
#: 5 degrees of pointing angle in the page's first view (the target 2.6 m from the camera, ~3 mm a pixel there).
REACH_PX = 50.0
RAY_LENGTH_PX = 100.0
#: viser's panel (right) has blue buttons before it is connected: the shirt is looked for left of it.
PANEL_LEFT_PX = 680


def read_rgb(png: bytes) -> np.ndarray:
    import imageio.v3 as iio

    return iio.imread(io.BytesIO(png))[..., :3].astype(int)


def largest_blob(mask: np.ndarray) -> np.ndarray:
    """The largest 4-connected blob of ``mask``, as a mask."""
    from scipy import ndimage

    labels, n = ndimage.label(mask)
    if n == 0:
        return np.zeros_like(mask)
    return labels == 1 + int(np.argmax(np.bincount(labels.ravel())[1:]))


def first_frame_drawn(image: np.ndarray) -> bool:
    """viser's orientation axes (red, green and blue, lower left) are in the WebGL canvas: its first frame."""
    r, g, b = (image[-100:, :100, k] for k in range(3))
    axes = ((r > 180) & (g < 100) & (b < 100), (g > 150) & (r < 100) & (b < 100), (b > 180) & (r < 100) & (g < 150))
    return all(int(axis.sum()) >= 20 for axis in axes)


def character_state(image: np.ndarray) -> tuple[int, bool]:
    """The shirt blob's size (px) and whether the pointing ray reaches the target."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    cloth = (b > r + 50) & (b > g + 25) & (b > 120)  # 0.25 0.40 0.65, shaded
    cloth[:, PANEL_LEFT_PX:] = False
    shirt = int(largest_blob(cloth).sum())
    target = largest_blob((r > 150) & (g < 90) & (b < 90))  # 242 38 26
    ray = (r > 200) & (g > 150) & (b < 100)  # 255 204 0
    ray[-100:, :100] = False  # the orientation axes' yellow centre
    if target.sum() < TARGET_PX or ray.sum() < RAY_PX:
        return shirt, False
    # A line (thin, anti-aliased: in pieces) from far off up to the target.
    distance = np.sqrt(((np.argwhere(ray) - np.argwhere(target).mean(0)) ** 2).sum(1))
    return shirt, bool((distance <= REACH_PX).sum() >= 5 and distance.max() >= RAY_LENGTH_PX)


class LineReader:
    """A process's stdout lines, each with the seconds since ``started``, read on a thread."""

    def __init__(self, process: subprocess.Popen, started: float):
        self.lines: list[tuple[float, str]] = []
        self._thread = threading.Thread(target=self._read, args=(process, started), daemon=True)
        self._thread.start()

    def _read(self, process, started) -> None:
        for line in process.stdout:
            self.lines.append((time.perf_counter() - started, line.rstrip("\n")))

    def wait_for(self, count: int, timeout: float) -> None:
        deadline = time.perf_counter() + timeout
        while len(self.lines) < count and time.perf_counter() < deadline and self._thread.is_alive():
            time.sleep(0.01)


class Browser:
    """Headless Chromium with software WebGL, one page driven over the DevTools protocol."""

    def __init__(self, devtools_port: int):
        self.devtools_port = devtools_port
        self.profile = tempfile.mkdtemp(prefix="deixis-chromium-")
        self.process = subprocess.Popen(
            [shutil.which("chromium"), "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader",
             "--enable-unsafe-swiftshader", "--window-size=1024,768", f"--remote-debugging-port={devtools_port}",
             "--remote-debugging-address=127.0.0.1", "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
             "--no-first-run", "--disable-extensions", f"--user-data-dir={self.profile}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self._ids = iter(range(1, 10**9))
        self.shots: Path | None = None  # where to keep the screenshot that first showed each mark (--shots)

    async def connect(self) -> None:
        import websockets

        for _ in range(200):
            try:
                pages = json.load(urllib.request.urlopen(f"http://127.0.0.1:{self.devtools_port}/json", timeout=1))
                page = next(p for p in pages if p["type"] == "page")
                break
            except (OSError, StopIteration, ValueError):
                await asyncio.sleep(0.1)
        self.ws = await websockets.connect(page["webSocketDebuggerUrl"], max_size=None)

    async def call(self, method: str, **params) -> dict:
        i = next(self._ids)
        await self.ws.send(json.dumps({"id": i, "method": method, "params": params}))
        while True:
            reply = json.loads(await self.ws.recv())
            if reply.get("id") == i:
                return reply.get("result", {})

    async def screenshot(self) -> np.ndarray | None:
        shot = await self.call("Page.captureScreenshot", format="png")
        return read_rgb(base64.b64decode(shot["data"])) if "data" in shot else None

    async def reset(self) -> None:
        await self.call("Page.navigate", url="about:blank")
        await asyncio.sleep(1.0)

    def close(self) -> None:
        self.process.terminate()
        try:
            self.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.process.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


async def poll(browser: Browser, started: float, marks: dict, wanted: tuple[str, ...], seen) -> None:
    """Screenshots every 0.1 s until each name in ``wanted`` has been seen (``seen(image)``: the names it shows);
    the seconds since ``started`` of the first screenshot that showed each go into ``marks``."""
    image = None
    while time.perf_counter() - started < TIMEOUT_S and any(name not in marks for name in wanted):
        image = await browser.screenshot()
        now = time.perf_counter() - started  # when the screenshot came back: the browser had drawn it by then
        if image is not None:
            for name in seen(image):
                if name not in marks and browser.shots is not None:
                    import imageio.v3 as iio

                    iio.imwrite(browser.shots / f"{len(list(browser.shots.iterdir())):03d}_{name[:-2]}.png",
                                image.astype(np.uint8))
                marks.setdefault(name, now)
        await asyncio.sleep(0.1)
    if image is not None and browser.shots is not None and any(name not in marks for name in wanted):
        import imageio.v3 as iio

        iio.imwrite(browser.shots / f"{len(list(browser.shots.iterdir())):03d}_timed_out.png", image.astype(np.uint8))


def serve_blank_page() -> tuple[http.server.HTTPServer, str]:
    class Page(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(BLANK_PAGE)))
            self.end_headers()
            self.wfile.write(BLANK_PAGE)

        def log_message(self, *args):
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Page)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


def page_blue(image: np.ndarray) -> bool:
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return int(((b > 200) & (r < 60)).sum()) > 0.5 * image.shape[0] * image.shape[1]


async def time_blank(browser: Browser, url: str) -> dict:
    await browser.reset()
    marks: dict = {}
    started = time.perf_counter()
    await browser.call("Page.navigate", url=url)
    await poll(browser, started, marks, ("painted_s",), lambda image: ["painted_s"] * page_blue(image))
    return marks


async def time_viser_empty(browser: Browser, port: int) -> dict:
    await browser.reset()
    server = subprocess.Popen([sys.executable, "-c", "import sys, time, viser\n"
                               f"viser.ViserServer(host='127.0.0.1', port={port}, verbose=False)\n"
                               "print('ready', flush=True)\ntime.sleep(120)"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        server.stdout.readline()
        marks: dict = {}
        started = time.perf_counter()
        await browser.call("Page.navigate", url=f"http://127.0.0.1:{port}")
        await poll(browser, started, marks, ("first_frame_s",),
                   lambda image: ["first_frame_s"] * first_frame_drawn(image))
        # Connected to the server (the panel's status says so): the page is ready to draw a scene.
        while "connected_s" not in marks and time.perf_counter() - started < TIMEOUT_S:
            text = await browser.call("Runtime.evaluate", expression="document.body.innerText", returnByValue=True)
            if "Connected" in str(text.get("result", {}).get("value", "")):
                marks["connected_s"] = time.perf_counter() - started
            await asyncio.sleep(0.05)
        return marks
    finally:
        server.terminate()
        server.wait(timeout=20)


async def time_serve(browser: Browser, port: int, policy: str, seconds: float) -> dict:
    await browser.reset()
    started = time.perf_counter()
    server = subprocess.Popen([sys.executable, "-m", "deixis.cli", "serve", policy, "--port", str(port),
                               "--seconds", str(seconds)], stdout=subprocess.PIPE, text=True)
    out = LineReader(server, started)
    try:
        out.wait_for(1, TIMEOUT_S)
        if not out.lines:
            raise SystemExit(f"deixis serve printed no URL (exit status {server.poll()})")
        marks: dict = {"url_s": out.lines[0][0]}
        await browser.call("Page.navigate", url=f"http://127.0.0.1:{port}")
        marks["navigated_s"] = time.perf_counter() - started
        await poll(browser, started, marks, ("first_frame_s", "character_s", "pointing_s"), serve_page_shows)
        if "character_s" in marks:  # against viser_empty's connected_s: the page's own part
            marks["page_to_character_s"] = marks["character_s"] - marks["navigated_s"]
        server.wait(timeout=seconds + TIMEOUT_S)
    finally:
        if server.poll() is None:
            server.terminate()
            server.wait(timeout=20)
    out.wait_for(2, 5.0)
    marks["server_output"] = [line for _, line in out.lines]
    return marks


def serve_page_shows(image: np.ndarray) -> list[str]:
    """The marks that a screenshot of deixis serve's page shows (none but in viser's drawn canvas: the blue of
    an error page's button is no shirt)."""
    if not first_frame_drawn(image):
        return []
    shirt, pointing = character_state(image)
    character = shirt >= SHIRT_PX
    return ["first_frame_s"] + ["character_s"] * character + ["pointing_s"] * (character and pointing)


def median_of(runs: list[dict], key: str) -> float | None:
    values = [run[key] for run in runs if run.get(key) is not None]
    return statistics.median(values) if len(values) == len(runs) else None


async def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--port", type=int, default=8790)
    parser.add_argument("--devtools-port", type=int, default=9333)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=10.0, help="how long each server simulates")
    parser.add_argument("--policy", default="amp-fr")
    parser.add_argument("--out", default="benchmarks/results/serve_start.json")
    parser.add_argument("--shots", default=None, help="a folder to keep the screenshot that first showed each mark")
    args = parser.parse_args()
    browser = Browser(args.devtools_port)
    if args.shots:
        browser.shots = Path(args.shots)
        browser.shots.mkdir(parents=True, exist_ok=True)
    blank_server, blank_url = serve_blank_page()
    runs = []
    load_before = os.getloadavg()[0]
    try:
        await browser.connect()
        await browser.call("Page.enable")
        for repeat in range(args.repeats):
            run = {"blank": await time_blank(browser, blank_url),
                   "viser_empty": await time_viser_empty(browser, args.port + 1),
                   "serve": await time_serve(browser, args.port, args.policy, args.seconds)}
            runs.append(run)
            print(f"repeat {repeat + 1}: " + json.dumps({k: {m: round(v, 2) for m, v in marks.items()
                                                             if isinstance(v, float)} for k, marks in run.items()}),
                  flush=True)
        version = (await browser.call("Browser.getVersion")).get("product", "")
        await browser.ws.close()
    finally:
        browser.close()
        blank_server.shutdown()
    serve_runs = [run["serve"] for run in runs]
    result = {
        "browser": f"headless {version}, software WebGL (SwiftShader), 1024x768, already open",
        "cpu_cores": os.cpu_count(),
        "load_average_1min": {"before": load_before, "after": os.getloadavg()[0]},
        "policy": args.policy,
        "repeats": args.repeats,
        "median_s": {
            "blank_page_painted": median_of([run["blank"] for run in runs], "painted_s"),
            "viser_empty_page_first_frame": median_of([run["viser_empty"] for run in runs], "first_frame_s"),
            "viser_empty_page_connected": median_of([run["viser_empty"] for run in runs], "connected_s"),
            **{f"serve_{key[:-2]}": median_of(serve_runs, key)
               for key in ("url_s", "first_frame_s", "character_s", "pointing_s", "page_to_character_s")},
        },
        "note": "serve_* from the launch of `deixis serve`, except serve_page_to_character; that one, blank_page_*"
                " and viser_empty_* from the page's request",
        "runs": runs,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result["median_s"], indent=2))
    print(serve_runs[-1]["server_output"][-1] if serve_runs[-1]["server_output"] else "")


if __name__ == "__main__":
    asyncio.run(main())
