"""Each scenario's quick recording, served by the venv's ``rerun --serve-web`` and screenshotted in
headless Chromium: every view panel of its layout must draw (coloured pixels in each panel; for the
3D view, a robot large enough to be seen). Run with ``pytest -m viewer tests/viewer``; set
``TESTBED_VIEWER_SHOTS=DIR`` to keep the screenshots (``docs/`` holds them for the README).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from harness import chromium_executable, serve_web, shoot_until  # noqa: E402
from panels import coloured_fraction, find_panels  # noqa: E402

pytestmark = pytest.mark.viewer

ROOT = Path(__file__).resolve().parents[2]
# screenshot name -> the scenario's command line (before --quick)
SCENARIOS = {
    "babble": ["babble"],
    "babble-keyboard": ["babble", "--scene", "keyboard"],
    "play": ["play"],
    "identify": ["identify"],
    "collect": ["collect", "objects10"],
    "recognize": ["recognize", "objects10"],
    "match": ["match"],
    "forward": ["forward"],
    "imitate": ["imitate", "--repeat", "1"],
    "audit": ["audit", "objects10"],
    "grasp": ["grasp"],
}
# scenarios that read the same quick dataset run in one worker, which collects it once
DATASET_GROUPS = {"collect": "objects10", "recognize": "objects10", "audit": "objects10", "match": "dictionary15"}
# A panel drew when this many of its content pixels are coloured (plot lines, bars, images).
MIN_COLOURED_PX = 150
# The 3D view drew the robot when this share of its pixels is darker than the floor grid (the
# robot's greys; the grid and background are above 200): framed, the arm covers about 4 % of the
# view; the tiny arm of an unframed view 0.05 %.
DARK_3D_LEVEL = 200
MIN_DARK_3D_FRACTION = 0.01
# How long to wait for the data to arrive in the page (software WebGL on a busy machine is slow).
WAIT_S = float(os.environ.get("TESTBED_VIEWER_WAIT_S", "240"))


def _layout(rrd: Path) -> tuple[int, bool]:
    """(number of views of the recording's layout, whether it has the 3D world)."""
    out = subprocess.run([str(Path(sys.executable).with_name("rerun")), "rrd", "print", str(rrd)],
                         capture_output=True, text=True, check=True).stdout
    n_views = len(re.findall(r" - /view/[0-9a-f-]+ - data columns: \[ViewBlueprint", out))
    return n_views, " - /world - " in out


def view_panels(image: np.ndarray) -> list:
    """The layout's panels: those between the side panels, above the time panel."""
    w = image.shape[1]
    return sorted((p for p in find_panels(image) if p.x0 > 5 and p.x1 < w - 5), key=lambda p: (p.y0, p.x0))


def panel_report(image: np.ndarray, has_3d: bool) -> list[tuple[object, bool, int]]:
    report = []
    for i, p in enumerate(view_panels(image)):
        content = p.content(image).astype(np.int16)
        if has_3d and i == 0:  # the layout puts the 3D view top left
            n = int((content.max(axis=2) < DARK_3D_LEVEL).sum())
            report.append((p, n >= MIN_DARK_3D_FRACTION * content.shape[0] * content.shape[1], n))
        else:
            n = int(round(coloured_fraction(image, p) * content.shape[0] * content.shape[1]))
            report.append((p, n >= MIN_COLOURED_PX, n))
    return report


def check_recording(rrd: Path, n_views: int, has_3d: bool, shot: Path | None = None) -> tuple[bool, list]:
    def accept(img: np.ndarray) -> bool:
        # a grid may leave an empty cell, which never draws: count the panels that did
        return sum(ok for _, ok, _ in panel_report(img, has_3d)) >= n_views

    with serve_web(rrd) as url:
        img, ok = shoot_until(url, accept, timeout_s=WAIT_S, period_s=3.0)
    if shot is not None:
        from PIL import Image

        shot.parent.mkdir(parents=True, exist_ok=True)
        # a 128-colour palette keeps a screenshot near 60 kB without visible loss on the viewer's flat UI
        Image.fromarray(img).quantize(colors=128, method=Image.Quantize.MEDIANCUT).save(shot, optimize=True)
    return ok, panel_report(img, has_3d)


@pytest.fixture(scope="module")
def chromium():
    if chromium_executable() is None:
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")


@pytest.fixture(scope="session")
def data_dir(tmp_path_factory):
    """Quick datasets shared by the scenarios of one test process (see ``DATASET_GROUPS``)."""
    return tmp_path_factory.mktemp("data")


@pytest.mark.parametrize("scenario", [
    pytest.param(name, marks=[pytest.mark.xdist_group(DATASET_GROUPS[name])] if name in DATASET_GROUPS else [])
    for name in SCENARIOS])
def test_every_panel_of_the_quick_recording_draws(scenario, chromium, data_dir, tmp_path):
    rrd = tmp_path / f"{scenario}.rrd"
    cmd = [sys.executable, "-m", "scenarios", *SCENARIOS[scenario], "--quick", "--seed", "0",
           "--out", str(rrd), "--data-dir", str(data_dir), "--no-progress"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
    n_views, has_3d = _layout(rrd)
    assert n_views > 0, f"{scenario}: the recording has no layout (every scenario ships one)"
    shots = os.environ.get("TESTBED_VIEWER_SHOTS")
    ok, report = check_recording(rrd, n_views, has_3d, Path(shots) / f"{scenario}.png" if shots else None)
    assert ok, f"{scenario}: {n_views} views; panels (rect, drew, pixels): {report}"
