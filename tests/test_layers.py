"""The import graph: layers import downwards only, and the command starts without heavy imports.

Each check runs in a fresh interpreter and looks at ``sys.modules``, so it sees what an import
really loads (not what the sources say); tests/import_graph.py reads the same from the sources.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT
from import_graph import CORE, LAYERS, Imports, circles, graph, stale, unassigned, upward

pytestmark = pytest.mark.slow

# what the model core does not load on import (the IK, below the robot, only on first use)
UPPER = ("dhkin.ik", "dhkin.traj", "dhkin.workspace", "dhkin.viewer", "dhkin.plots",
         "dhkin.demo", "dhkin.cli")  # fmt: skip
VENDOR = ("dhkin.fanuc",)  # a controller's conventions: loaded by what asks for them
# third-party modules only the upper layers need
UPPER_THIRD_PARTY = ("numba", "scipy", "matplotlib", "meshcat", "yourdfpy", "example_robot_data")
HEAVY = ("numpy", "pinocchio", "numba", "scipy", "matplotlib", "lxml", "meshcat")


def _loaded(code: str, *, source_tree: bool = False) -> list[str]:
    """Top-level names in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("DHKIN")}
    if source_tree:
        env["PYTHONPATH"] = str(ROOT / "src")
    script = f"{code}\nimport sys, json; print(json.dumps(sorted(sys.modules)))"
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout.splitlines()[-1])


def _under(modules: list[str], prefixes: tuple[str, ...]) -> list[str]:
    return [m for m in modules if any(m == p or m.startswith(p + ".") for p in prefixes)]


# One interpreter imports numpy and the dhkin package (neither loads anything the core checks
# forbid), then forks a child per core module; each child imports its module and reports
# ``sys.modules``: what a fresh interpreter would hold after that import, plus numpy's and the
# package's own (which the checks allow, and which any forbidden import they made would show).
_FORKED = """
import importlib, json, os, sys
import numpy, dhkin
found = {}
for name in json.loads(sys.argv[1]):
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read)
        try:
            importlib.import_module(name)
            data = json.dumps(sorted(sys.modules))
        except BaseException as exc:
            data = json.dumps({"error": repr(exc)})
        with os.fdopen(write, "w") as out:
            out.write(data)
        os._exit(0)
    os.close(write)
    with os.fdopen(read) as got:
        found[name] = json.loads(got.read())
    os.waitpid(pid, 0)
print(json.dumps(found))
"""


