"""What the 3D view sends of a simulation each frame, worked out beside the simulation (in the worker process).

A :class:`SceneComposer` turns a simulation's bodies and LIPM overlay into a
:class:`SceneFrame`: each node's new value, rounded, or None where nothing changed since
the last frame. The server only hands those values to viser (`app.page.scene`), so what a
tab's frame costs in Python is spent in the workers, beside the physics. The robot's boxes
and the two rods drawn among them (the LIPM leg and the capture point's mark) are one
batched mesh, posed by one pair of arrays; the overlays that change once a step are one
set of line segments. It imports numpy and ``biped`` only, never viser.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np

from biped.engines.core import Overlay
from biped.telemetry import StepRecord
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
LINE_RGB = (60, 60, 60)
"""The constraint line the hip follows (dashed)."""

POSITION_STEP, ANGLE_STEP = 2e-3, 4e-3
"""Rounding of what is sent (m, rad): changes below these do not cost a message. Both stay
below a pixel of the default view: 4 mrad turns the end of a 0.5 m leg by 2 mm."""
_POSE_STEP = np.array([POSITION_STEP, POSITION_STEP, ANGLE_STEP])
ROD_LENGTH_STEP = 0.01
"""Rounding of the LIPM leg rod's length (m): its far end is at most half of it off, about a pixel."""


@dataclass(frozen=True, slots=True, eq=False)
class SceneFrame:
    """One frame's new node values (None: unchanged since the frame before), in world metres; equal when every
    value is, array by array."""

    hip_x: float  # m, where the robot is: the ground is built around it, and following shifts the world by it
    bodies: tuple[np.ndarray, np.ndarray] | None = None  # (N, 3) positions and (N, 4) wxyz of the boxes and rods
    scales: np.ndarray | None = None  # (N, 3), when the LIPM leg rod's length changed
    torso: tuple[float, float, float] | None = None  # the bare torso frame, at each sample of the hip's trail
    trail: np.ndarray | None = None  # (N, 2, 3) segments of the hip's trail
    target: tuple[float, float, float] | None = None  # the target footstep's marker
    steps: tuple[np.ndarray, np.ndarray] | None = None  # (N, 2, 3) segments and their colours, once a step

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SceneFrame):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(SceneFrame))

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        """Pickled with its arrays as bytes: numpy's own pickling costs the server more to load than the frame."""
        pair = _pair if self.bodies is None else (_packed(self.bodies[0]), _packed(self.bodies[1]))
        lines = _pair if self.steps is None else (_packed(self.steps[0]), _packed(self.steps[1]))
        return _unpacked, (self.hip_x, pair, _packed(self.scales), self.torso, _packed(self.trail), self.target, lines)


Packed = tuple[str, tuple[int, ...], bytes] | None
_pair: tuple[Packed, Packed] = (None, None)


def _packed(array: np.ndarray | None) -> Packed:
    return None if array is None else (array.dtype.str, array.shape, array.tobytes())


def _array(packed: Packed) -> np.ndarray | None:
    """The array `_packed` packed: a read-only view of its bytes."""
    return None if packed is None else np.frombuffer(packed[2], dtype=packed[0]).reshape(packed[1])


def _arrays(pair: tuple[Packed, Packed]) -> tuple[np.ndarray, np.ndarray] | None:
    first, second = _array(pair[0]), _array(pair[1])
    return None if first is None or second is None else (first, second)


def _unpacked(
    hip_x: float,
    bodies: tuple[Packed, Packed],
    scales: Packed,
    torso: tuple[float, float, float] | None,
    trail: Packed,
    target: tuple[float, float, float] | None,
    steps: tuple[Packed, Packed],
) -> SceneFrame:
    """A SceneFrame from the values of its `SceneFrame.__reduce__`."""
    return SceneFrame(hip_x, _arrays(bodies), _array(scales), torso, _array(trail), target, _arrays(steps))


def _same(a: object, b: object) -> bool:
    """Equal values, arrays compared element by element and by dtype."""
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def box_styles(names: Sequence[str]) -> list[tuple[float, float, tuple[int, int, int]]]:
    """(depth offset, box depth, colour) of each body: the legs in front of and behind the torso."""
    styles = []
    for name in names:
        leg = name.split("/")[0]
        styles.append((LEG_Y[leg], LEG_DEPTH, LEG_COLOR[leg]) if leg in LEG_Y else (0.0, TORSO_DEPTH, TORSO_COLOR))
    return styles


