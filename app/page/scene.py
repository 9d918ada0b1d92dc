"""The 3D-lifted planar view: robot boxes, metre-marked ground, LIPM overlays, a following side view.

Following moves the world under a still camera: the ground and overlays (under
``/world``) keep their world coordinates and that frame is shifted by the robot's
x; the robot's boxes (under ``/robot``, which stays put) are sent already shifted.
That costs one small message a frame instead of a camera update (which viser
makes far dearer), and the user's own orbit and zoom are never overridden. Every
node is set only when its rounded value changed, so a frame sends only what
moved: the robot's boxes with the two overlays that move every frame (the LIPM
leg and the capture point, thin rods among the boxes) in one message, the
world's shift in another, the overlays that change once a step in a third; the
bare torso frame goes with the hip trail's samples, a few times a second.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import viser

from app.page.ground import Ground
from app.viser_internals import place, update
from biped.engines.core import Overlay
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

DASH, DASH_GAP = 0.06, 0.06
"""Dashes of the constraint line (m)."""

TRAIL_SECONDS, TRAIL_SAMPLE = 4.0, 0.2
"""The hip trail: its length and the simulated time between its points (and its updates)."""
LANDINGS_SHOWN = 6
"""Recent steps whose commanded and actual landing points are marked."""
COMMANDED_HEIGHT, LANDED_HEIGHT, CAPTURE_HEIGHT = 0.12, 0.06, 0.2
"""Heights of the landing ticks (the commanded one is taller, so both show where they coincide)
and of the capture point's mark."""
LEG_RGB, SWING_RGB, CAPTURE_RGB = (40, 160, 70), (230, 170, 30), (200, 40, 160)
ROD = 0.02
"""Width and depth of the rods drawn among the robot's boxes: the LIPM leg and the capture point's mark (m)."""
PREDICTED_RGB, COMMANDED_RGB, LANDED_RGB = (120, 200, 240), (220, 40, 40), (20, 120, 60)
POINT_FOOT_MARK = 0.06
"""Length of the target footstep marker for a robot without feet (m)."""
LINE_RGB = (60, 60, 60)
"""The constraint line the hip follows (dashed)."""

CAMERA_OFFSET = np.array([-0.9, -7.0, 1.7])
"""Camera position relative to its look-at point: from the side, a little from the front-left and above."""
CAMERA_LOOK = np.array([0.9, 0.0, 0.7])
"""Look-at point relative to the robot: a little ahead, so the robot stands left of centre."""
CAMERA_FOV = math.radians(35.0)

ROOTS = ("/robot", "/world")
"""The robot's frame (fixed) and the world's (the ground with the overlays, which following shifts)."""
POSITION_STEP, ANGLE_STEP = 2e-3, 4e-3
"""Rounding of what is sent (m, rad): changes below these do not cost a message. Both stay
below a pixel of the default view: 4 mrad turns the end of a 0.5 m leg by 2 mm."""
_POSE_STEP = np.array([POSITION_STEP, POSITION_STEP, ANGLE_STEP])
ROD_LENGTH_STEP = 0.01
"""Rounding of the LIPM leg rod's length (m): its far end is at most half of it off, about a pixel."""


def body_node(body: str) -> str:
    """Scene node of a body: ``torso`` -> ``/robot/torso``, ``left/shin`` -> ``/robot/left/shin``."""
    return f"/robot/{body}"


def pitch_quaternions(angles: np.ndarray) -> np.ndarray:
    """(N, 4) wxyz of counter-clockwise rotations by ``angles`` in the x-z plane, as seen from -y."""
    half = angles / 2
    wxyzs = np.zeros((len(angles), 4), dtype=np.float32)
    wxyzs[:, 0], wxyzs[:, 2] = np.cos(half), -np.sin(half)
    return wxyzs


def box_poses(poses: np.ndarray, depths: np.ndarray | float, shift: float = 0.0) -> dict[str, np.ndarray]:
    """The batched-mesh properties that put boxes at sagittal ``poses`` (rows of x, z, angle), at
    ``depths`` (y) and shifted by ``shift`` in x."""
    positions = np.empty((len(poses), 3), dtype=np.float32)
    positions[:, 0], positions[:, 1], positions[:, 2] = poses[:, 0] + shift, depths, poses[:, 1]
    return {"batched_positions": positions, "batched_wxyzs": pitch_quaternions(poses[:, 2])}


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


def _round(value: float, step: float) -> float:
    return round(value / step) * step


