"""The notebooks run top to bottom under nbmake, asserting numbers, and show their figures.

Each notebook is a jupytext pair: ``N_name.py`` (percent format, reviewed) and ``N_name.ipynb``
(stored executed, figures as PNG). A cell "plots" when it ends with a figure: a call of
``dhkin.plots``, a bare ``fig``, or (the viewer's notebook) a bare ``still``, the playback page's
picture taken in headless Chromium; every such cell must hold an ``image/png`` output, both in the
stored notebook and when executed afresh (the kernel's inline backend renders a matplotlib
``Figure``). Stored outputs name no address of a server that ended with the kernel and no
temporary path. The ``ROBOT = ...`` line is the one place each notebook names its robot.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from browser import chromium_path
from conftest import ROOT

pytestmark = pytest.mark.tool
# jupytext and nbformat are imported by the tests that use them: collecting this module in the
# suite (where its tests are deselected) would otherwise cost every worker 2 s of imports

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.py"))
PAPER_ROBOT = "m710ic50_paper"
# a server's address (it ends with the kernel) or a temporary file: dead in a stored output
EPHEMERAL = re.compile(r"https?://(127\.0\.0\.1|localhost)[:/]|/tmp/|tmp\w{8}")


def test_there_are_five_notebooks() -> None:
    assert [p.stem.split("_")[0] for p in NOTEBOOKS] == ["1", "2", "3", "4", "5"]


def test_the_notebook_commands_are_installed() -> None:
    """What ``pip install ".[notebooks]"`` brings: the commands of the README's instructions
    (``jupyter lab``, and ``jupyter nbconvert`` and ``jupytext`` of the guide), in the venv."""
    bin_dir = Path(sys.executable).parent
    missing = [name for name in ("jupyter", "jupyter-lab", "jupyter-nbconvert", "jupytext")
               if not (bin_dir / name).exists()]  # fmt: skip
    if missing:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but {missing} are missing: .ci/run installs the notebooks extra")
        pytest.skip(f"{missing} not installed (pip install -e '.[notebooks]')")
    result = subprocess.run([str(bin_dir / "jupyter"), "lab", "--version"], capture_output=True,
                            text=True, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert re.fullmatch(r"4\.\d+\.\d+\s*", result.stdout), result.stdout


def _plots(source: str) -> bool:
    """The cell's last statement is a figure (its value is displayed)."""
    lines = [x for x in source.strip().splitlines() if x.strip() and not x.startswith("#")]
    if not lines:
        return False
    last = lines[-1]
    return bool(re.match(r"^(plot_\w+\(|fig$|still$)", last)) or (
        # a call spread over several lines: find where the last statement starts
        not last[0].isspace() and last.startswith(")") and
        any(re.match(r"^plot_\w+\($", x) for x in lines[-6:])
    )  # fmt: skip


def _pngs(cell: Any) -> int:
    return sum("image/png" in o.get("data", {}) for o in cell.get("outputs", []))


def _check_figures(nb: Any, where: str) -> int:
    plotting = 0
    for k, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        assert not any(o.get("output_type") == "error" for o in cell.get("outputs", [])), k
        if _plots(cell.source):
            plotting += 1
            assert _pngs(cell) >= 1, f"{where}: cell {k} draws a figure but stores no image/png"
        text = "".join(o.get("data", {}).get("text/plain", "") for o in cell.get("outputs", []))
        assert "<Figure size" not in text or _pngs(cell), f"{where}: cell {k}: a figure as text"
        shown = text + "".join(o.get("text", "") for o in cell.get("outputs", []))
        dead = EPHEMERAL.search(shown)
        assert dead is None, f"{where}: cell {k} shows {dead.group()!r}, gone with its kernel"
    return plotting


@pytest.mark.parametrize("source", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_shows_its_figures(source: Path, tmp_path: Path) -> None:
    if source.stem.startswith("5"):  # its still is taken in headless Chromium
        chromium_path()  # skips without Chromium (fails with CI=true)
        try:
            import playwright  # noqa: F401
        except ImportError:
            if os.environ.get("CI") == "true":
                pytest.fail("CI=true but playwright is not installed (pip install -e '.[test]')")
            pytest.skip("playwright not installed: the viewer notebook's still needs it")
    import jupytext
    import nbformat

    notebook = tmp_path / f"{source.stem}.ipynb"
    jupytext.write(jupytext.read(source), notebook)
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "--nbmake", "--nbmake-timeout=600", "--overwrite",
         "-p", "no:cacheprovider", "-q", str(notebook)],
        capture_output=True, text=True, cwd=tmp_path, timeout=900,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    plotting = _check_figures(nbformat.read(notebook, as_version=4), f"executed {source.stem}")
    assert plotting >= 1


@pytest.mark.parametrize("source", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_stored_notebook_is_the_executed_pair_of_its_source(source: Path) -> None:
    import jupytext
    import nbformat

    stored_path = source.with_suffix(".ipynb")
    assert stored_path.is_file(), f"{stored_path.name} is missing: jupytext --sync, then execute"
    stored = nbformat.read(stored_path, as_version=4)
    text = jupytext.read(source)
    code = [c.source for c in text.cells if c.cell_type == "code"]
    assert [c.source for c in stored.cells if c.cell_type == "code"] == code
    assert [c.source for c in stored.cells] == [c.source for c in text.cells]
    assert stored.metadata["jupytext"]["formats"] == "ipynb,py:percent"
    cells = [c for c in stored.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in cells), "not executed"
    assert _check_figures(stored, f"stored {stored_path.name}") >= 1
    if not source.stem.startswith("5"):  # 5 shows the browser's picture, not matplotlib's
        assert "%matplotlib inline" in code[0]
    assert sum(f'ROBOT = "{PAPER_ROBOT}"' in c for c in code) == 1
    assert "dhkin.load(ROBOT)" in "".join(code)
    assert not re.search(r"dhkin\.load\([\"']", "".join(code))
