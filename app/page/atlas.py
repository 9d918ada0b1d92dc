"""The Atlas tab: a precomputed stability atlas, the student's setup marked on it; a click loads a cell's gait.

The atlas is a `biped sweep` CSV (the long table: one row per walk, every swept
value a column). The repository ships a small one for each engine, made by
scripts/make_atlas.sh, and a tab shows the one of the engine it runs on;
`python -m app --atlas FILE` shows another on every engine. The heatmap is a small image
with its alt text (no plotly.js for the browser); below it, one row of buttons per value of
the second axis loads that cell's values into the panel's sliders and restarts the robot.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import viser
from plotly.colors import sample_colorscale, unlabel_rgb

from app.data import data_path
from app.page.biped_texts import biped_text
from app.page.folders import FOLDER_OF, PARAMS, Value
from app.page.images import png, png_html
from app.page.language import N_, Notice
from app.page.texts import Texts
from biped.atlas import Cells, fmt, plane_axes, slice_label
from biped.params import PARAM_SPECS, ParamError, Params, resolve
from biped.sweep import RESULT_FIELDS, Row, grid_points, read_rows

SHIPPED = {"pymunk": data_path("atlas.csv"), "box2d": data_path("atlas_box2d.csv")}
"""The atlas shipped for each engine (Box2D's walked on its defaults: 50 Hz, its speed motor, its gains)."""
WALKED_ON = {
    "pymunk": N_("pymunk with the thesis's values"),
    "box2d": N_("Box2D's defaults (50 Hz, its speed motor, its gains)"),
}
"""What a shipped atlas's walks ran on, for its header."""
CELL_PX = 56  # side of one cell in the image
MISSING_RGB = (150, 150, 150)  # a cell without a result (a failed walk)
MARK_RGB = (255, 40, 40)  # the frame around the student's cell
IMPOSSIBLE_RGB = (60, 60, 60)  # a cell the robot cannot do (`biped.reach`): hatched on dark grey
HATCH_RGB = (200, 200, 200)
HATCH_EVERY = 8  # px between the hatching's diagonals
ALT = N_(
    "Stability atlas: a grid of cells, {x} from left to right and {y} from bottom to top, each coloured by the"
    " steps its gait walked. The text below it names your setup's nearest cell and what its walk did."
)
"""The atlas image's alt text (a screen reader reads it instead of the picture)."""


@dataclass(frozen=True)
class Atlas:
    """A sweep's rows, its axes in the CSV's order, and where it came from."""

    axes: tuple[tuple[str, tuple[Any, ...]], ...]
    rows: tuple[Row, ...]
    source: str
    engine: str | None = None  # the engine its walks ran on, where known (a shipped atlas)

    @property
    def steps(self) -> int:
        """The step budget of its walks: the most steps any walked."""
        return max((row["steps"] or 0 for row in self.rows), default=0)


def load_atlas(path: str | Path) -> Atlas:
    """The atlas in a `biped sweep` CSV; ParamError if it is not one, or sweeps a parameter the panel lacks."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ParamError(f"cannot read the atlas {path}: {getattr(error, 'strerror', None) or error}") from None
    header = text.partition("\n")[0].strip().split(",")
    names = header[: len(header) - len(RESULT_FIELDS)]
    if header[len(names) :] != list(RESULT_FIELDS) or not names:
        raise ParamError(f"{path} is not a `biped sweep` CSV: its columns end with {', '.join(RESULT_FIELDS)}")
    off_panel = [name for name in names if name not in PARAMS]
    if off_panel:
        raise ParamError(f"{path} sweeps {', '.join(off_panel)}; the app's panel has {', '.join(PARAMS)}")
    rows = read_rows(text, [(name, []) for name in names], str(path))
    if not rows:
        raise ParamError(f"{path} has no walks")
    axes = tuple((name, _ordered(row[name] for row in rows)) for name in names)
    if plane_axes(axes)[1] is None:
        raise ParamError(f"{path} varies fewer than two parameters: an atlas needs two")
    return Atlas(axes, tuple(rows), path.name)


def _ordered(values: Iterable[Any]) -> tuple[Any, ...]:
    """The distinct values: numbers ascending, choices in their first order."""
    distinct = tuple(dict.fromkeys(values))
    return tuple(sorted(distinct)) if all(isinstance(v, float | int) for v in distinct) else distinct


def read_shipped(engine: str = "pymunk") -> Atlas:
    """The atlas shipped for ``engine`` (pymunk's for an engine without one), read from its file."""
    engine = engine if engine in SHIPPED else "pymunk"
    return replace(load_atlas(SHIPPED[engine]), engine=engine)


class Atlases:
    """The atlases a server shows: one given by `--atlas FILE` on every engine, else each engine's shipped one,
    read once."""

    def __init__(self, fixed: Atlas | None = None) -> None:
        self.fixed = fixed
        self._shipped: dict[str, Atlas] = {}
        self._lock = threading.Lock()
        self._cells: dict[int, tuple[Atlas, Cells]] = {}  # by the atlas's id (the atlas kept, so the id stays its)
        self._pictures: dict[tuple[int, tuple[tuple[str, Any], ...], Any], bytes] = {}

    def shipped(self, engine: str = "pymunk") -> Atlas:
        """The atlas shipped for ``engine`` (pymunk's for an engine without one)."""
        if engine not in self._shipped:
            self._shipped[engine] = read_shipped(engine)
        return self._shipped[engine]

    def current(self, engine: str = "pymunk") -> Atlas:
        """The atlas a tab on ``engine`` shows."""
        return self.fixed or self.shipped(engine)

    def cells(self, atlas: Atlas) -> Cells:
        """``atlas``'s cells, judged possible or not on the engine its walks ran on (pymunk's where unknown),
        worked out once for every tab."""
        with self._lock:
            if id(atlas) not in self._cells:
                judged_on = resolve({"engine": atlas.engine or "pymunk"})
                self._cells[id(atlas)] = atlas, Cells(atlas.rows, atlas.axes, judged_on)
            return self._cells[id(atlas)][1]

    def picture(self, atlas: Atlas, fixed: dict[str, Any], mark: tuple[Any, Any] | None) -> bytes:
        """The PNG file of `atlas_image` on ``atlas``'s plane at the slice ``fixed``, ``mark`` framed: drawn once
        for every tab that shows it (a class opens on the same setup)."""
        key = (id(atlas), tuple(sorted(fixed.items())), mark)
        with self._lock:
            found = self._pictures.get(key)
        if found is None:
            x, y, _ = plane_axes(atlas.axes)
            assert y is not None  # load_atlas checked it
            found = png(atlas_image(self.cells(atlas), x, y, fixed, atlas.steps, mark))
            with self._lock:
                self._pictures[key] = found
        return found


def nearest(values: Sequence[Any], value: Any) -> Any:
    """The grid value closest to `value` (a choice only matches itself: None)."""
    if all(isinstance(v, float | int) for v in values) and isinstance(value, float | int):
        return min(values, key=lambda v: abs(v - value))
    return value if value in values else None


def atlas_image(
    cells: Cells, x: tuple[str, Sequence[Any]], y: tuple[str, Sequence[Any]], fixed: dict[str, Any], steps: int, mark
) -> np.ndarray:
    """An RGB image of steps walked (Viridis, 0 to `steps`), the last y value on top, `mark` (x, y) framed.

    A cell the robot cannot do (`Cells.impossible`) is hatched dark grey, whatever its walk did.
    """
    (x_name, x_values), (y_name, y_values) = x, y
    image = np.zeros((CELL_PX * len(y_values), CELL_PX * len(x_values), 3), dtype=np.uint8)
    rows, cols = np.indices((CELL_PX, CELL_PX))
    hatch = (rows + cols) % HATCH_EVERY < 2
    for j, y_value in enumerate(reversed(y_values)):
        for i, x_value in enumerate(x_values):
            point = {**fixed, x_name: x_value, y_name: y_value}
            walked = cells.get(point, "steps")
            rgb = MISSING_RGB if walked is None else _viridis(walked / max(steps, 1))
            block = image[j * CELL_PX : (j + 1) * CELL_PX, i * CELL_PX : (i + 1) * CELL_PX]
            block[...] = rgb
            if cells.impossible(point):
                block[...] = IMPOSSIBLE_RGB
                block[hatch] = HATCH_RGB
            block[:1, :], block[:, :1] = 255, 255  # thin white grid lines
            if mark == (x_value, y_value):
                block[1:5, 1:], block[-4:, 1:], block[1:, 1:5], block[1:, -4:] = (MARK_RGB,) * 4
    return image


def _viridis(fraction: float) -> tuple[int, ...]:
    return tuple(round(c) for c in unlabel_rgb(sample_colorscale("Viridis", [min(max(fraction, 0.0), 1.0)])[0]))


class AtlasCommands(Protocol):
    """What the tab asks of its session."""

    def call_soon(self, action: Callable[[], None]) -> None: ...
    def set_param(self, name: str, value: Value) -> None: ...
    def reset(self) -> None: ...
    def locked(self, *folders: str) -> bool: ...
    def say(self, notice: Notice) -> None: ...


class AtlasPanel:
    """Builds the tab into ``gui``; the loop calls :meth:`update` with the running parameters."""

    def __init__(
        self,
        gui: viser.GuiApi,
        inputs: Mapping[str, viser.GuiInputHandle],
        commands: AtlasCommands,
        atlases: Atlases,
    ) -> None:
        self._atlases = atlases
        self.atlas = atlases.current()
        self._inputs, self._commands = inputs, commands
        self._t = Texts.of(gui)
        self.x, y, rest = plane_axes(self.atlas.axes)
        assert y is not None  # load_atlas checked it
        self.y = y
        self.cells = atlases.cells(self.atlas)
        self.slices = {slice_label(point): point for point in grid_points(rest)} or {"": {}}
        self.header = gui.add_markdown(self._header())
        near = {name: nearest(values, inputs[name].value) for name, values in rest}  # the slice of the setup
        initial = slice_label(near) if slice_label(near) in self.slices else next(iter(self.slices))
        self.slice = gui.add_dropdown(
            N_("Showing"), tuple(self.slices), initial_value=initial, visible=len(self.slices) > 1
        )
        self.slice.on_update(lambda _: setattr(self, "_shown", None))  # the loop redraws
        self.image = gui.add_html(self._image({}, None))
        self.where = gui.add_markdown("")
        gui.add_markdown(N_("**Load a cell** into your robot (it restarts):"))
        self.rows: dict[Any, viser.GuiButtonGroupHandle] = {}
        x_labels = {fmt(v): v for v in self.x[1]}
        for y_value in reversed(self.y[1]):
            group = gui.add_button_group(f"{self._symbol(self.y[0])} = {fmt(y_value)}", tuple(x_labels))
            group.on_click(lambda event, y_value=y_value: self._clicked(x_labels.get(event.target.value), y_value))
            self.rows[y_value] = group
        self._shown: object = None
        self._seen: Params | None = None  # the parameters of the last update
        self._t.on_switch(self._say_again)

    def _say_again(self) -> None:
        """After a switch of language: the header now, the image and the line under it at the next update."""
        self.header.content = self._header()
        self._shown = None

    def _header(self) -> str:
        atlas, t = self.atlas, self._t
        on = (
            t("on {walked}").format(walked=t(WALKED_ON[atlas.engine]))
            if atlas.engine in WALKED_ON
            else t("with the thesis's values")
        )
        return t(
            "**Stability atlas** `{source}`: {walks} walks of up to {steps} steps from rest, each {on} except the"
            " ones swept. Colour: steps walked (dark: fell at once, yellow: all {steps}; grey: no result; hatched:"
            " impossible for this robot, its leg cannot reach or swing in time). Columns: **{x}** left to right;"
            " rows: **{y}**, largest on top. The red frame is your setup's nearest cell."
        ).format(
            source=atlas.source,
            walks=len(atlas.rows),
            steps=atlas.steps,
            on=on,
            x=self._symbol(self.x[0]),
            y=self._symbol(self.y[0]),
        )

    def _follow(self, engine: str) -> None:
        """Show the atlas shipped for the tab's engine, if it has the same grid (the buttons are built once)."""
        try:
            atlas = self._atlases.current(engine)
        except ParamError:  # A broken shipped file: keep the atlas shown rather than stop the tab.
            return
        if atlas is not self.atlas and atlas.axes == self.atlas.axes:
            self.atlas, self.cells = atlas, self._atlases.cells(atlas)
            self.header.content = self._header()
            self._shown = None

    @staticmethod
    def _symbol(name: str) -> str:
        spec = PARAM_SPECS[name]
        return f"{spec.symbol} [{spec.unit}]" if spec.unit not in ("", "-") else spec.symbol

    def _image(self, fixed: dict[str, Any], mark: tuple[Any, Any] | None) -> str:
        """The atlas's HTML image with its alt text."""
        alt = self._t(ALT).format(x=self._symbol(self.x[0]), y=self._symbol(self.y[0]))
        return png_html(self._atlases.picture(self.atlas, fixed, mark), alt)

    def _clicked(self, x_value: Any, y_value: Any) -> None:
        """From a click (viser's thread): load the cell in the loop thread."""
        if x_value is not None:  # a label no button has: only a hostile client sends one
            self._commands.call_soon(lambda: self._load(x_value, y_value))

    def _load(self, x_value: Any, y_value: Any) -> None:
        """In the loop thread: the cell's values to the session and its sliders, then restart; not into
        a folder the teacher or a link locked, nor a restart with the Run folder locked."""
        point: dict[str, Value] = {**self.slices.get(self.slice.value, {}), self.x[0]: x_value, self.y[0]: y_value}
        if self._commands.locked("Run", *(FOLDER_OF[name] for name in point if name in FOLDER_OF)):
            self._commands.say(lambda t: t("Ignored: this cell's values go into folders that are locked."))
            return
        for name, value in point.items():
            self._commands.set_param(name, value)
            self._inputs[name].value = value  # What the panel sets itself its callbacks ignore.
        self._commands.reset()

    def update(self, params: Params) -> None:
        """From the loop: redraw the mark if the running setup, its engine or the slice shown changed."""
        if params is self._seen and self._shown is not None:
            return  # The same parameters as the frame before, and nothing to redraw.
        self._seen, get = params, params.get
        self._follow(get("engine"))
        setup = {name: get(name) for name, _ in self.atlas.axes}
        key = (tuple(setup.items()), self.slice.value)
        if key == self._shown:
            return
        self._shown = key
        near = {name: nearest(values, setup[name]) for name, values in self.atlas.axes}
        fixed = self.slices.get(self.slice.value, {})
        on_slice = all(near[name] == value for name, value in fixed.items())
        mark = (near[self.x[0]], near[self.y[0]]) if on_slice else None
        self.image.content = self._image(fixed, mark)
        self.where.content = self._where(setup, near, on_slice)

    def _where(self, setup: dict[str, Any], near: dict[str, Any], on_slice: bool) -> str:
        t = self._t
        yours = ", ".join(f"{name} = {fmt(value)}" for name, value in setup.items())
        if any(value is None for value in near.values()):
            return t("Your setup ({yours}) is not in this atlas.").format(yours=yours)
        row = self.cells.row(near)
        assert row is not None
        cell = ", ".join(f"{name} = {fmt(value)}" for name, value in near.items())
        result = (t("fell after {steps} steps") if row["fell"] else t("walked all {steps} steps")).format(
            steps=row["steps"]
        )
        impossible = self.cells.impossible(near)
        if impossible is not None:
            result = t("impossible for this robot: {why}").format(why=biped_text(impossible, t))
        elif row["error"] is not None:
            result = t("failed: {error}").format(error=row["error"])
        elif row["mean_velocity_mps"] is not None:
            result = t("{result} at a mean speed of {speed:.2f} m/s").format(
                result=result, speed=row["mean_velocity_mps"]
            )
        elsewhere = (
            "" if on_slice else t(" (choose *{slice}* above to see it)").format(slice=slice_label(self._rest(near)))
        )
        return t("Your setup: {yours}. Nearest cell: {cell}: {result}{elsewhere}.").format(
            yours=yours, cell=cell, result=result, elsewhere=elsewhere
        )

    def _rest(self, point: dict[str, Any]) -> dict[str, Any]:
        return {name: point[name] for name in next(iter(self.slices.values()))}
