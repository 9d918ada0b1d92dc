"""The 3D-lifted planar view: robot boxes, metre-marked ground, LIPM overlays, a following side view.

Following moves the world under a still camera: the robot's bodies (under the
``/robot`` frame) and the ground and overlays (under ``/world``) keep their world
coordinates, and both frames are shifted by the robot's x. That costs two small
messages a frame instead of a camera update (about ten times dearer in viser),
and the user's own orbit and zoom are never overridden. Every node is set only
when its rounded value changed, so a frame sends only what moved (a planted foot
sends nothing).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np
import viser
from viser import _messages

from biped.simulation import Overlay
from biped.terrain import Terrain

Pose = tuple[float, float, float]  # (x, z, angle) in the sagittal plane
Point = tuple[float, float]

NEAR_LEG, FAR_LEG = "left", "right"
"""The left leg is drawn nearer the camera (orange), the right one farther (blue)."""

LEG_COLOR = {NEAR_LEG: (235, 125, 40), FAR_LEG: (60, 110, 190)}
TORSO_COLOR = (110, 110, 124)
LEG_Y = {NEAR_LEG: -0.2, FAR_LEG: 0.2}
"""Depth offset of each leg; the camera looks from -y."""
LEG_DEPTH, TORSO_DEPTH = 0.07, 0.3
OVERLAY_Y = -0.35
"""Overlays sit on a plane in front of the near leg so the robot never hides them."""
BEHIND_TRAIL_Y = OVERLAY_Y + 0.02
"""The LIPM's predicted hip path, a broad band just behind the actual trail, which shows on it."""

GROUND_CHUNK = 10
"""Metres of ground (with a mark and label every metre) added at a time."""
GROUND_AHEAD, GROUND_BEHIND, GROUND_WIDTH = 25.0, 15.0, 1.2
GROUND_COLORS = ((214, 222, 206), (202, 212, 194))
"""Alternate chunks' colours."""
GROUND_DEPTH = 0.1
"""How far a terrain chunk's front face reaches below its lowest point (m)."""
DASH, DASH_GAP = 0.06, 0.06
"""Dashes of the constraint line (m)."""

TRAIL_SECONDS, TRAIL_SAMPLE = 4.0, 0.2
"""The hip trail: its length and the simulated time between its points (and its updates)."""
LANDINGS_SHOWN = 6
"""Recent steps whose commanded and actual landing points are marked."""
COMMANDED_HEIGHT, LANDED_HEIGHT = 0.12, 0.06
"""Heights of the landing ticks: the commanded one is taller, so both show where they coincide."""

CAMERA_OFFSET = np.array([-0.9, -7.0, 1.7])
"""Camera position relative to its look-at point: from the side, a little from the front-left and above."""
CAMERA_LOOK = np.array([0.9, 0.0, 0.7])
"""Look-at point relative to the robot: a little ahead, so the robot stands left of centre."""
CAMERA_FOV = math.radians(35.0)

ROOTS = ("/robot", "/world")
"""The two frames that following shifts: the robot's bodies, and the ground with the overlays."""
POSITION_STEP, ANGLE_STEP = 2e-3, 4e-3
"""Rounding of what is sent (m, rad): changes below these do not cost a message. In the
default view a pixel is 4-6 mm, and 4 mrad turns the end of a 0.5 m leg by 1 mm."""


def body_node(body: str) -> str:
    """Scene node of a body: ``torso`` -> ``/robot/torso``, ``left/shin`` -> ``/robot/left/shin``."""
    return f"/robot/{body}"


def pitch_quaternion(angle: float) -> tuple[float, float, float, float]:
    """wxyz of a counter-clockwise rotation by ``angle`` in the x-z plane, as seen from -y."""
    return (math.cos(angle / 2), 0.0, -math.sin(angle / 2), 0.0)


def _place(node: viser.SceneNodeHandle, position: tuple[float, float, float]) -> None:
    """``node.position = position`` without viser's per-call checks, which cost three quarters of a
    frame's drawing (viser 1.1 internals; ``position`` must be floats and ``node`` not removed)."""
    node._impl.position[:] = position
    node._impl.api._queue_scene_message(_messages.SetPositionMessage(node.name, position))


def _turn(node: viser.SceneNodeHandle, wxyz: tuple[float, float, float, float]) -> None:
    """``node.wxyz = wxyz`` the same way as :func:`_place`."""
    node._impl.wxyz[:] = wxyz
    node._impl.api._queue_scene_message(_messages.SetOrientationMessage(node.name, wxyz))


