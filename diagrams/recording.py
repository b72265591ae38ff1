"""The shelving motion as one self-contained HTML file (Drake's Meshcat recording), and
headless Chromium pictures of such a file.

- `record_html`: simulate a model with Meshcat recording (``StartRecording`` /
  ``StopRecording`` / ``PublishRecording``, then ``StaticHtml()``) and write the file, with the
  camera on the robot, the shelf and the book.
- `screenshot`: render a recording at a time of its motion to PNG (`find_chromium`).

Imports drake lazily and never imports torch.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from snmode_drake.fileio import write_atomic

#: camera for recordings and screenshots (m, world frame): in front of the shelf's opening (-y),
#: to the robot's right, looking at the middle of robot, table and shelf
CAMERA_POSITION = (0.8, -1.2, 0.7)
CAMERA_TARGET = (0.3, 0.05, 0.2)
#: Chromium flags that render Meshcat's WebGL headless on a CPU (DESIGN.md §8)
CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
)
#: the page's virtual time when the picture is taken (ms): the recording plays from its start,
#: so this is the time of the motion shown (the end, for a recording shorter than this)
SCREENSHOT_AT_MS = 15000
CHROMIUM_ENV = "SNMODE_CHROMIUM"
SCREENSHOT_SIZE = (1280, 800)
SCREENSHOT_TIMEOUT = 180.0


def record_html(model, out, *, duration: float = 8.0, scene: str = "shelving", **run_options):
    """Simulate ``model`` in ``scene`` with Meshcat recording and write the recording to
    ``out`` as one self-contained HTML file (written atomically). ``run_options`` go to
    `RolloutRunner.run` (``q0``, ``seed``, ``perturb_pose``, ...). Returns ``{"result",
    "bytes"}``."""
    from pydrake.geometry import Meshcat

    from diagrams.rollout import RolloutRunner

    meshcat = Meshcat()
    try:
        runner = RolloutRunner(model, scene=scene, meshcat=meshcat)
        visualizer = runner.loop.visualizer
        visualizer.StartRecording(True)
        result = runner.run(duration=duration, **run_options)
        visualizer.StopRecording()
        visualizer.PublishRecording()
        meshcat.SetProperty("/Grid", "visible", False)
        meshcat.SetCameraPose(list(CAMERA_POSITION), list(CAMERA_TARGET))
        html = meshcat.StaticHtml()
    finally:
        del meshcat
    data = html.encode("utf-8")
    write_atomic(out, data)
    return {"result": result, "bytes": len(data)}


def find_chromium() -> str | None:
    """A Chromium binary: ``$SNMODE_CHROMIUM``, ``/usr/bin/chromium``, or ``chromium`` /
    ``chromium-browser`` / ``google-chrome`` on the PATH; None when there is none."""
    env = os.environ.get(CHROMIUM_ENV, "").strip()
    if env:
        return env if os.access(env, os.X_OK) else None
    if os.access("/usr/bin/chromium", os.X_OK):
        return "/usr/bin/chromium"
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    html,
    png,
    *,
    chromium: str | None = None,
    size=SCREENSHOT_SIZE,
    at_ms: int = SCREENSHOT_AT_MS,
) -> None:
    """Render the HTML file ``html`` to ``png`` with headless Chromium (`CHROMIUM_FLAGS`), the
    page's clock run ``at_ms`` virtual milliseconds first (a recording autoplays: its motion
    at that time). RuntimeError when Chromium is missing, fails or writes no picture."""
    chromium = chromium or find_chromium()
    if chromium is None:
        raise RuntimeError("no Chromium found (Debian package chromium)")
    png = Path(png).resolve()
    url = Path(html).resolve().as_uri()
    with tempfile.TemporaryDirectory(prefix="snmode-chromium-") as profile:
        cmd = [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={int(at_ms)}",
            f"--screenshot={png}",
            url,
        ]
        try:
            proc = subprocess.run(
                cmd, capture_output=True, text=True, timeout=SCREENSHOT_TIMEOUT, check=False
            )
        except subprocess.TimeoutExpired:
            raise RuntimeError(f"Chromium took over {SCREENSHOT_TIMEOUT:g} s") from None
    if proc.returncode != 0 or not png.is_file() or png.stat().st_size == 0:
        tail = (proc.stderr or "").strip().splitlines()[-3:]
        raise RuntimeError(f"Chromium (exit {proc.returncode}) wrote no picture: {tail}")
