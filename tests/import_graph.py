"""Who imports whom inside dhkin, read from the sources (no module is imported).

Run ``python tests/import_graph.py`` to print the graph, one module a line with the layer it
belongs to and the dhkin modules it imports when it is imported (``top``); imports made inside
a function, on first use (``deferred``), and those only for type checkers (``typing``) are
listed apart. An import of a higher layer, at ``top`` or ``deferred``, is marked ``UPWARD``, and
every import circle (``top`` and ``deferred`` imports together) is listed; the tests in
tests/test_layers.py require there to be neither. ``typing`` imports never run and are not
checked. Every module of src/dhkin (the compiled ones included, named by their C source) has
its layer written in :data:`LAYERS`: a module missing from it, or a name in it that is no module,
is an error.

An import is a statement (``import a.b``, ``from a import b``, relative ones included) or a call
of ``importlib.import_module`` with a literal name. ``from a import b`` where ``b`` is a module
imports ``b`` only: its package ``a`` is loaded first by every import of a submodule, which is
how packages work and no arrow of the graph.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass, field
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

# The layers, lowest first. A module may import, at module level or inside a function, only
# modules of its own layer or of a lower one, and no import circle may close within a layer.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("dhkin.errors", "dhkin.tolerances", "dhkin._validate", "dhkin._toml",
              "dhkin._atomic", "dhkin._memory", "dhkin.geometry", "dhkin._structure",
              "dhkin._frames", "dhkin._dhproduct", "dhkin.paper",
              "dhkin._controllers", "dhkin._dhchecks")),
    ("model", ("dhkin._dhtable", "dhkin._robot_file", "dhkin._dhcolumns", "dhkin.dh",
               "dhkin._dhnative", "dhkin._dhkernel", "dhkin.urdf", "dhkin.limits",
               "dhkin._meshes", "dhkin._axes", "dhkin.robots")),
    ("ik", ("dhkin.ik", "dhkin.ik._native", "dhkin.ik.results", "dhkin.ik.base",
            "dhkin.ik.analytic", "dhkin.ik.numeric",
            "dhkin.ik.classify", "dhkin.ik._axes_family", "dhkin.ik.parallel", "dhkin.ik._loop",
            "dhkin.ik._resultant", "dhkin.ik._general_readings",
            "dhkin.ik.general", "dhkin.ik.family")),
    ("robot", ("dhkin._robot_reports", "dhkin._robot_model", "dhkin._robot_frames",
               "dhkin._robot_kinematics", "dhkin._robot_limits", "dhkin._robot_axes",
               "dhkin._robot_ik", "dhkin.robot", "dhkin.registry")),
    ("traj", ("dhkin.traj.trajectory", "dhkin.traj._ros", "dhkin.traj._csv",
              "dhkin.traj.limits", "dhkin.traj._native353", "dhkin.traj._nativejerk",
              "dhkin.traj._nativechoice",
              "dhkin.traj.polynomial", "dhkin.traj._fastest_engine",
              "dhkin.traj._fastest_bound", "dhkin.traj._fastest_chain",
              "dhkin.traj._fastest_vias",
              "dhkin.traj._fastest_pairs", "dhkin.traj._fastest_search",
              "dhkin.traj.fastest", "dhkin.traj.timing",
              "dhkin.traj.metrics", "dhkin.traj", "dhkin.traj.compare",
              "dhkin.traj.cartesian_path", "dhkin.traj._cartesian_geometry",
              "dhkin.traj._cartesian_timing", "dhkin.traj._cartesian_report",
              "dhkin.traj.cartesian_speed", "dhkin.traj.cartesian",
              "dhkin.workspace", "dhkin._collision_capsules", "dhkin._collision_geometry",
              "dhkin.collision.reports",
              "dhkin.collision.obstacles", "dhkin.collision.binding", "dhkin.collision.path",
              "dhkin.collision.scene_file", "dhkin.collision.scene", "dhkin.collision")),
    ("vendor", ("dhkin.fanuc._convention", "dhkin.fanuc._ls_model", "dhkin.fanuc._ls_read",
                "dhkin.fanuc._ls_write", "dhkin.fanuc._ls_check", "dhkin.fanuc._csv_columns",
                "dhkin.fanuc")),
    ("view", ("dhkin.plots", "dhkin.viewer._meshcat_server", "dhkin.viewer._server",
              "dhkin.viewer._connection", "dhkin.viewer._assets", "dhkin.viewer._page_size",
              "dhkin.viewer._shapes", "dhkin.viewer._camera", "dhkin.viewer._viewer",
              "dhkin.viewer._static_page", "dhkin.viewer")),
    ("app", ("dhkin.demo", "dhkin.cli", "dhkin.cli.__main__", "dhkin.cli._app",
             "dhkin.cli._args", "dhkin.cli._files", "dhkin.cli._interrupts",
             "dhkin.cli._kinematics", "dhkin.cli._limits", "dhkin.cli._ls", "dhkin.cli._check_ls",
             "dhkin.cli._models",
             "dhkin.cli._move", "dhkin.cli._parser", "dhkin.cli._plan",
             "dhkin.cli._plan_budget", "dhkin.cli._progress", "dhkin.cli._status",
             "dhkin.cli._text", "dhkin.cli._workspace", "dhkin")),
)  # fmt: skip
"""``dhkin`` itself is in the top layer: it names the public API of every layer (imported on
first use of a name, see dhkin/__init__.py)."""

# the model core: importing any of these must not load the IK, trajectories, viewer or command
CORE = ("dhkin", "dhkin.errors", "dhkin._validate", "dhkin._toml", "dhkin._atomic", "dhkin._memory",
        "dhkin.geometry", "dhkin._structure", "dhkin.paper",
        "dhkin.tolerances", "dhkin._dhproduct", "dhkin._frames", "dhkin._controllers", "dhkin.dh",
        "dhkin._dhchecks", "dhkin._dhtable", "dhkin._robot_file", "dhkin._dhcolumns",
        "dhkin.urdf", "dhkin.limits", "dhkin._meshes", "dhkin._axes", "dhkin.robot",
        "dhkin._robot_reports", "dhkin._robot_model", "dhkin._robot_frames",
        "dhkin._robot_kinematics", "dhkin._robot_limits", "dhkin._robot_axes", "dhkin._robot_ik",
        "dhkin.registry", "dhkin._dhnative", "dhkin._dhkernel")  # fmt: skip


def layer_of(module: str) -> int:
    """Index in :data:`LAYERS` of ``module``, which must be written there by its full name."""
    for i, (_, modules) in enumerate(LAYERS):
        if module in modules:
            return i
    raise KeyError(f"{module} is in no layer of tests/import_graph.py: add it")


@dataclass
class Imports:
    top: set[str] = field(default_factory=set)
    deferred: set[str] = field(default_factory=set)
    typing: set[str] = field(default_factory=set)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_module(name: str) -> bool:
    """Whether ``name`` is a module of src (Python source, package, or compiled from C)."""
    path = SRC / Path(*name.split("."))
    return path.with_suffix(".py").is_file() or path.is_dir() or path.with_suffix(".c").is_file()


def _targets(node: ast.Import | ast.ImportFrom, package: str) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if node.level:  # relative
        base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
        mod = f"{base}.{node.module}" if node.module else base
    else:
        mod = node.module or ""
    # `from dhkin import _memory` imports the submodule dhkin._memory (and not what dhkin's
    # __init__ defines: a package is loaded before any of its submodules anyway)
    subs = [f"{mod}.{a.name}" for a in node.names if _is_module(f"{mod}.{a.name}")]
    return subs if len(subs) == len(node.names) else [mod, *subs]


def _import_module_call(node: ast.AST) -> str | None:
    """The literal name of ``importlib.import_module("...")`` (or ``import_module("...")``)."""
    if not isinstance(node, ast.Call) or len(node.args) != 1:
        return None
    f = node.func
    called = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
    arg = node.args[0]
    if called == "import_module" and isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return arg.value
    return None


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imports_of(path: Path) -> Imports:
    """The dhkin modules imported by the file at ``path``, by kind."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    result = Imports()

    def visit(node: ast.AST, kind: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for sub in child.body:
                    visit_one(sub, "typing")
                for sub in child.orelse:
                    visit_one(sub, kind)
            else:
                visit_one(child, kind)

    def visit_one(child: ast.AST, kind: str) -> None:
        targets = _targets(child, package) if isinstance(child, ast.Import | ast.ImportFrom) else []
        literal = _import_module_call(child)
        for t in [*targets, *([literal] if literal else [])]:
            if (t == "dhkin" or t.startswith("dhkin.")) and t != name:
                getattr(result, kind).add(t)
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda) and kind == "top":
            kind = "deferred"  # runs when the function is called, not at import
        visit(child, kind)

    visit(ast.parse(path.read_text(encoding="utf-8")), "top")
    result.deferred -= result.top
    result.typing -= result.top | result.deferred
    return result


