"""The ground of the 3D view: a long strip built in chunks around the robot, marked and labelled every metre."""

from __future__ import annotations

import math

import numpy as np
import viser

from app.viser_internals import place
from biped.terrain import Terrain

GROUND_CHUNK, GROUND_SLOTS = 10, 8
"""Metres of ground (with a mark and label every metre) added at a time, and how many chunks are kept
(more than cover GROUND_BEHIND to GROUND_AHEAD with one to spare at each end)."""
GROUND_AHEAD, GROUND_BEHIND, GROUND_WIDTH = 25.0, 15.0, 1.2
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
    """A long ground strip built in chunks around the robot, with a mark and label every metre.

    Flat ground is a strip of boxes; any other terrain a mesh of its profile. The chunks
    live in GROUND_SLOTS slots (chunk i in slot i mod GROUND_SLOTS): on flat ground a chunk
    the robot has left is moved ahead and relabelled rather than built again (building a
    chunk's dozen nodes costs a tab far more than moving one and renaming its labels).
    """

    def __init__(self, scene: viser.SceneApi, terrain: Terrain) -> None:
        self._scene = scene
        self._chunks: dict[int, tuple[int, viser.FrameHandle, list[viser.LabelHandle]]] = {}
        """slot -> (chunk index, its frame, its labels)"""
        self.terrain = terrain
        self._covered: tuple[int, int] | None = None
        """The chunks last made sure of (first, last): while they stay the same, nothing to check."""

    def set_terrain(self, terrain: Terrain) -> None:
        """Draw this ground from now on (rebuilt only if it differs)."""
        if terrain != self.terrain:
            for _, chunk, _ in self._chunks.values():
                chunk.remove()
            self._chunks.clear()
            self._covered = None
            self.terrain = terrain

    def cover(self, x: float) -> None:
        """Make sure the ground around ``x`` exists."""
        first = math.floor((x - GROUND_BEHIND) / GROUND_CHUNK)
        last = math.floor((x + GROUND_AHEAD) / GROUND_CHUNK)
        if (first, last) == self._covered:
            return
        self._covered = (first, last)
        for index in range(first, last + 1):
            slot = index % GROUND_SLOTS
            held = self._chunks.get(slot)
            if held is not None and held[0] == index:
                continue
            if held is not None and self.terrain.flat:
                self._move(slot, index)
            else:
                if held is not None:
                    held[1].remove()
                self._chunks[slot] = (index, *self._build(slot, index))

    def forget(self) -> None:
        """The nodes are gone (their parent was removed)."""
        self._chunks.clear()
        self._covered = None

    def _move(self, slot: int, index: int) -> None:
        """Reuse the flat chunk in ``slot`` for chunk ``index`` (same colour: GROUND_SLOTS is even)."""
        _, chunk, labels = self._chunks[slot]
        start = index * GROUND_CHUNK
        place(chunk, (float(start), 0.0, 0.0))
        for metre, label in enumerate(labels, start):
            label.text = f"{metre} m"
        self._chunks[slot] = (index, chunk, labels)

    def _build(self, slot: int, index: int) -> tuple[viser.FrameHandle, list[viser.LabelHandle]]:
        """Chunk ``index``'s nodes, under a frame at its start: a strip, metre marks and labels."""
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
        labels = [
            scene.add_label(
                f"{name}/label_{k}",
                f"{start + k} m",
                position=(k, -edge - 0.05, z),
                anchor="top-center",
                font_screen_scale=0.9,
            )
            for k, z in enumerate(heights)
        ]
        return chunk, labels
