"""Headless Chromium for the viewer tests (Debian's chromium, driven by Playwright).

The tests skip with a reason when no Chromium is installed, and fail instead when CI=true.
"""

from __future__ import annotations

import atexit
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest

FLOAT32 = 2e-6  # meshcat sends float32 transforms

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium_path() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but no chromium: .ci/run must apt-get install chromium")
        pytest.skip("no chromium found (apt-get install chromium) - browser tests skipped")
    return path


_browser: list[Any] = []  # this process's one Chromium (and its Playwright), started on first use


def _shared_browser() -> Any:
    """One headless Chromium per test process: launching takes about a second, a fresh context
    in it a fifth of that, and a context shares nothing with the one before it (no cookies,
    storage or cache)."""
    if not _browser:
        try:
            from playwright.sync_api import sync_playwright
        except ImportError:
            if os.environ.get("CI") == "true":
                pytest.fail("CI=true but playwright is not installed (pip install -e '.[test]')")
            pytest.skip("playwright not installed - browser tests skipped")
        exe = chromium_path()
        playwright = sync_playwright().start()
        browser = playwright.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS,
                                             headless=True)  # fmt: skip

        def stop() -> None:
            browser.close()
            playwright.stop()

        atexit.register(stop)
        _browser.append(browser)
    return _browser[0]


_tab: list[Any] = []  # this process's one tab, reused from test to test


@contextmanager
def browser_page(width: int = 800, height: int = 600) -> Iterator[Any]:
    """This process's browser tab (``width`` × ``height`` CSS pixels), left on ``about:blank``
    with its routes removed on exit. One tab for every test: a new one costs a renderer
    process and a WebGL context, about a second of CPU each time (measured: six loads of the
    m710's page took 12.4 s of CPU in new contexts, 5.8 s in one tab); each page it loads is
    a new document (no script state carries over), and a tab that fails to reset is closed
    and replaced."""
    if not _tab:
        ctx = _shared_browser().new_context(viewport={"width": width, "height": height})
        _tab.append(ctx.new_page())
    page = _tab[0]
    page.set_viewport_size({"width": width, "height": height})
    try:
        yield page
    finally:
        try:
            page.unroute_all()
            page.goto("about:blank")
        except Exception:
            _tab.clear()
            page.context.close()
            raise


def wait_for_robot(page: Any, n_visuals: int, timeout_ms: int = 60_000) -> None:
    """Wait until the robot's visual meshes are in the meshcat scene."""
    page.wait_for_function(
        """(n) => {
            if (typeof viewer === 'undefined' || !viewer.scene_tree) return false;
            const v = viewer.scene_tree.find(['meshcat', 'dhkin', 'robot', 'visuals']);
            let meshes = 0;
            v.object.traverse(o => { if (o.isMesh) meshes += 1; });
            return meshes >= n;
        }""",
        arg=n_visuals,
        timeout=timeout_ms,
    )


def wait_for_camera(page: Any, viewer: Any, timeout_ms: int = 60_000) -> None:
    """Wait until the page's camera is where ``viewer`` last put it (its framing arrives after
    the robot; on a loaded machine, well after)."""
    x, y, z = (float(v) for v in viewer._camera_offset)
    page.wait_for_function(
        """([x, y, z]) => {
            if (typeof viewer === 'undefined' || !viewer.camera) return false;
            const p = viewer.camera.position;  // three.js is y up: (x, y, z) -> (x, z, -y)
            return Math.abs(p.x - x) < 1e-6 && Math.abs(p.y - z) < 1e-6
                && Math.abs(p.z + y) < 1e-6;
        }""",
        arg=[x, y, z],
        timeout=timeout_ms,
    )


def flange_in_page(page: Any, t: float | None = None) -> np.ndarray:
    """T_base_flange as the page has it (relative to meshcat's z-up root), after seeking to t."""
    m = page.evaluate(
        """(t) => {
            if (t !== null) {  // hold the clock, then jump: seek() applies to playing actions
                if (!viewer.animator.playing) viewer.animator.play();
                viewer.animator.pause();
                viewer.animator.seek(t);
            }
            viewer.scene.updateMatrixWorld(true);
            const root = viewer.scene_tree.find(['meshcat']).object;
            const f = viewer.scene_tree.find(['meshcat', 'dhkin', 'frames', 'flange']).object;
            const inv = root.matrixWorld.clone().invert();
            return Array.from(inv.multiply(f.matrixWorld).elements);
        }""",
        t,
    )
    return np.array(m).reshape(4, 4).T  # three.js stores column-major


def settled_flange(page: Any, expected: np.ndarray, timeout: float = 15.0) -> np.ndarray:
    """The page's flange pose once it matches ``expected`` to :data:`FLOAT32` (messages take
    a moment), or the last one seen after ``timeout`` [s]."""
    deadline = time.monotonic() + timeout
    while True:
        seen = flange_in_page(page)
        if np.abs(seen - expected).max() <= FLOAT32 or time.monotonic() > deadline:
            return seen
        page.wait_for_timeout(100)


def colour_fraction(png: bytes, rgb: tuple[int, int, int], tol: int = 40) -> float:
    """Fraction of pixels within ``tol`` of ``rgb`` (any shade from lighting counts nearby)."""
    import io

    from matplotlib.image import imread

    img = imread(io.BytesIO(png), format="png")[:, :, :3] * 255.0
    d = np.abs(img - np.array(rgb, dtype=float)).max(axis=2)
    return float((d < tol).mean())
