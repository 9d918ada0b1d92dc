"""rgb_array frames of a simulation: a side view drawn with Pillow's ImageDraw (docs/design.md, why Pillow).

The camera follows the hip; the ground is filled below its profile (`Terrain`'s vertices) with a
mark every metre, the robot's boxes are drawn at their poses, far leg first, in the app's colours.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from ..engines.core import SimulationCore
from ..robot import LEGS

WIDTH, HEIGHT = 600, 400  # px
SCALE = 160.0  # px per metre
HIP_AT = (0.35, 0.25)  # where the hip sits: shares of the frame's width (from the left) and height (from the top)
SKY, GROUND, MARK = (235, 242, 250), (202, 212, 194), (110, 120, 100)
TORSO = (110, 110, 124)
LEG_COLORS = {LEGS[0]: (235, 125, 40), LEGS[1]: (60, 110, 190)}  # near (left) leg orange, far (right) blue


def draw_frame(sim: SimulationCore, width: int = WIDTH, height: int = HEIGHT) -> np.ndarray:
    """An (height, width, 3) uint8 image of the robot on its ground, the hip at `HIP_AT`."""
    image = Image.new("RGB", (width, height), SKY)
    draw = ImageDraw.Draw(image)
    poses, sizes = sim.poses(), sim.body_sizes()
    hip_x, _, _ = poses["torso"]
    x0 = hip_x - HIP_AT[0] * width / SCALE
    z_top = sim.terrain.height(hip_x) + sim.params.gait.h_c + HIP_AT[1] * height / SCALE

    def px(x: float, z: float) -> tuple[float, float]:
        return (x - x0) * SCALE, (z_top - z) * SCALE

    x1, terrain = x0 + width / SCALE, sim.terrain
    inside = [(x, z) for x, z in zip(terrain.xs, terrain.zs) if x0 < x < x1]  # its vertices: risers stay upright
    profile = [px(x0, terrain.height(x0)), *(px(x, z) for x, z in inside), px(x1, terrain.height(x1))]
    draw.polygon([*profile, (width, height), (0, height)], fill=GROUND)
    for metre in range(math.ceil(x0), math.floor(x1) + 1):
        u, v = px(metre, sim.terrain.height(metre))
        draw.line([(u, v), (u, v + 8)], fill=MARK, width=2)
    order = [name for name in poses if name.startswith(LEGS[1])] + ["torso"]
    order += [name for name in poses if name.startswith(LEGS[0])]
    for name in order:
        x, z, angle = poses[name]
        w, h = (size / 2.0 for size in sizes[name])
        c, s = math.cos(angle), math.sin(angle)
        corners = [px(x + c * a - s * b, z + s * a + c * b) for a, b in ((-w, -h), (w, -h), (w, h), (-w, h))]
        colour = TORSO if name == "torso" else LEG_COLORS[name.split("/")[0]]
        draw.polygon(corners, fill=colour, outline=(40, 40, 40))
    return np.asarray(image)
