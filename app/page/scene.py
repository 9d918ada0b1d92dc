"""The 3D-lifted planar view: robot boxes, metre-marked ground, LIPM overlays, a following side view.

The worker works out each frame's node values (`app.sim.scene_frame`); this module holds
the nodes and sends those values. Following moves the world under a still camera: the
ground and overlays (under ``/world``) keep their world coordinates and that frame is
shifted by the robot's x; the robot's boxes (under ``/robot``, which stays put) are sent
already shifted. That costs one small message a frame instead of a camera update (which
viser makes far dearer), and the user's own orbit and zoom are never overridden. A frame
sends only what moved: the robot's boxes with the two rods among them in one message, the
world's shift in another, the overlays that change once a step in a third; the bare torso
frame goes with the hip trail's samples, a few times a second.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import viser

from app.page.ground import Ground
from app.sim.scene_frame import (
    CAPTURE_RGB,
    LEG_RGB,
    POSITION_STEP,
    PREDICTED_RGB,
    SceneFrame,
    box_scales,
    box_styles,
    rounded,
    segments,
)
from app.viser_internals import place, update
from biped.terrain import Terrain

POINT_FOOT_MARK = 0.06
"""Length of the target footstep marker for a robot without feet (m)."""

CAMERA_OFFSET = np.array([-0.9, -7.0, 1.7])
"""Camera position relative to its look-at point: from the side, a little from the front-left and above."""
CAMERA_LOOK = np.array([0.9, 0.0, 0.7])
"""Look-at point relative to the robot: a little ahead, so the robot stands left of centre."""
CAMERA_FOV = math.radians(35.0)

ROOTS = ("/robot", "/world")
"""The robot's frame (fixed) and the world's (the ground with the overlays, which following shifts)."""


def body_node(body: str) -> str:
    """Scene node of a body: ``torso`` -> ``/robot/torso``, ``left/shin`` -> ``/robot/left/shin``."""
    return f"/robot/{body}"


def add_boxes(
    scene: viser.SceneApi, name: str, scales: np.ndarray, colors: np.ndarray | tuple[int, int, int], **style: Any
) -> viser.BatchedMeshHandle:
    """One batched mesh of unit boxes scaled by the rows of ``scales``, at the origin until posed."""
    vertices, faces = _unit_box()
    return scene.add_batched_meshes_simple(
        name,
        vertices,
        faces,
        batched_wxyzs=np.tile(np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32), (len(scales), 1)),
        batched_positions=np.zeros((len(scales), 3), dtype=np.float32),
        batched_scales=scales,
        batched_colors=colors,
        lod="off",
        **style,
    )


def shifted(positions: np.ndarray, shift: float) -> np.ndarray:
    """``positions`` moved by ``shift`` in x (a new array: a queued message keeps its own)."""
    moved = positions.copy()
    moved[:, 0] += shift
    return moved


def _unit_box() -> tuple[np.ndarray, np.ndarray]:
    """Vertices and outward-facing triangles of a 1 m cube centred on the origin."""
    vertices = np.array([(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], dtype=np.float32)
    quads = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))
    faces = np.array([tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))], dtype=np.uint32)
    return vertices, faces


@dataclasses.dataclass
class _OverlayNodes:
    trail: viser.LineSegmentsHandle
    target: viser.BoxHandle
    steps: viser.LineSegmentsHandle
    """What changes once a step: the LIPM's predicted hip path, the swing foot's planned path, the
    commanded and actual landings."""


@dataclasses.dataclass
class _Latest:
    """The newest value of every node, sent or still to send (what a scene sent again starts from)."""

    bodies: tuple[np.ndarray, np.ndarray] | None = None
    scales: np.ndarray | None = None
    torso: tuple[float, float, float] | None = None
    trail: np.ndarray | None = None
    target: tuple[float, float, float] | None = None
    steps: tuple[np.ndarray, np.ndarray] | None = None
    hip_x: float | None = None


NODES = ("bodies", "scales", "torso", "trail", "target", "steps")
"""The node values of a `SceneFrame` that `_Latest` keeps (all but ``hip_x``)."""


class RobotScene:
    """Draws one simulation into a scene (``server.scene`` or one browser's ``client.scene``).

    The robot's boxes are the instances of one batched mesh (``/robot/bodies``), followed
    by two rods: the LIPM leg from the pivot to the hip and the capture point's mark. A
    frame moves them all in one message. ``/robot/torso`` is a bare frame at the torso's
    position, for tools that track the robot, moved at each sample of the hip's trail.
    """

    def __init__(self, scene: viser.SceneApi, terrain: Terrain) -> None:
        self._scene = scene
        self._ground = Ground(scene, terrain)
        self._roots: tuple[viser.FrameHandle, ...] = ()  # ROOTS
        self._shift = 0.0
        self._sent_shift: float | None = None  # the shift the boxes and the world were last sent at
        self._bodies: viser.BatchedMeshHandle | None = None
        self._torso: viser.FrameHandle | None = None
        self._sizes: dict[str, tuple[float, float]] = {}
        self._overlays: _OverlayNodes | None = None
        self._latest = _Latest()
        self._pending: set[str] = set()
        """The nodes of ``_latest`` not yet sent."""

    def build(self, sizes: Mapping[str, tuple[float, float]]) -> None:
        """(Re)create the robot's boxes for these body sizes (x extent, z extent)."""
        if not self._roots:
            robot, world = ROOTS
            self._roots = (
                self._scene.add_frame(robot, show_axes=False),
                self._scene.add_frame(world, show_axes=False, position=(self._shift, 0.0, 0.0)),
            )
            self._torso = self._scene.add_frame(body_node("torso"), show_axes=False)
        if self._bodies is not None and self._sizes == dict(sizes):
            return
        if self._bodies is not None:
            self._bodies.remove()
        colors = [color for _, _, color in box_styles(list(sizes))] + [LEG_RGB, CAPTURE_RGB]
        self._bodies = add_boxes(self._scene, body_node("bodies"), box_scales(sizes), np.array(colors, dtype=np.uint8))
        self._sizes = dict(sizes)
        self._latest.bodies = self._latest.scales = None  # another robot's: its next frame poses it
        self._sent_shift = None
        if self._overlays is not None:
            self._overlays.target.dimensions = self._footprint()

    def resend(self) -> None:
        """Create every node again (a recorder that starts now must see the whole scene)."""
        for root in self._roots:
            root.remove()
        self._roots, self._bodies, self._torso, self._overlays = (), None, None, None
        self._ground.forget()
        latest = dataclasses.replace(self._latest)  # build() forgets the boxes' values: this robot's are kept
        self.build(dict(self._sizes))
        self._latest = latest
        self._pending = set(NODES)

    @property
    def bodies(self) -> viser.BatchedMeshHandle | None:
        """The robot's boxes, one instance per body in the order of the sizes built, then the two rods."""
        return self._bodies

    @property
    def overlays(self) -> _OverlayNodes | None:
        """The LIPM overlay nodes (None until the first frame)."""
        return self._overlays

    def set_terrain(self, terrain: Terrain) -> None:
        """Draw this ground (the run's, from its Reset on)."""
        self._ground.set_terrain(terrain)

    def take(self, frame: SceneFrame) -> None:
        """Keep a frame's new node values to send at the next `draw` (a frame not drawn is not lost)."""
        latest, pending = self._latest, self._pending
        if frame.bodies is not None and len(frame.bodies[0]) != len(self._sizes) + 2:
            return  # The last frame of the robot before a Reset that changed it.
        latest.hip_x = frame.hip_x
        for name in NODES:
            value = getattr(frame, name)
            if value is not None:
                setattr(latest, name, value)
                pending.add(name)

    def draw(self, follow: bool) -> None:
        """Send the node values taken since the last draw; unchanged nodes send nothing."""
        latest, pending = self._latest, self._pending
        if latest.hip_x is None:
            return
        if follow:
            self._shift = -rounded(latest.hip_x, POSITION_STEP)
        if self._overlays is None:
            self._overlays = self._add_overlays(latest.hip_x)
        nodes, shift = self._overlays, self._shift
        moved = "bodies" in pending or shift != self._sent_shift
        if self._bodies is not None and latest.bodies is not None and moved:
            positions, wxyzs = latest.bodies
            props = {"batched_positions": shifted(positions, shift), "batched_wxyzs": wxyzs}
            if "scales" in pending and latest.scales is not None:
                props["batched_scales"] = latest.scales
            update(self._bodies, **props)
        if "torso" in pending and self._torso is not None and latest.torso is not None:
            place(self._torso, latest.torso)
        if "trail" in pending and latest.trail is not None:
            update(nodes.trail, points=latest.trail)
        if "target" in pending and latest.target is not None:
            place(nodes.target, latest.target)
        if "steps" in pending and latest.steps is not None:
            points, colors = latest.steps
            update(nodes.steps, points=points, colors=colors)
        self._ground.cover(latest.hip_x)
        if shift != self._sent_shift:
            place(self._roots[1], (shift, 0.0, 0.0))
        self._sent_shift = shift
        pending.clear()

    def _footprint(self) -> tuple[float, float, float]:
        """The target footstep marker's size: the robot's foot (a small square for point feet)."""
        foot = self._sizes.get("left/foot")
        return (foot[0] if foot else POINT_FOOT_MARK, 0.4, 0.01)

    def _add_overlays(self, hip_x: float) -> _OverlayNodes:
        scene, dot = self._scene, segments([(hip_x, 0.0)])
        return _OverlayNodes(
            trail=scene.add_line_segments("/world/lipm/hip_trail", dot, (150, 80, 190), thickness=0.012),
            target=scene.add_box(
                "/world/lipm/target_footstep",
                color=(220, 40, 40),
                dimensions=self._footprint(),
                opacity=0.6,
                cast_shadow=False,
            ),
            steps=scene.add_line_segments("/world/lipm/steps", dot, PREDICTED_RGB, thickness=0.03),
        )


def side_view(camera: viser.CameraHandle | viser.InitialCameraConfig) -> None:
    """Point a camera at the robot from the side (the robot sits at x = 0 of the view while followed)."""
    camera.fov = CAMERA_FOV
    camera.position = CAMERA_LOOK + CAMERA_OFFSET  # Position first: on a CameraHandle it drags look_at along.
    camera.look_at = CAMERA_LOOK
    if isinstance(camera, viser.CameraHandle):
        camera.up_direction = (0.0, 0.0, 1.0)
    else:
        camera.up = (0.0, 0.0, 1.0)
