"""The ground of the 3D view: a long strip built in chunks around the robot, marked every metre, labelled near it."""

from __future__ import annotations

import math

import numpy as np
import viser

from app.viser_internals import place
from biped.terrain import Terrain

GROUND_CHUNK, GROUND_SLOTS = 10, 8
"""Metres of ground (with a mark every metre) added at a time, and how many chunks are kept
(more than cover GROUND_BEHIND to GROUND_AHEAD with one to spare at each end)."""
GROUND_AHEAD, GROUND_BEHIND, GROUND_WIDTH = 25.0, 15.0, 1.2
LABELS = 21
"""Metres labelled around the robot (10 behind it to 10 ahead): farther off, the marks go on unlabelled."""
GROUND_COLORS = ((214, 222, 206), (202, 212, 194))
"""Alternate chunks' colours."""
GROUND_DEPTH = 0.1
"""How far a terrain chunk's front face reaches below its lowest point (m)."""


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


class Ground:
    """A long ground strip built in chunks around the robot, with a mark every metre and a label on the metres near it.

    Flat ground is a strip of boxes; any other terrain a mesh of its profile. The chunks
    live in GROUND_SLOTS slots (chunk i in slot i mod GROUND_SLOTS): on flat ground a chunk
    the robot has left is moved ahead rather than built again (building a chunk's nodes costs
    a tab far more than moving one). The labels are a pool of LABELS nodes, metre m in
    label m mod LABELS: the one the robot leaves behind is moved ahead and renamed.
    """

    def __init__(self, scene: viser.SceneApi, terrain: Terrain) -> None:
        self._scene = scene
        self._chunks: dict[int, tuple[int, viser.FrameHandle]] = {}
        """slot -> (chunk index, its frame)"""
        self._labels: dict[int, tuple[int | None, viser.LabelHandle]] = {}
        """slot -> (the metre it labels, None: to be placed again; the label)"""
        self.terrain = terrain
        self._covered: tuple[int, int, int] | None = None
        """The chunks and the labels' first metre last made sure of: while they stay the same, nothing to check."""

    def set_terrain(self, terrain: Terrain) -> None:
        """Draw this ground from now on (rebuilt only if it differs)."""
        if terrain != self.terrain:
            for _, chunk in self._chunks.values():
                chunk.remove()
            self._chunks.clear()
            self._labels = {slot: (None, label) for slot, (_, label) in self._labels.items()}  # At new heights.
            self._covered = None
            self.terrain = terrain

    def cover(self, x: float) -> None:
        """Make sure the ground around ``x`` exists, and the labels of the metres near it."""
        first = math.floor((x - GROUND_BEHIND) / GROUND_CHUNK)
        last = math.floor((x + GROUND_AHEAD) / GROUND_CHUNK)
        metre = math.floor(x) - LABELS // 2
        if (first, last, metre) == self._covered:
            return
        self._covered = (first, last, metre)
        for index in range(first, last + 1):
            slot = index % GROUND_SLOTS
            held = self._chunks.get(slot)
            if held is not None and held[0] == index:
                continue
            if held is not None and self.terrain.flat:
                place(held[1], (float(index * GROUND_CHUNK), 0.0, 0.0))
                self._chunks[slot] = (index, held[1])
            else:
                if held is not None:
                    held[1].remove()
                self._chunks[slot] = (index, self._build(slot, index))
        for at in range(metre, metre + LABELS):
            self._label(at)

    def forget(self) -> None:
        """The nodes are gone (their parent was removed)."""
        self._chunks.clear()
        self._labels.clear()
        self._covered = None

    def _label(self, metre: int) -> None:
        """Label ``metre``: the pool's label for it, moved there and renamed if it labels another."""
        slot = metre % LABELS
        held = self._labels.get(slot)
        if held is not None and held[0] == metre:
            return
        position = (float(metre), -GROUND_WIDTH / 2 - 0.05, float(self.terrain.height(metre)))
        if held is None:
            label = self._scene.add_label(
                f"/world/ground/label_{slot}",
                f"{metre} m",
                position=position,
                anchor="top-center",
                font_screen_scale=0.9,
            )
        else:
            label = held[1]
            place(label, position)
            label.text = f"{metre} m"
        self._labels[slot] = (metre, label)

    def _build(self, slot: int, index: int) -> viser.FrameHandle:
        """Chunk ``index``'s nodes, under a frame at its start: a strip and metre marks."""
        start, scene, terrain = index * GROUND_CHUNK, self._scene, self.terrain
        name = f"/world/ground/{slot}"
        chunk = scene.add_frame(name, show_axes=False, position=(float(start), 0.0, 0.0))
        color = GROUND_COLORS[index % 2]
        if terrain.flat:
            scene.add_box(
                f"{name}/strip",
                color=color,
                dimensions=(GROUND_CHUNK, GROUND_WIDTH, 0.1),
                position=(GROUND_CHUNK / 2, 0.0, -0.05),
                cast_shadow=False,
            )
        else:
            vertices, faces = ground_mesh(terrain, start, start + GROUND_CHUNK)
            vertices[:, 0] -= start
            scene.add_mesh_simple(
                f"{name}/strip", vertices, faces, color=color, side="double", flat_shading=True, cast_shadow=False
            )
        edge = GROUND_WIDTH / 2
        heights = [terrain.height(start + k) for k in range(GROUND_CHUNK)]
        marks = np.array([[(k, -edge, z + 0.002), (k, edge, z + 0.002)] for k, z in enumerate(heights)], np.float32)
        scene.add_line_segments(f"{name}/marks", marks, (70, 70, 70), thickness=0.015)
        return chunk