def graph() -> dict[str, Imports]:
    """Every module of src/dhkin and what it imports (a compiled module imports nothing)."""
    files = sorted(p for p in (SRC / "dhkin").rglob("*.py") if "__pycache__" not in p.parts)
    g = {_module_name(p): imports_of(p) for p in files}
    for c in sorted((SRC / "dhkin").rglob("*.c")):
        g.setdefault(_module_name(c), Imports())
    return g


def unassigned(g: dict[str, Imports]) -> list[str]:
    """The modules (importers or imported) that :data:`LAYERS` does not name."""
    named = {m for _, modules in LAYERS for m in modules}
    seen = set(g) | {t for imp in g.values() for t in imp.top | imp.deferred | imp.typing}
    return sorted(seen - named)


def stale(g: dict[str, Imports]) -> list[str]:
    """The names in :data:`LAYERS` that are no module of src/dhkin."""
    return sorted({m for _, modules in LAYERS for m in modules} - set(g))


def _runs(imp: Imports) -> set[str]:
    return imp.top | imp.deferred


def upward(g: dict[str, Imports]) -> list[tuple[str, str]]:
    """The imports of a higher layer, at module level or deferred, as (importer, imported)."""
    return [(m, t) for m, imp in g.items() for t in sorted(_runs(imp)) if layer_of(t) > layer_of(m)]