def _style(body: str) -> tuple[float, float, tuple[int, int, int]]:
    """(depth offset, box depth, colour) of a body."""
    leg = body.split("/")[0]
    if leg in LEG_Y:
        return LEG_Y[leg], LEG_DEPTH, LEG_COLOR[leg]
    return 0.0, TORSO_DEPTH, TORSO_COLOR


def _segments(points: Sequence[Point], y: float = OVERLAY_Y) -> np.ndarray:
    """(N-1, 2, 3) line segments through consecutive sagittal points (a dot for one point, none for none)."""
    xyz = np.array([(x, y, z) for x, z in points], dtype=np.float32).reshape(-1, 3)
    if len(xyz) == 1:
        xyz = np.repeat(xyz, 2, axis=0)
    return np.stack([xyz[:-1], xyz[1:]], axis=1)


def _ticks(xs: Sequence[float], height: float, terrain: Terrain) -> np.ndarray:
    """(N, 2, 3) upright marks from the ground at each x."""
    marks = np.empty((len(xs), 2, 3), dtype=np.float32)
    marks[:, :, 0] = np.asarray(xs, dtype=np.float32)[:, None]
    marks[:, :, 1] = OVERLAY_Y
    marks[:, 0, 2] = [terrain.height(x) for x in xs]
    marks[:, 1, 2] = marks[:, 0, 2] + height
    return marks


def _dashes(a: Point, b: Point) -> np.ndarray:
    """(N, 2, 3) dashes along the sagittal line from a to b (a dotted line in the thesis's figure)."""
    length = max(math.dist(a, b), 1e-9)
    starts = np.arange(0.0, length, DASH + DASH_GAP)
    along = np.stack((starts, np.minimum(starts + DASH, length)), axis=1)  # (N, 2) distances from a
    dashes = np.empty((len(starts), 2, 3), dtype=np.float32)
    dashes[:, :, 0] = a[0] + along * (b[0] - a[0]) / length
    dashes[:, :, 1] = OVERLAY_Y
    dashes[:, :, 2] = a[1] + along * (b[1] - a[1]) / length
    return dashes


def _set_lines(node: viser.LineSegmentsHandle, *parts: tuple[np.ndarray, tuple[int, int, int]]) -> None:
    """Draw these groups of segments, each in its colour, as one node in one message."""
    points = np.concatenate([segments for segments, _ in parts])
    colors = np.concatenate([np.full((len(segments), 2, 3), rgb, dtype=np.uint8) for segments, rgb in parts])
    if not len(points):  # Nothing to show: one invisible dot.
        points, colors = np.zeros((1, 2, 3), dtype=np.float32), np.zeros((1, 2, 3), dtype=np.uint8)
    update(node, points=points, colors=colors)


