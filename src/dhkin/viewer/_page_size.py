"""The size of a page (or of an animation sent) estimated before anything is built, and the
refusal of one larger than :data:`MAX_PAGE_BYTES` or than the memory available."""

from __future__ import annotations

import contextlib
import math
import os
from pathlib import Path

import coal
import meshcat
import numpy as np

from dhkin import _memory
from dhkin.errors import InvalidInputError
from dhkin.robot import Robot

# [bytes] the largest page export_html writes, and the largest animation a viewer sends. The
# animation is one base64 string in the page, at most 132 bytes per moving node and frame (127
# measured; the M-710iC/50 moves 15 nodes: 33 000 frames in 64 MiB, over 1000 s at 30 frames/s);
# building it takes ~2 ms a frame and ~8 bytes of memory per byte of page (export_html: all in
# this process; a live viewer's server holds a copy of the animation besides).
MAX_PAGE_BYTES = 64 * 2**20
MIB = 2**20
# [bytes] one moving node at one frame of an animation, in the page: its position and quaternion
# keys as msgpack (at most 99 bytes: two frame numbers, 3 + 4 float64 and the keys' names) in
# base64 (× 4/3)
_KEYFRAME_BYTES = 132.0
_TRACE_RATE = 100.0  # [Hz] the samples of a flange trace (Viewer.flange_trace's default)
_TRACE_POINT_BYTES = 16.0  # [bytes] one trace point: 3 float32 in base64
_SCENE_BYTES = 256 * 1024  # [bytes] what a page holds besides its script, meshes and animation
# [bytes of memory per byte of page] building a page: the animation's Python objects, its
# message, the scene's copy and the page itself (measured: 7.7 on a 23.5 MiB page of the
# M-710iC/50, the scene kept in this process; 13 on a 22 MB page when a server held it)
_PAGE_MEMORY_FACTOR = 16.0
_SCRIPT = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"


def _animated_nodes(robot: Robot) -> int:
    """How many nodes an animation of ``robot`` moves: its visuals, the flange and TCP triads."""
    tool = not np.array_equal(robot.T_flange_tcp, np.eye(4))
    return len(robot.visual_model().geometryObjects) + 1 + int(tool)


def _fixed_page_bytes(robot: Robot) -> float:
    """[bytes] a page of ``robot`` without its animation and trace: meshcat's script, the mesh
    files (in base64) and the rest of the scene."""
    size = float(_SCRIPT.stat().st_size) if _SCRIPT.is_file() else 1e6
    meshes = {o.meshPath for o in robot.visual_model().geometryObjects
              if o.meshPath and not isinstance(o.geometry, coal.ShapeBase)}  # fmt: skip
    for mesh in meshes:
        with contextlib.suppress(OSError):  # the viewer names a missing mesh (MeshError)
            size += os.path.getsize(mesh) * 4 / 3
    return size + _SCENE_BYTES


def _floor_digits(x: float, digits: int = 3) -> float:
    """``x`` > 0 rounded down to ``digits`` significant digits (a limit quoted that still holds)."""
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(x)))
    return math.floor(x * scale) / scale


def _require_page_room(duration: float, fps: float, nodes: int, fixed: float) -> float:
    """Refuse an animation of ``duration`` [s] at ``fps`` [Hz] moving ``nodes`` nodes whose page
    (``fixed`` [bytes] besides the animation) would exceed :data:`MAX_PAGE_BYTES`, or whose
    building would not fit in memory; returns the page's estimated size [bytes].

    Raises:
        InvalidInputError: naming ``fps`` (with the largest rate that fits) or, when no rate
            fits, ``trajectory``.
        InsufficientMemoryError: the page fits the limit but not the memory available now.
    """
    per_frame = nodes * _KEYFRAME_BYTES
    size = fixed + (duration * fps + 2.0) * per_frame  # frames: traj.times(fps) has ≤ d·fps + 2
    if not size <= MAX_PAGE_BYTES:
        detail = (
            f"the page would be about {size / MIB:.4g} MiB for {nodes} moving nodes; the limit "
            f"is {MAX_PAGE_BYTES / MIB:g} MiB (dhkin.viewer.MAX_PAGE_BYTES)"
        )
        top = ((MAX_PAGE_BYTES - fixed) / per_frame - 2.0) / duration
        if top > 0:
            expected = f"at most {_floor_digits(top):g} Hz for this {duration:.6g}-s trajectory"
            raise InvalidInputError("fps", fps, expected, detail)
        raise InvalidInputError(
            "trajectory", f"{duration:.6g} s", "a trajectory whose page fits the limit", detail
        )
    _memory.require(size * _PAGE_MEMORY_FACTOR, "fps", fps, f"a page of about {size / MIB:.3g} MiB")
    return size