@pytest.fixture(scope="module")
def core_loads() -> dict[str, list[str]]:
    """What importing each core module loads (module names), one forked child each."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("DHKIN")}
    result = subprocess.run([sys.executable, "-c", _FORKED, json.dumps(CORE)],
                            capture_output=True, text=True, env=env, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def g() -> dict[str, Imports]:
    """The import graph of the sources, read once for the checks below."""
    return graph()


def test_every_module_has_its_layer(g: dict[str, Imports]) -> None:
    assert {"dhkin", "dhkin.robot", "dhkin.ik.analytic", "dhkin.ik._native", "dhkin.cli"} <= set(g)
    assert unassigned(g) == []  # a new module needs its line in LAYERS
    assert stale(g) == []  # and LAYERS names no module that is gone
    names = [m for _, modules in LAYERS for m in modules]
    assert len(names) == len(set(names))  # one layer each
    assert "dhkin.cli" in LAYERS[-1][1]


def test_sources_have_no_upward_import(g: dict[str, Imports]) -> None:
    # module-level and deferred (inside a function) imports alike
    assert upward(g) == []


def test_sources_have_no_import_circle(g: dict[str, Imports]) -> None:
    assert circles(g) == []


def test_the_graph_sees_deferred_imports_and_circles(g: dict[str, Imports]) -> None:
    assert "dhkin.ik.analytic" in g["dhkin._robot_ik"].deferred
    assert "dhkin.traj.cartesian_speed" in g["dhkin.traj.cartesian"].deferred
    assert "dhkin.ik._native" in g["dhkin.ik.analytic"].top  # a compiled module, from its package
    assert "dhkin.ik" not in g["dhkin.ik.analytic"].top  # loading the parent is no arrow
    loop = {"dhkin.a": "dhkin.b", "dhkin.b": "dhkin.c", "dhkin.c": "dhkin.a", "dhkin.d": "dhkin.a"}
    fake = {m: Imports(deferred={t}) for m, t in loop.items()}
    assert circles(fake) == [["dhkin.a", "dhkin.b", "dhkin.c"]]


@pytest.mark.parametrize("module", CORE)
def test_core_module_loads_no_upper_layer(module: str, core_loads: dict[str, list[str]]) -> None:
    modules = core_loads[module]
    assert isinstance(modules, list), modules  # else the import failed: its error
    assert module in modules
    assert _under(modules, UPPER + VENDOR) == []
    assert _under(modules, UPPER_THIRD_PARTY) == []


def test_robot_fk_loads_no_upper_layer() -> None:
    # the whole model path a user takes: load, FK, Jacobian, limits, singularities; a D-H
    # robot answers its tip from the table, so Pinocchio's model is not even built
    modules = _loaded(
        "import dhkin\n"
        "r = dhkin.load('m710ic50')\n"
        "q = r.configuration('check')\n"
        "r.fk(q); r.jacobian(q); r.check_limits(q); r.singularities(q); r.wrist_center(q)\n"
        "r.fk(q[None]); r.jacobian(q[None]); r.limits(); r.within_limits(q)"
    )
    assert _under(modules, ("pinocchio", "coal", "lxml")) == []
    assert _under(modules, UPPER + VENDOR) == []
    assert _under(modules, UPPER_THIRD_PARTY) == []


def test_a_dh_robot_builds_its_model_on_first_use() -> None:
    # what needs the model builds it (Pinocchio is imported then), checked against the table
    modules = _loaded(
        "import numpy as np, dhkin\n"
        "r = dhkin.load('m710ic50')\n"
        "q = r.configuration('check')\n"
        "import sys; assert 'pinocchio' not in sys.modules\n"
        "t = r.with_tool(np.eye(4))\n"
        "assert r.model is t.model and r.model.nq == 6 and 'pinocchio' in sys.modules\n"
        "assert np.allclose(r.fk(q, frame='flange'), r.fk(q), atol=1e-12)\n"
    )
    assert "pinocchio" in modules


def test_batches_of_the_dh_product_load_no_numba() -> None:
    # the batch kernels are compiled at install: batch FK, Jacobians, tip positions, link
    # transforms and a workspace sample in a new process import no numba (nor dhkin._jit)
    modules = _loaded(
        "import numpy as np, dhkin\n"
        "from dhkin import workspace\n"
        "r = dhkin.load('m710ic50')\n"
        "Q = np.random.default_rng(0).uniform(r.lower, r.upper, (5000, 6))\n"
        "assert r.fk(Q).shape == (5000, 4, 4) and r.jacobian(Q).shape == (5000, 6, 6)\n"
        "assert r.dh.fk(Q).shape == (5000, 4, 4)\n"
        "assert r.dh.link_transforms(Q).shape == (5000, 6, 4, 4)\n"
        "assert r.dh._chain.positions(Q).shape == (5000, 3)\n"
        "assert workspace.sample_positions(r, 5000).shape == (5000, 3)\n"
        "assert dhkin.dh.link_transform(0.1, 0.2, 0.3, 0.4).shape == (4, 4)"
    )
    assert {"dhkin._dhkernel", "dhkin._dhnative", "dhkin.workspace"} <= set(modules)
    assert _under(modules, ("numba", "llvmlite", "dhkin._jit")) == []


def test_ik_loads_its_layer_on_first_use() -> None:
    modules = _loaded(
        "import dhkin\nr = dhkin.load('m710ic50')\nr.ik_all(r.fk(r.configuration('check')))"
    )
    assert {"dhkin.ik", "dhkin.ik.analytic", "dhkin.ik._native"} <= set(modules)
    assert _under(modules, ("dhkin.traj", "dhkin.viewer", "dhkin.plots", "matplotlib")) == []
    assert _under(modules, ("numba", "scipy")) == []  # the IK kernels are compiled at install


def test_import_dhkin_is_light() -> None:
    modules = _loaded("import dhkin; dhkin.DhkinError; dhkin.__version__")
    assert _under(modules, HEAVY) == []
    assert _under(modules, ("dhkin",)) == ["dhkin", "dhkin.errors"]


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["fk", "--help"]])
def test_command_without_work_imports_nothing_heavy(argv: list[str]) -> None:
    modules = _loaded(
        f"import sys; sys.argv = ['dhkin', *{argv!r}]\n"
        "from dhkin.cli import main\n"
        "try:\n    main()\nexcept SystemExit:\n    pass"
    )
    assert _under(modules, HEAVY) == []


def test_fk_command_imports_no_ik_traj_or_viewer() -> None:
    modules = _loaded(
        "import contextlib, io\n"
        "from dhkin.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['fk', '30', '120', '30', '30', '30', '30']) == 0"
    )
    assert _under(modules, UPPER[:-1]) == []
    assert _under(modules, UPPER_THIRD_PARTY) == []
    # the embedded D-H robot needs neither Pinocchio (nor its coal) nor the URDF reader
    assert _under(modules, ("pinocchio", "coal", "lxml", "yourdfpy")) == []


def test_fk_command_of_a_urdf_robot_loads_pinocchio() -> None:
    modules = _loaded(
        "import contextlib, io\n"
        "from dhkin.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['fk', '--robot', 'ur5', '0', '0', '0', '0', '0', '0']) == 0"
    )
    assert "pinocchio" in modules
    assert _under(modules, UPPER[:-1]) == []


def test_the_viewer_leaves_trimesh_unloaded_and_pinocchio_s_backends_as_they_were() -> None:
    """Pinocchio's viser backend imports trimesh (0.6 s) and then finds viser missing: the viewer
    imports Pinocchio's visualizers without it, and leaves them as a plain import does."""
    probe = ("import json, importlib.util; import pinocchio.visualize as v; "
             "print(json.dumps([v.viser_visualizer.import_viser_succeed, "
             "v.meshcat_visualizer.import_meshcat_succeed, hasattr(v, 'ViserVisualizer'), "
             "importlib.util.find_spec('viser') is not None]))")  # fmt: skip
    env = {k: v for k, v in os.environ.items() if not k.startswith("DHKIN")}
    seen = []
    for code in ("import sys, dhkin.viewer; assert 'trimesh' not in sys.modules\n"
                 f"{probe}\nimport trimesh; trimesh.creation.box()",  # importable afterwards
                 probe):  # fmt: skip
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                env=env, timeout=120)  # fmt: skip
        assert result.returncode == 0, result.stderr[-2000:]
        seen.append(json.loads(result.stdout.splitlines()[-1]))
    assert seen[0] == seen[1] and seen[0][1] is True