def _unit_box() -> tuple[np.ndarray, np.ndarray]:
    """Vertices and outward-facing triangles of a 1 m cube centred on the origin."""
    vertices = np.array([(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], dtype=np.float32)
    quads = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))
    faces = np.array([tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))], dtype=np.uint32)
    return vertices, faces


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
    trail: viser.LineSegmentsHandle
    target: viser.BoxHandle
    steps: viser.LineSegmentsHandle
    """What changes once a step: the LIPM's predicted hip path, the swing foot's planned path, the
    commanded and actual landings."""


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
        self._sent = _Sent()
        self._roots: tuple[viser.FrameHandle, ...] = ()  # ROOTS
        self._shift = 0.0
        self._bodies: viser.BatchedMeshHandle | None = None
        self._torso: viser.FrameHandle | None = None
        self._sizes: dict[str, tuple[float, float]] = {}
        self._depths = np.zeros(0)
        self._scales = np.zeros((0, 3))
        self._overlays: _OverlayNodes | None = None
        self._trail: list[Point] = []
        self._trail_next = 0.0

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
        styles = [_style(name) for name in sizes]
        self._depths = np.array([y for y, _, _ in styles] + [OVERLAY_Y, OVERLAY_Y])
        self._scales = np.array(
            [(sizes[n][0], depth, sizes[n][1]) for n, (_, depth, _) in zip(sizes, styles)]
            + [(ROD, ROD, 1.0), (ROD, ROD, CAPTURE_HEIGHT)],
            dtype=np.float32,
        )
        self._bodies = add_boxes(
            self._scene,
            body_node("bodies"),
            self._scales,
            np.array([color for _, _, color in styles] + [LEG_RGB, CAPTURE_RGB], dtype=np.uint8),
        )
        self._sent.forget("bodies")
        self._sizes = dict(sizes)
        if self._overlays is not None:
            self._overlays.target.dimensions = self._footprint()

    def resend(self) -> None:
        """Create every node again (a recorder that starts now must see the whole scene)."""
        for root in self._roots:
            root.remove()
        self._roots, self._bodies, self._torso, self._overlays = (), None, None, None
        self._ground.forget()
        self._sent.forget()
        self.build(dict(self._sizes))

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
            self._shift = -_round(overlay.hip[0], POSITION_STEP)
        self._draw_robot(poses, overlay)
        if self._overlays is None:
            self._overlays = self._add_overlays(overlay)
        nodes, hip = self._overlays, overlay.hip
        if sim_time >= self._trail_next:  # A sample of the hip's trail, and of the torso for its frame.
            self._trail_next = sim_time + TRAIL_SAMPLE
            self._trail.append(hip)
            del self._trail[: -int(TRAIL_SECONDS / TRAIL_SAMPLE)]
            update(nodes.trail, points=_segments(self._trail))
            x, z, _ = poses.get("torso", (0.0, 0.0, 0.0))
            torso = (_round(x, POSITION_STEP), 0.0, _round(z, POSITION_STEP))
            if self._torso is not None and changed("torso", "position", torso):
                place(self._torso, torso)
        if changed("target", "raw", overlay.target_foot):
            target = tuple(_round(v, POSITION_STEP) for v in overlay.target_foot)
            if changed("target", "x", target):
                place(nodes.target, (target[0], 0.0, target[1] + 0.005))
        shown = tuple(landings[-LANDINGS_SHOWN:])
        if changed("steps", "raw", (predicted, overlay.swing_path, shown, overlay.constraint_line)):
            self._draw_steps(predicted, overlay, shown)
        self._ground.cover(hip[0])
        if changed("/", "shift", self._shift):
            place(self._roots[1], (self._shift, 0.0, 0.0))

    def _draw_steps(self, predicted: Sequence[Point], overlay: Overlay, shown: tuple[tuple[float, float], ...]) -> None:
        """The overlays that change once a step, when their rounded values changed."""
        nodes = self._overlays
        assert nodes is not None
        steps = (
            tuple((_round(x, POSITION_STEP), _round(z, POSITION_STEP)) for x, z in predicted),
            tuple((_round(x, POSITION_STEP), _round(z, POSITION_STEP)) for x, z in overlay.swing_path),
            shown,
            tuple((_round(x, POSITION_STEP), _round(z, POSITION_STEP)) for x, z in overlay.constraint_line),
        )
        if self._sent.changed("steps", "lines", steps):
            path, swing, shown, line = steps
            terrain = self._ground.terrain
            _set_lines(
                nodes.steps,
                (_segments(path, BEHIND_TRAIL_Y), PREDICTED_RGB),
                (_segments(swing), SWING_RGB),
                (_ticks([commanded for commanded, _ in shown], COMMANDED_HEIGHT, terrain), COMMANDED_RGB),
                (_ticks([landed for _, landed in shown], LANDED_HEIGHT, terrain), LANDED_RGB),
                (_dashes(*line), LINE_RGB),
            )

    def _draw_robot(self, poses: Mapping[str, Pose], overlay: Overlay) -> None:
        """All boxes and rods in one message, when their rounded poses changed."""
        if self._bodies is None:
            return
        try:
            rows = [poses[name] for name in self._sizes]
        except KeyError:
            return  # Poses of another robot (the frame before a Reset's first one).
        (px, pz), (hx, hz), capture = overlay.pivot, overlay.hip, overlay.capture_point
        rows.append(((px + hx) / 2, (pz + hz) / 2, math.atan2(px - hx, hz - pz)))  # The leg rod: pivot to hip.
        rows.append((capture, self._ground.terrain.height(capture) + CAPTURE_HEIGHT / 2, 0.0))
        steps = np.rint(np.array(rows) / _POSE_STEP)
        if self._sent.changed("bodies", "poses", (steps.tobytes(), self._shift)):
            props = box_poses(steps * _POSE_STEP, self._depths, self._shift)
            leg = _round(math.hypot(hx - px, hz - pz), ROD_LENGTH_STEP)
            if self._sent.changed("bodies", "leg", leg):  # The rod's length: sent when it changed by a step.
                props["batched_scales"] = scales = self._scales.copy()  # New: a queued message keeps its array.
                scales[-2, 2] = max(leg, ROD_LENGTH_STEP)
            update(self._bodies, **props)

    def _footprint(self) -> tuple[float, float, float]:
        """The target footstep marker's size: the robot's foot (a small square for point feet)."""
        foot = self._sizes.get("left/foot")
        return (foot[0] if foot else POINT_FOOT_MARK, 0.4, 0.01)

    def _add_overlays(self, overlay: Overlay) -> _OverlayNodes:
        scene, dot = self._scene, _segments([overlay.hip])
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