def circles(g: dict[str, Imports]) -> list[list[str]]:
    """The import circles (module-level and deferred imports alike): each strongly connected set
    of more than one module, sorted (Tarjan's algorithm, iterative)."""
    edges = {m: sorted(t for t in _runs(imp) if t in g) for m, imp in g.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = len(index)
                stack.append(node)
                on_stack.add(node)
            if i < len(edges[node]):
                work.append((node, i + 1))
                nxt = edges[node][i]
                if nxt not in index:
                    work.append((nxt, 0))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            if work:  # back in the caller: pass the low link up
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                group = []
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    group.append(top)
                    if top == node:
                        break
                if len(group) > 1:
                    found.append(sorted(group))
    return sorted(found)


def main() -> int:
    g = graph()
    missing, extra = unassigned(g), stale(g)
    for m in missing:
        print(f"NOT IN A LAYER: {m}")
    for m in extra:
        print(f"NO SUCH MODULE: {m}")
    if missing:
        return 1
    bad = set(upward(g))
    for i, (layer, _) in enumerate(LAYERS):
        print(f"[{i} {layer}]")
        for m in sorted(k for k in g if layer_of(k) == i):
            imp = g[m]
            top = ", ".join(f"{t} UPWARD" if (m, t) in bad else t for t in sorted(imp.top))
            print(f"  {m}  ->  {top or '-'}")
            if imp.deferred:
                late = (f"{t} UPWARD" if (m, t) in bad else t for t in sorted(imp.deferred))
                print(f"      deferred: {', '.join(late)}")
            if imp.typing:
                print(f"      typing:   {', '.join(sorted(imp.typing))}")
    loops = circles(g)
    for loop in loops:
        print(f"CIRCLE: {' <-> '.join(loop)}")
    print(f"upward imports (module level or deferred): {len(bad)}; import circles: {len(loops)}")
    return 1 if bad or loops or extra else 0


if __name__ == "__main__":
    sys.exit(main())