def _round(value: float, step: float) -> float:
    return round(value / step) * step


def _style(body: str) -> tuple[float, float, tuple[int, int, int]]:
    """(depth offset, box depth, colour) of a body."""
    leg = body.split("/")[0]
    if leg in LEG_Y:
        return LEG_Y[leg], LEG_DEPTH, LEG_COLOR[leg]
    return 0.0, TORSO_DEPTH, TORSO_COLOR


def _segments(points: Sequence[Point], y: float = OVERLAY_Y) -> np.ndarray:
    """(N-1, 2, 3) line segments through consecutive sagittal points (a dot for one point)."""
    xyz = np.array([(x, y, z) for x, z in points], dtype=np.float32)
    if len(xyz) == 1:
        xyz = np.repeat(xyz, 2, axis=0)
    return np.stack([xyz[:-1], xyz[1:]], axis=1)


def _ticks(xs: Sequence[float], height: float, terrain: Terrain) -> np.ndarray:
    """(N, 2, 3) upright ticks from the ground at each x (one at x = 0 for none: hide the node then)."""
    ground = [(x, terrain.height(x)) for x in xs or (0.0,)]
    return np.array([[(x, OVERLAY_Y, z), (x, OVERLAY_Y, z + height)] for x, z in ground], dtype=np.float32)


def _dashes(a: Point, b: Point) -> np.ndarray:
    """(N, 2, 3) dashes along the sagittal line from a to b (a dotted line in the thesis's figure)."""
    length = math.dist(a, b)
    starts = np.arange(0.0, max(length, 1e-9), DASH + DASH_GAP)
    ends = np.minimum(starts + DASH, length)
    ax, az, dx, dz = a[0], a[1], (b[0] - a[0]) / max(length, 1e-9), (b[1] - a[1]) / max(length, 1e-9)
    points = [
        [(ax + s * dx, OVERLAY_Y, az + s * dz), (ax + e * dx, OVERLAY_Y, az + e * dz)] for s, e in zip(starts, ends)
    ]
    return np.array(points, dtype=np.float32)