def box_scales(sizes: Mapping[str, tuple[float, float]]) -> np.ndarray:
    """(N, 3) scales of the unit boxes: each body's (x extent, depth, z extent), then the two rods."""
    styles = box_styles(list(sizes))
    rows = [(sizes[n][0], depth, sizes[n][1]) for n, (_, depth, _) in zip(sizes, styles)]
    return np.array([*rows, (ROD, ROD, 1.0), (ROD, ROD, CAPTURE_HEIGHT)], dtype=np.float32)


def pitch_quaternions(angles: np.ndarray) -> np.ndarray:
    """(N, 4) wxyz of counter-clockwise rotations by ``angles`` in the x-z plane, as seen from -y."""
    half = angles / 2
    wxyzs = np.zeros((len(angles), 4), dtype=np.float32)
    wxyzs[:, 0], wxyzs[:, 2] = np.cos(half), -np.sin(half)
    return wxyzs


def box_poses(poses: np.ndarray, depths: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) positions and (N, 4) wxyz that put boxes at sagittal ``poses`` (rows of x, z, angle), at ``depths``."""
    positions = np.empty((len(poses), 3), dtype=np.float32)
    positions[:, 0], positions[:, 1], positions[:, 2] = poses[:, 0], depths, poses[:, 1]
    return positions, pitch_quaternions(poses[:, 2])


def rounded(value: float, step: float) -> float:
    """``value`` to the nearest multiple of ``step``."""
    return round(value / step) * step


def segments(points: Sequence[Point], y: float = OVERLAY_Y) -> np.ndarray:
    """(N-1, 2, 3) line segments through consecutive sagittal points (a dot for one point, none for none)."""
    xyz = np.array([(x, y, z) for x, z in points], dtype=np.float32).reshape(-1, 3)
    if len(xyz) == 1:
        xyz = np.repeat(xyz, 2, axis=0)
    return np.stack([xyz[:-1], xyz[1:]], axis=1)


def ticks(xs: Sequence[float], height: float, terrain: Terrain) -> np.ndarray:
    """(N, 2, 3) upright marks from the ground at each x."""
    marks = np.empty((len(xs), 2, 3), dtype=np.float32)
    marks[:, :, 0] = np.asarray(xs, dtype=np.float32)[:, None]
    marks[:, :, 1] = OVERLAY_Y
    marks[:, 0, 2] = [terrain.height(x) for x in xs]
    marks[:, 1, 2] = marks[:, 0, 2] + height
    return marks


def dashes(a: Point, b: Point) -> np.ndarray:
    """(N, 2, 3) dashes along the sagittal line from a to b (a dotted line in the thesis's figure)."""
    length = max(math.dist(a, b), 1e-9)
    starts = np.arange(0.0, length, DASH + DASH_GAP)
    along = np.stack((starts, np.minimum(starts + DASH, length)), axis=1)  # (N, 2) distances from a
    marks = np.empty((len(starts), 2, 3), dtype=np.float32)
    marks[:, :, 0] = a[0] + along * (b[0] - a[0]) / length
    marks[:, :, 1] = OVERLAY_Y
    marks[:, :, 2] = a[1] + along * (b[1] - a[1]) / length
    return marks


def coloured(*parts: tuple[np.ndarray, tuple[int, int, int]]) -> tuple[np.ndarray, np.ndarray]:
    """Groups of segments, each in its colour, as one node's points and colours (one invisible dot for none)."""
    points = np.concatenate([part for part, _ in parts])
    colors = np.concatenate([np.full((len(part), 2, 3), rgb, dtype=np.uint8) for part, rgb in parts])
    if not len(points):
        return np.zeros((1, 2, 3), dtype=np.float32), np.zeros((1, 2, 3), dtype=np.uint8)
    return points, colors


def _rounded_points(points: Sequence[Point]) -> tuple[Point, ...]:
    return tuple((rounded(x, POSITION_STEP), rounded(z, POSITION_STEP)) for x, z in points)


class SceneComposer:
    """The scene of one run: what was sent of each node, the hip's trail and the recent landings."""

    def __init__(self, sizes: Mapping[str, tuple[float, float]], terrain: Terrain) -> None:
        """``sizes``: the robot's bodies, in the order of the batched mesh's instances (`biped.robot.body_sizes`)."""
        self._names = list(sizes)
        self._terrain = terrain
        self._depths = np.array([y for y, _, _ in box_styles(self._names)] + [OVERLAY_Y, OVERLAY_Y])
        self._scales = box_scales(sizes)
        self._sent: dict[str, object] = {}
        self._trail: list[Point] = []
        self._trail_next = 0.0
        self._landings: deque[tuple[float, float]] = deque(maxlen=LANDINGS_SHOWN)
        self._plan: object = None
        self._predicted: Sequence[Point] = ()

    def landed(self, step: StepRecord) -> None:
        """A step completed: mark its commanded and actual landing points."""
        self._landings.append((step.x_target, step.x_touchdown))

    def _changed(self, node: str, value: object) -> bool:
        """True (and remembered) if ``value`` differs from what was last sent of ``node``."""
        if self._sent.get(node) == value:
            return False
        self._sent[node] = value
        return True

    def compose(
        self,
        sim_time: float,
        poses: Mapping[str, Pose],
        overlay: Overlay,
        plan: object,
        predicted: Callable[[], Sequence[Point]],
    ) -> SceneFrame | None:
        """The nodes that changed at this instant (None: the robot is not drawable, a coordinate is not finite).

        ``predicted()`` is the LIPM's hip path over the step ``plan`` (a frozen plan: it is asked again only for
        another plan).
        """
        if plan is not self._plan or plan is None:
            self._plan, self._predicted = plan, predicted()
        hip = overlay.hip
        if not all(map(math.isfinite, hip)):
            return None
        bodies, scales = self._robot(poses, overlay)
        torso = trail = None
        if sim_time >= self._trail_next:  # A sample of the hip's trail, and of the torso for its frame.
            self._trail_next = sim_time + TRAIL_SAMPLE
            self._trail.append(hip)
            del self._trail[: -int(TRAIL_SECONDS / TRAIL_SAMPLE)]
            trail = segments(self._trail)
            x, z, _ = poses.get("torso", (0.0, 0.0, 0.0))
            place = (rounded(x, POSITION_STEP), 0.0, rounded(z, POSITION_STEP))
            torso = place if self._changed("torso", place) else None
        target = lines = None
        if self._changed("target raw", overlay.target_foot):  # Rounded only when it moved at all.
            foot = tuple(rounded(v, POSITION_STEP) for v in overlay.target_foot)
            target = (foot[0], 0.0, foot[1] + 0.005) if self._changed("target", foot) else None
        shown = tuple(self._landings)
        if self._changed("steps raw", (self._predicted, overlay.swing_path, shown, overlay.constraint_line)):
            steps = (
                _rounded_points(self._predicted),
                _rounded_points(overlay.swing_path),
                shown,
                _rounded_points(overlay.constraint_line),
            )
            lines = self._lines(*steps) if self._changed("steps", steps) else None
        return SceneFrame(hip[0], bodies, scales, torso, trail, target, lines)

    def _robot(self, poses: Mapping[str, Pose], overlay: Overlay) -> tuple[tuple[np.ndarray, np.ndarray] | None, ...]:
        """The boxes and rods (and the rods' scales when the LIPM leg's length changed), if their poses changed."""
        try:
            rows = [poses[name] for name in self._names]
        except KeyError:
            return None, None  # Poses of another robot.
        (px, pz), (hx, hz), capture = overlay.pivot, overlay.hip, overlay.capture_point
        rows.append(((px + hx) / 2, (pz + hz) / 2, math.atan2(px - hx, hz - pz)))  # The leg rod: pivot to hip.
        rows.append((capture, self._terrain.height(capture) + CAPTURE_HEIGHT / 2, 0.0))
        steps = np.rint(np.array(rows) / _POSE_STEP)
        if not self._changed("bodies", steps.tobytes()):
            return None, None
        scales = None
        leg = rounded(math.hypot(hx - px, hz - pz), ROD_LENGTH_STEP)
        if self._changed("leg", leg):
            scales = self._scales.copy()
            scales[-2, 2] = max(leg, ROD_LENGTH_STEP)
        return box_poses(steps * _POSE_STEP, self._depths), scales

    def _lines(
        self,
        path: tuple[Point, ...],
        swing: tuple[Point, ...],
        shown: tuple[tuple[float, float], ...],
        line: tuple[Point, ...],
    ) -> tuple[np.ndarray, np.ndarray]:
        """The overlays that change once a step: the LIPM's predicted hip path, the swing foot's planned path,
        the commanded and actual landings, and the dashed constraint line."""
        return coloured(
            (segments(path, BEHIND_TRAIL_Y), PREDICTED_RGB),
            (segments(swing), SWING_RGB),
            (ticks([commanded for commanded, _ in shown], COMMANDED_HEIGHT, self._terrain), COMMANDED_RGB),
            (ticks([landed for _, landed in shown], LANDED_HEIGHT, self._terrain), LANDED_RGB),
            (dashes(*line), LINE_RGB),
        )
