"""Meshcat viewer: show configurations, stream trajectories live, send animations, export HTML.

``Viewer(robot)`` starts its own meshcat server (on 127.0.0.1 only, web and ZeroMQ ports; the
next free port when one is taken) or connects to one given by ``zmq_url``, and loads the robot's
URDF visuals through Pinocchio's ``MeshcatVisualizer``. The servers it starts are stopped by
:meth:`Viewer.close`, when the viewer is garbage-collected and at interpreter exit (meshcat's own
``close`` leaves them running); a server whose Python process dies without stopping it (SIGKILL,
a crash) ends by itself within a second, when the pipe from that process closes.
:func:`export_html` starts none: its scene goes through meshcat's own server code in the Python
process, which writes the page a server would.

Only the robot's own mesh files reach the scene (and so a page made from it): each mesh, and each
texture or material file it names, must lie inside the robot's asset folders (the URDF's package
or directory, the ``DHKIN_PACKAGE_PATH`` folders, example-robot-data's models; see
:mod:`dhkin._meshes`), else :class:`MeshError` names the file and why, before anything is sent.

Every object a viewer draws lives below one node, the viewer's **root** (``/meshcat/dhkin`` in the
page), whose frame is the world frame (z up, [m]): the robot under ``robot`` (that node at the
robot's ``T_world_base``, its links below it in the base frame), frame triads under
``frames/<name>`` (the ``flange`` triad, and ``tcp`` with a tool, follow the robot in
:meth:`Viewer.show`, :meth:`Viewer.stream` and :meth:`Viewer.animate`), traces under
``traces/<name>``, point clouds under ``points/<name>``, a collision scene's obstacles under
``scene/<name>`` (:meth:`Viewer.draw_scene`) and the marks of a contact under ``contacts/<shape>``
(:meth:`Viewer.mark_contact`) and the grid under ``grid``. Framing the camera moves that root as a
whole (with meshcat's axes), so no object ever moves relative to another. Drawing code reaches a
node only through :meth:`Viewer.node` (``viewer.meshcat`` is the root node itself): a path that
would leave the root (a leading ``/``, an empty, ``.`` or ``..`` part, which meshcat would read from
the page's top) is refused. Units are metres and seconds.

The grid (the floor) lies in the plane the robot stands on, its base frame's z = 0 plane
(:func:`dhkin.collision.standing_height`), where ``Floor()`` puts a scene's floor.
"""

# the public names of the parts below (server, connection, meshes, page size, shapes, camera,
# the Viewer, export_html), all reachable as dhkin.viewer.<name>
from dhkin._meshes import PACKAGE_PATH_ENV as PACKAGE_PATH_ENV
from dhkin.viewer._camera import CAMERA_DIRECTION as CAMERA_DIRECTION
from dhkin.viewer._camera import CAMERA_FOV_DEG as CAMERA_FOV_DEG
from dhkin.viewer._camera import FRAME_MARGIN as FRAME_MARGIN
from dhkin.viewer._camera import FRAME_MIN_EXTENT as FRAME_MIN_EXTENT
from dhkin.viewer._connection import ROOT as ROOT
from dhkin.viewer._page_size import MAX_PAGE_BYTES as MAX_PAGE_BYTES
from dhkin.viewer._page_size import MIB as MIB
from dhkin.viewer._server import STDERR_TAIL as STDERR_TAIL
from dhkin.viewer._server import start_server, stop_server
from dhkin.viewer._shapes import FLOOR_DRAWN_SIZE as FLOOR_DRAWN_SIZE
from dhkin.viewer._shapes import FLOOR_DRAWN_THICKNESS as FLOOR_DRAWN_THICKNESS
from dhkin.viewer._shapes import GRID_SIZE as GRID_SIZE
from dhkin.viewer._shapes import GRID_SPACING as GRID_SPACING
from dhkin.viewer._static_page import export_html
from dhkin.viewer._viewer import Viewer

__all__ = [
    "Viewer",
    "export_html",
    "start_server",
    "stop_server",
]