def ground_mesh(terrain: Terrain, start: float, end: float) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of the ground from x = start to end: its top, GROUND_WIDTH deep, and its front face."""
    points = terrain.profile(start, end)
    base = min(z for _, z in points) - GROUND_DEPTH
    edge = GROUND_WIDTH / 2
    vertices = [v for x, z in points for v in ((x, -edge, z), (x, edge, z), (x, -edge, base))]
    faces = []
    for i in range(len(points) - 1):
        near, far, low = 3 * i, 3 * i + 1, 3 * i + 2
        faces += [(near, near + 3, far + 3), (near, far + 3, far), (low, low + 3, near + 3), (low, near + 3, near)]
    return np.array(vertices, dtype=np.float32), np.array(faces, dtype=np.uint32)


class _Sent:
    """What was last sent of each node property, to send only rounded values that changed."""

    def __init__(self) -> None:
        self._values: dict[tuple[str, str], object] = {}

    def changed(self, node: str, prop: str, value: object) -> bool:
        """True (and remembered) if ``value`` differs from the last one sent."""
        key = (node, prop)
        if self._values.get(key) == value:
            return False
        self._values[key] = value
        return True

    def forget(self, node: str | None = None) -> None:
        """Forget one node (re-created) or all."""
        self._values = {} if node is None else {k: v for k, v in self._values.items() if k[0] != node}


@dataclasses.dataclass
class _OverlayNodes:
    leg: viser.LineSegmentsHandle
    trail: viser.LineSegmentsHandle
    target: viser.BoxHandle
    swing: viser.LineSegmentsHandle
    capture: viser.BoxHandle
    predicted: viser.LineSegmentsHandle
    commanded: viser.LineSegmentsHandle
    landed: viser.LineSegmentsHandle
    line: viser.LineSegmentsHandle


class Ground:
    """A long ground strip built in chunks around the robot, with a mark and label every metre.

    Flat ground is a strip of boxes; any other terrain a mesh of its profile.
    """

    def __init__(self, scene: viser.SceneApi, terrain: Terrain) -> None:
        self._scene = scene
        self._chunks: dict[int, viser.FrameHandle] = {}
        self.terrain = terrain

    def set_terrain(self, terrain: Terrain) -> None:
        """Draw this ground from now on (rebuilt only if it differs)."""
        if terrain != self.terrain:
            for chunk in self._chunks.values():
                chunk.remove()
            self._chunks.clear()
            self.terrain = terrain

    def cover(self, x: float) -> None:
        """Make sure the ground around ``x`` exists; drop chunks far away."""
        first = math.floor((x - GROUND_BEHIND) / GROUND_CHUNK)
        last = math.floor((x + GROUND_AHEAD) / GROUND_CHUNK)
        for index in [i for i in self._chunks if not first - 1 <= i <= last + 1]:
            self._chunks.pop(index).remove()
        for index in range(first, last + 1):
            if index not in self._chunks:
                self._chunks[index] = self._build(index)

    def forget(self) -> None:
        """The nodes are gone (their parent was removed)."""
        self._chunks.clear()

    def _build(self, index: int) -> viser.FrameHandle:
        start, scene = index * GROUND_CHUNK, self._scene
        name = f"/world/ground/{index}"
        chunk = scene.add_frame(name, show_axes=False)
        color, terrain = GROUND_COLORS[index % 2], self.terrain
        if terrain.flat:
            scene.add_box(
                f"{name}/strip",
                color=color,
                dimensions=(GROUND_CHUNK, GROUND_WIDTH, 0.1),
                position=(start + GROUND_CHUNK / 2, 0.0, -0.05),
                cast_shadow=False,
            )
        else:
            vertices, faces = ground_mesh(terrain, start, start + GROUND_CHUNK)
            scene.add_mesh_simple(
                f"{name}/strip", vertices, faces, color=color, side="double", flat_shading=True, cast_shadow=False
            )
        metres = range(start, start + GROUND_CHUNK)
        edge = GROUND_WIDTH / 2
        heights = {m: terrain.height(m) for m in metres}
        marks = np.array(
            [[(m, -edge, heights[m] + 0.002), (m, edge, heights[m] + 0.002)] for m in metres], dtype=np.float32
        )
        scene.add_line_segments(f"{name}/marks", marks, (70, 70, 70), thickness=0.015)
        for m in metres:
            at = (m, -edge - 0.05, heights[m])
            scene.add_label(f"{name}/label_{m}", f"{m} m", position=at, anchor="top-center", font_screen_scale=0.9)
        return chunk


class RobotScene:
    """Draws one simulation into a scene (``server.scene`` or one browser's ``client.scene``)."""

    def __init__(self, scene: viser.SceneApi, terrain: Terrain) -> None:
        self._scene = scene
        self._ground = Ground(scene, terrain)
        self._sent = _Sent()
        self._roots: tuple[viser.FrameHandle, ...] = ()
        self._shift = 0.0
        self._bodies: dict[str, viser.BoxHandle] = {}
        self._sizes: dict[str, tuple[float, float]] = {}
        self._overlays: _OverlayNodes | None = None
        self._trail: list[Point] = []
        self._trail_next = 0.0

    def build(self, sizes: Mapping[str, tuple[float, float]]) -> None:
        """(Re)create the robot's boxes for these body sizes (x extent, z extent)."""
        if not self._roots:
            at = (self._shift, 0.0, 0.0)
            self._roots = tuple(self._scene.add_frame(name, show_axes=False, position=at) for name in ROOTS)
        for name in set(self._bodies) - set(sizes):
            self._bodies.pop(name).remove()
        for name, (sx, sz) in sizes.items():
            if self._sizes.get(name) != (sx, sz) or name not in self._bodies:
                _, depth, color = _style(name)
                self._bodies[name] = self._scene.add_box(body_node(name), color=color, dimensions=(sx, depth, sz))
                self._sent.forget(body_node(name))
        self._sizes = dict(sizes)

    def resend(self) -> None:
        """Create every node again (a recorder that starts now must see the whole scene)."""
        for root in self._roots:
            root.remove()
        self._roots, self._bodies, self._overlays = (), {}, None
        self._ground.forget()
        self._sent.forget()
        self.build(dict(self._sizes))

    @property
    def overlays(self) -> _OverlayNodes | None:
        """The LIPM overlay nodes (None until the first frame)."""
        return self._overlays

    def set_terrain(self, terrain: Terrain) -> None:
        """Draw this ground (the run's, from its Reset on)."""
        self._ground.set_terrain(terrain)

    def clear_trail(self) -> None:
        self._trail.clear()
        self._trail_next = 0.0

    def draw(
        self,
        sim_time: float,
        poses: Mapping[str, Pose],
        overlay: Overlay,
        follow: bool,
        predicted: Sequence[Point],
        landings: Sequence[tuple[float, float]],
    ) -> None:
        """Put bodies and overlays in this state; unchanged nodes send nothing.

        ``predicted`` is the LIPM's hip path for the current step; ``landings`` the
        (commanded, actual) landing x of recent steps.
        """
        changed = self._sent.changed
        if follow:
            self._shift = -_round(overlay.com[0], POSITION_STEP)
        for name, (x, z, angle) in poses.items():
            handle = self._bodies.get(name)
            if handle is None:
                continue
            position = (_round(x, POSITION_STEP), _style(name)[0], _round(z, POSITION_STEP))
            if changed(handle.name, "position", position):
                _place(handle, position)
            angle = _round(angle, ANGLE_STEP)
            if changed(handle.name, "angle", angle):
                _turn(handle, pitch_quaternion(angle))
        if self._overlays is None:
            self._overlays = self._add_overlays(overlay)
        nodes, com = self._overlays, overlay.com
        leg = tuple(_round(v, POSITION_STEP) for v in (*overlay.pivot, *com))
        if changed("leg", "points", leg):
            nodes.leg.points = _segments([leg[:2], leg[2:]])
        if sim_time >= self._trail_next:
            self._trail_next = sim_time + TRAIL_SAMPLE
            self._trail.append(com)
            del self._trail[: -int(TRAIL_SECONDS / TRAIL_SAMPLE)]
            nodes.trail.points = _segments(self._trail)
        target = tuple(_round(v, POSITION_STEP) for v in overlay.target_foot)
        if changed("target", "x", target):
            _place(nodes.target, (target[0], 0.0, target[1] + 0.005))
        line = tuple((_round(x, POSITION_STEP), _round(z, POSITION_STEP)) for x, z in overlay.constraint_line)
        if changed("line", "points", line):
            nodes.line.points = _dashes(*line)
        swing = tuple((_round(x, POSITION_STEP), _round(z, POSITION_STEP)) for x, z in overlay.swing_path)
        if changed("swing", "points", swing):
            nodes.swing.points = _segments(swing)
        capture = (_round(overlay.capture_point, 2 * POSITION_STEP), _round(overlay.stance_foot[1], POSITION_STEP))
        if changed("capture", "x", capture):
            _place(nodes.capture, (capture[0], OVERLAY_Y, capture[1] + 0.1))
        predicted = tuple((_round(x, POSITION_STEP), _round(z, POSITION_STEP)) for x, z in predicted)
        if changed("predicted", "points", predicted):
            nodes.predicted.points = _segments(predicted, BEHIND_TRAIL_Y)
        landings = tuple(landings[-LANDINGS_SHOWN:])
        if changed("landings", "x", landings):
            terrain = self._ground.terrain
            nodes.commanded.points = _ticks([commanded for commanded, _ in landings], COMMANDED_HEIGHT, terrain)
            nodes.landed.points = _ticks([landed for _, landed in landings], LANDED_HEIGHT, terrain)
            nodes.commanded.visible = nodes.landed.visible = bool(landings)
        self._ground.cover(com[0])
        if changed("/", "shift", self._shift):
            for root in self._roots:
                _place(root, (self._shift, 0.0, 0.0))

    def _add_overlays(self, overlay: Overlay) -> _OverlayNodes:
        scene, dot = self._scene, _segments([overlay.com])
        return _OverlayNodes(
            leg=scene.add_line_segments("/world/lipm/leg", dot, (40, 160, 70), thickness=0.025),
            trail=scene.add_line_segments("/world/lipm/com_trail", dot, (150, 80, 190), thickness=0.012),
            target=scene.add_box(
                "/world/lipm/target_footstep",
                color=(220, 40, 40),
                dimensions=(0.38, 0.4, 0.01),
                opacity=0.6,
                cast_shadow=False,
            ),
            swing=scene.add_line_segments("/world/lipm/swing_path", dot, (230, 170, 30), thickness=0.015),
            capture=scene.add_box(
                "/world/lipm/capture_point", color=(200, 40, 160), dimensions=(0.02, 0.3, 0.2), cast_shadow=False
            ),
            predicted=scene.add_line_segments("/world/lipm/predicted_path", dot, (120, 200, 240), thickness=0.035),
            commanded=scene.add_line_segments(
                "/world/lipm/landing_commanded", dot, (220, 40, 40), thickness=0.02, visible=False
            ),
            landed=scene.add_line_segments(
                "/world/lipm/landing_actual", dot, (20, 120, 60), thickness=0.03, visible=False
            ),
            line=scene.add_line_segments("/world/lipm/constraint_line", dot, (60, 60, 60), thickness=0.012),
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
