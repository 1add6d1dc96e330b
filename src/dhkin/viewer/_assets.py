"""The robot's mesh files for the page: checked against its asset folders, then sent from the
checked bytes only (COLLADA textures as data URIs)."""

from __future__ import annotations

import base64
import importlib
import importlib.util
import io
import mimetypes
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import coal
import meshcat.geometry as g

from dhkin._meshes import Mesh, asset_roots, read_mesh
from dhkin.robot import Robot


def _import_pinocchio_visualize() -> Any:
    """``pinocchio.visualize``, without the trimesh its viser backend imports when viser is not
    installed.

    The package imports every backend; the viser one runs ``import trimesh`` and then ``import
    viser`` in one ``try``, and sets itself unavailable when either fails. Without viser, trimesh
    is imported for nothing, and costs 0.6 s. Imported with trimesh blocked (``None`` in
    ``sys.modules``, which makes its import fail), the package is in the same state (its viser
    backend unavailable, for the same reason: no viser); trimesh is unblocked at once, and
    imports as usual afterwards. With viser installed, or trimesh or the package already
    imported, it is a plain import.
    """
    if ("pinocchio.visualize" in sys.modules or "trimesh" in sys.modules
            or importlib.util.find_spec("viser") is not None):  # fmt: skip
        return importlib.import_module("pinocchio.visualize")
    sys.modules["trimesh"] = None  # type: ignore[assignment]
    try:
        return importlib.import_module("pinocchio.visualize")
    finally:
        if sys.modules.get("trimesh", 0) is None:
            del sys.modules["trimesh"]


if TYPE_CHECKING:
    from pinocchio.visualize import MeshcatVisualizer
    from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry
else:
    _visualize = _import_pinocchio_visualize()
    MeshcatVisualizer = _visualize.MeshcatVisualizer
    DaeMeshGeometry = _visualize.meshcat_visualizer.DaeMeshGeometry


def _data_uri(path: Path) -> str:
    mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


class _CheckedDae(DaeMeshGeometry):
    """A COLLADA mesh from checked bytes, with only its checked textures as resources."""

    def __init__(self, mesh: Mesh) -> None:
        g.ReferenceSceneElement.__init__(self)
        self.path = None
        self.material = None
        self.intrinsic_transform = g.tf.identity_matrix()
        self.dae_raw = mesh.data.decode("utf-8", "replace")
        self.img_resources: dict[str, str] = {}
        for key, path in mesh.resources.items():  # as written, and as Pinocchio keys them
            self.img_resources[key] = self.img_resources[str(Path(key))] = _data_uri(path)


class _CheckedVisualizer(MeshcatVisualizer):
    """Pinocchio's meshcat visualizer, sending mesh files only from checked bytes."""

    checked: dict[str, Mesh]

    def loadMeshFromFile(self, geometry_object: Any) -> Any:
        mesh = self.checked[geometry_object.meshPath]
        suffix = Path(geometry_object.meshPath).suffix.lower()  # as Pinocchio chose this loader
        if suffix == ".dae":
            return _CheckedDae(mesh)
        if suffix == ".obj":
            return g.MeshGeometry(mesh.data.decode("utf-8"), "obj")
        return g.StlMeshGeometry.from_stream(io.BytesIO(mesh.data))


def _checked_meshes(robot: Robot, visual: Any) -> dict[str, Mesh]:
    """Every mesh file of ``visual``, checked against the robot's asset folders."""
    meshes = [o for o in visual.geometryObjects
              if o.meshPath and not isinstance(o.geometry, coal.ShapeBase)]  # fmt: skip
    if not meshes:  # primitives only: no folder to look up (example-robot-data's costs 0.3 s)
        return {}
    roots = asset_roots(getattr(robot._visual_loader, "urdf_path", None))
    checked: dict[str, Mesh] = {}
    for obj in meshes:
        if obj.meshPath not in checked:
            checked[obj.meshPath] = read_mesh(obj.meshPath, roots, f"the visual {obj.name!r}")
    return checked