def test_version_is_the_one_in_pyproject() -> None:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib

    expected = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    version = subprocess.run(
        [sys.executable, "-m", "dhkin.cli", "--version"], capture_output=True, text=True, timeout=60
    )
    assert version.stdout.strip() == f"dhkin {expected}"
    # and from a bare source checkout (no install), the same
    code = "import dhkin, sys; print(dhkin.__version__, dhkin.__file__)"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run(
        [sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(ROOT / 'src')!r}); "
         + code], capture_output=True, text=True, env=env, timeout=60,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    version_text, file = out.stdout.split()
    assert version_text == expected and file.startswith(str(ROOT / "src"))


def test_no_module_is_over_500_lines() -> None:
    """One concept per module: a Python module that grows past 500 lines holds more than one
    (the C kernels are measured by their own structure, not by this)."""
    sizes = {str(p.relative_to(ROOT)): len(p.read_text().splitlines())
             for p in sorted((ROOT / "src" / "dhkin").rglob("*.py"))}  # fmt: skip
    assert len(sizes) > 50
    assert {name: n for name, n in sizes.items() if n > 500} == {}


def test_no_test_module_imports_another() -> None:
    """What tests share lives in a helper module (``conftest``, ``reference``, ``general_arms``
    …), never in another test module: importing one runs its module-level setup twice and ties
    a file's tests to another's names."""

    def is_test_module(name: str) -> bool:
        parts = name.split(".")
        return parts[0].startswith("test_") or (parts[0] == "tests" and len(parts) > 1
                                                and parts[1].startswith("test_"))  # fmt: skip

    found = {}
    for path in sorted((ROOT / "tests").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom):  # relative ones too: "from .test_x import y"
                names = [node.module or ""] + [alias.name for alias in node.names]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "import_module":
                names = [a.value for a in node.args if isinstance(a, ast.Constant)]
            if any(isinstance(name, str) and is_test_module(name) for name in names):
                found.setdefault(path.name, []).extend(names)
    assert len(list((ROOT / "tests").glob("test_*.py"))) > 50
    assert found == {}
