"""The README as a new user meets it: every Python block runs as pasted and prints what is shown.

The convention, for whoever edits the README: each ```python block is run alone, in a fresh
interpreter of its own (so each starts with its own imports and can be pasted on its own). What a
block prints is compared, line for line, with

* the ```text block that follows it directly (only blank lines between), if there is one; else
* its ``# -> `` comments, in order: ``print(x)  # -> 32 8`` says that this print writes the line
  ``32 8`` (explanations go on a comment line of their own, above).

A block that shows nothing must print nothing. The shell instructions are checked too: the
extras they install exist, and the commands they run are there once those extras are installed;
every ``pip install`` of dhkin installs it from the clone (dhkin is not on the package index).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dhkin
from conftest import ROOT

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

README = ROOT / "README.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```\n", re.M | re.S)


def _blocks(text: str) -> list[tuple[str, str, str]]:
    """``(language, body, rest)`` of each fenced block, ``rest`` the text up to the next one."""
    matches = list(FENCE.finditer(text))
    out = []
    for k, m in enumerate(matches):
        end = matches[k + 1].start() if k + 1 < len(matches) else len(text)
        out.append((m.group(1), m.group(2), text[m.end() : end]))
    return out


def python_blocks(text: str) -> list[tuple[str, list[str]]]:
    """Each ```python block with the lines it must print."""
    blocks = _blocks(text)
    out = []
    for k, (language, body, rest) in enumerate(blocks):
        if language != "python":
            continue
        follows = blocks[k + 1] if k + 1 < len(blocks) else None
        if follows is not None and follows[0] == "text" and not rest.strip():
            expected = follows[1].rstrip("\n").splitlines()
        else:
            expected = [line.split("# -> ", 1)[1].rstrip() for line in body.splitlines()
                        if "# -> " in line]  # fmt: skip
        out.append((body, expected))
    return out


def test_the_convention_is_read_as_documented() -> None:
    text = ("```python\nprint(1)  # -> 1\n# not shown\nprint(2)  # -> 2\n```\n\n"
            "```python\nprint('a')\n```\n\n```text\na\n```\n\n```python\nx = 1\n```\n")  # fmt: skip
    assert python_blocks(text) == [
        ("print(1)  # -> 1\n# not shown\nprint(2)  # -> 2\n", ["1", "2"]),
        ("print('a')\n", ["a"]),
        ("x = 1\n", []),
    ]


BLOCKS = python_blocks(README.read_text())


def test_the_readme_has_its_python_blocks() -> None:
    assert len(BLOCKS) >= 5


@pytest.mark.parametrize(("source", "expected"), BLOCKS,
                         ids=[f"block{k}" for k in range(1, len(BLOCKS) + 1)])  # fmt: skip
def test_each_python_block_runs_alone_and_prints_what_is_shown(
    source: str, expected: list[str], tmp_path: Path
) -> None:
    """In a fresh interpreter, in an empty folder, with this test session's dhkin."""
    env = {**os.environ, "PYTHONPATH": str(Path(dhkin.__file__).parents[1])}
    result = subprocess.run([sys.executable, "-c", source], capture_output=True, text=True,
                            cwd=tmp_path, env=env, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    got = [line.rstrip() for line in result.stdout.splitlines()]
    assert got == expected, f"printed\n{result.stdout}\nnot\n{expected}"


def _sh_lines(text: str) -> list[str]:
    return [line for language, body, _ in _blocks(text) if language == "sh"
            for line in body.splitlines() if line.strip() and not line.startswith("#")]  # fmt: skip


def test_the_shell_instructions_install_extras_that_exist() -> None:
    extras = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
                 ["optional-dependencies"])  # fmt: skip
    lines = _sh_lines(README.read_text())
    used = {e for line in lines for group in re.findall(r'"\.\[([\w,]+)\]"', line)
            for e in group.split(",")}  # fmt: skip
    assert {"test", "notebooks", "docs"} <= used and used <= extras
    readme = README.read_text()
    # the notebooks open in JupyterLab from the notebooks extra; the docs build in one line
    assert any(".[notebooks]" in x and "jupyter lab notebooks/" in x for x in lines)
    docs_line = next(x for x in lines if "mkdocs build --strict" in x)
    assert docs_line in (ROOT / "docs" / "index.md").read_text()
    assert "(docs/index.md)" in readme
    # .ci/run runs the README's test command verbatim
    test_line = next(x for x in lines if x.endswith(".venv/bin/python -m pytest"))
    assert test_line in (ROOT / ".ci" / "run").read_text()


def _pip_installs() -> list[tuple[str, str]]:
    """``(file, command)`` for every ``pip install`` the README, the docs and the package's
    messages tell a user to run."""
    files = [README, *sorted((ROOT / "docs").rglob("*.md")),
             *sorted((ROOT / "src" / "dhkin").rglob("*.py"))]  # fmt: skip
    return [(path.name, command) for path in files
            for command in re.findall(r"pip install[^`\n]*", path.read_text())]  # fmt: skip


def test_every_pip_install_of_dhkin_is_from_the_clone() -> None:
    """dhkin is not on the package index, so ``pip install "dhkin[distributed]"`` fails: every
    command installs the clone (``.`` or ``".[extra]"``), with extras that exist."""
    extras = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
                 ["optional-dependencies"])  # fmt: skip
    commands = _pip_installs()
    assert any(".[distributed]" in c for where, c in commands if where == "README.md")
    for where, command in commands:
        assert not re.search(r"""(^|[\s"'])dhkin(\[|[\s"']|$)""", command), (where, command)
        for group in re.findall(r"""["']\.\[([\w,]+)\]["']""", command):
            assert set(group.split(",")) <= extras, (where, command)


def test_the_distributed_extra_brings_what_the_cluster_path_imports() -> None:
    """The ``distributed`` extra names the distribution whose module ``client=`` and
    ``dhkin workspace --scheduler`` import, and this environment has it at a version it allows."""
    from importlib.metadata import PackageNotFoundError, version

    from packaging.requirements import Requirement

    requirements = [Requirement(r) for r in tomllib.loads((ROOT / "pyproject.toml").read_text())
                    ["project"]["optional-dependencies"]["distributed"]]  # fmt: skip
    assert [r.name for r in requirements] == ["distributed"]
    workspace = (ROOT / "src" / "dhkin" / "workspace.py").read_text()
    assert "distributed" in re.findall(r"^\s*from (\w+)[\w.]* import", workspace, re.M)
    try:
        installed = version("distributed")
    except PackageNotFoundError:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but distributed is missing: .ci/run installs the test extra")
        pytest.skip("distributed not installed (pip install -e '.[distributed]')")
    assert requirements[0].specifier.contains(installed), installed
    pinned = re.search(r"^distributed==(\S+)$", (ROOT / "constraints.txt").read_text(), re.M)
    assert pinned and requirements[0].specifier.contains(pinned.group(1))
