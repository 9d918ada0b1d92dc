"""The Atlas tab's data: the shipped atlas, --atlas FILE, the cell nearest a setup, the image and its mark."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import app.__main__ as cli
from app.page import atlas
from biped.atlas import Cells
from biped.params import ParamError
from biped.sweep import RESULT_FIELDS


def test_the_shipped_atlas_is_a_three_parameter_sweep_of_200_steps() -> None:
    shipped = atlas.read_shipped()
    assert [name for name, _ in shipped.axes] == ["v_d", "T_step", "h_c"]
    assert len(shipped.rows) == 6 * 6 * 3 and shipped.steps == 200
    assert all(row["error"] is None for row in shipped.rows)
    assert 1.11 in dict(shipped.axes)["h_c"]  # the thesis's h_c has its own slice
    falls = {row["fell"] for row in shipped.rows}
    assert falls == {True, False}  # it maps an edge, not only walking gaits


def test_box2ds_shipped_atlas_has_the_same_grid_on_its_own_engine() -> None:
    pymunk, box2d = atlas.read_shipped(), atlas.read_shipped("box2d")
    assert box2d.axes == pymunk.axes and box2d.steps == pymunk.steps
    assert (pymunk.engine, box2d.engine, atlas.read_shipped("no such engine").engine) == ("pymunk", "box2d", "pymunk")
    assert all(row["error"] is None for row in box2d.rows)
    assert [row["steps"] for row in box2d.rows] != [row["steps"] for row in pymunk.rows]  # its own walks


def write(path: Path, header: str, *lines: str) -> Path:
    path.write_text("\n".join([header, *lines]) + "\n")
    return path


@pytest.mark.parametrize(
    ("header", "lines", "message"),
    [
        ("v_d,T_step,steps", ["0.5,0.4,3"], "not a `biped sweep` CSV"),
        (f"substeps,v_d,{','.join(RESULT_FIELDS)}", ["5,0.5,3,False,,,,,"], "the app's panel has"),
        (f"v_d,T_step,{','.join(RESULT_FIELDS)}", ["0.5,0.4,3,False,,,,,"], "fewer than two"),
        (f"v_d,T_step,{','.join(RESULT_FIELDS)}", [], "no walks"),
        (f"v_d,T_step,{','.join(RESULT_FIELDS)}", ["fast,0.4,3,False,,,,,"], "line 2"),
    ],
)
def test_a_file_that_is_no_atlas_is_refused(tmp_path: Path, header: str, lines: list[str], message: str) -> None:
    with pytest.raises(ParamError, match=message):
        atlas.load_atlas(write(tmp_path / "a.csv", header, *lines))


def test_atlas_option_exits_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        cli.parse_args(["--atlas", str(tmp_path / "missing.csv")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot read the atlas" in err[0]
    fields = ",".join(RESULT_FIELDS)
    lines = [f"{law},{v},3,False,,,,," for law in ("thesis", "raibert") for v in (0.5, 0.7)]
    good = write(tmp_path / "b.csv", f"strategy,v_d,{fields}", *lines)
    assert [name for name, _ in cli.parse_args(["--atlas", str(good)]).atlas.axes] == ["strategy", "v_d"]


def test_nearest_snaps_numbers_and_matches_choices_exactly() -> None:
    assert atlas.nearest((0.3, 0.44, 0.58), 0.5) == 0.44
    assert atlas.nearest(("thesis", "raibert"), "raibert") == "raibert"
    assert atlas.nearest(("thesis", "raibert"), "deadbeat") is None


def test_the_image_colours_steps_walked_and_frames_the_mark() -> None:
    axes = [("v_d", [0.4, 0.8]), ("T_step", [0.35, 0.4])]
    rows = [
        {"v_d": v, "T_step": t, **dict.fromkeys(RESULT_FIELDS), "steps": steps}
        for (v, t), steps in zip([(0.4, 0.35), (0.4, 0.4), (0.8, 0.35), (0.8, 0.4)], [0, 10, 10, None])
    ]
    image = atlas.atlas_image(Cells(rows, axes), axes[0], axes[1], {}, 10, (0.4, 0.35))
    px = atlas.CELL_PX
    assert image.shape == (2 * px, 2 * px, 3)
    centre = px // 2
    top_left, bottom_left = image[centre, centre], image[px + centre, centre]  # T_step 0.4 on top
    assert tuple(top_left) == atlas._viridis(1.0) and tuple(bottom_left) == atlas._viridis(0.0)
    assert tuple(image[centre, px + centre]) == atlas.MISSING_RGB
    assert tuple(image[px + 2, 2]) == atlas.MARK_RGB  # the frame of (v_d 0.4, T_step 0.35), bottom left
    assert not np.any(np.all(image[:px, :] == atlas.MARK_RGB, axis=2))


def test_a_cell_the_robot_cannot_do_is_hatched_whatever_its_walk_did() -> None:
    axes = [("v_d", [0.6]), ("h_c", [1.11, 1.3])]  # h_c 1.3: above the leg's reach with a bent knee
    rows = [{"v_d": 0.6, "h_c": h, **dict.fromkeys(RESULT_FIELDS), "steps": 10} for h in (1.11, 1.3)]
    cells = Cells(rows, axes)
    reason = cells.impossible({"h_c": 1.3})
    assert reason is not None and "bent knee" in reason
    assert cells.impossible({"h_c": 1.11}) is None
    image = atlas.atlas_image(cells, axes[0], axes[1], {}, 10, None)
    px = atlas.CELL_PX
    top, bottom = image[:px, :px], image[px:, :px]  # h_c 1.3 on top
    colours = {tuple(int(v) for v in c) for c in top[1:, 1:].reshape(-1, 3)}
    assert colours == {atlas.IMPOSSIBLE_RGB, atlas.HATCH_RGB}
    assert tuple(bottom[px // 2, px // 2]) == atlas._viridis(1.0)


def test_every_tab_shows_the_picture_drawn_once_for_its_setup(monkeypatch: pytest.MonkeyPatch) -> None:
    drawn: list[object] = []
    draw = atlas.atlas_image
    monkeypatch.setattr(atlas, "atlas_image", lambda *args: drawn.append(args[-1]) or draw(*args))
    atlases = atlas.Atlases()
    shipped = atlases.current()
    fixed = dict(next(iter(atlas.grid_points(atlas.plane_axes(shipped.axes)[2]))))
    first = atlases.picture(shipped, fixed, None)
    assert atlases.picture(shipped, dict(reversed(fixed.items())), None) is first  # a second tab: no drawing
    assert atlases.cells(shipped) is atlases.cells(shipped)
    (x, xs), (y, ys), _ = atlas.plane_axes(shipped.axes)
    marked = atlases.picture(shipped, fixed, (xs[0], ys[0]))
    assert marked != first and drawn == [None, (xs[0], ys[0])]
    assert first == atlas.png(draw(atlases.cells(shipped), (x, xs), (y, ys), fixed, shipped.steps, None))
