"""The stability atlas: grid parsing, a tiny parallel grid, its files, and bad input."""

import csv
import io

import pytest

from biped.atlas import atlas_figure
from biped.cli import main
from biped.parallel import parallel_map
from biped.params import ParamError, Params
from biped.sweep import RESULT_FIELDS, csv_fields, grid_points, parse_axis, read_rows, sweep
from biped.telemetry import rows_csv


def test_axes_parse_ranges_lists_and_single_values() -> None:
    assert parse_axis("v_d=0.3:0.9:3") == ("v_d", [0.3, 0.6, 0.9])
    assert parse_axis("strategy=thesis,regression") == ("strategy", ["thesis", "regression"])
    assert parse_axis("T_step=0.4") == ("T_step", [0.4])
    assert parse_axis("substeps=5:10:2") == ("substeps", [5, 10])


@pytest.mark.parametrize(
    ("text", "names"),
    [
        ("speed=0:1:2", "valid names"),
        ("v_d=0:9:2", "between"),
        ("strategy=fast", "regression"),
        ("v_d=0:1:none", "COUNT"),
        ("v_d", "NAME="),
        ("v_d=0:1", "START:STOP:COUNT"),
    ],
)
def test_bad_axes_name_the_valid_choices(text: str, names: str) -> None:
    with pytest.raises(ParamError, match=names):
        parse_axis(text)


def test_grid_varies_the_last_axis_fastest() -> None:
    points = grid_points([("v_d", [0.3, 0.6]), ("T_step", [0.3, 0.4])])
    assert points == [
        {"v_d": 0.3, "T_step": 0.3},
        {"v_d": 0.3, "T_step": 0.4},
        {"v_d": 0.6, "T_step": 0.3},
        {"v_d": 0.6, "T_step": 0.4},
    ]


def test_parallel_map_keeps_order_and_draws_progress() -> None:
    out = io.StringIO()
    assert parallel_map(abs, [-3, 2, -1], jobs=2, progress=out) == [3, 2, 1]
    assert "3/3 walks" in out.getvalue()


@pytest.mark.slow
def test_a_tiny_grid_is_the_same_on_one_or_two_workers() -> None:
    axes = [("v_d", [0.4, 0.8]), ("strategy", ["thesis", "regression"])]
    rows = sweep(Params(), axes, steps=4, jobs=2)
    assert rows == sweep(Params(), axes, steps=4, jobs=1)
    assert [(r["v_d"], r["strategy"]) for r in rows] == [(p["v_d"], p["strategy"]) for p in grid_points(axes)]
    assert all(r["steps"] == 4 and r["fell"] is False for r in rows)
    header = next(csv.reader(io.StringIO(rows_csv(rows))))
    assert header == ["v_d", "strategy", *RESULT_FIELDS]


@pytest.mark.slow
def test_cli_writes_the_heatmap_page_and_csv(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    html, table = tmp_path / "atlas.html", tmp_path / "atlas.csv"
    argv = ["sweep", "--param", "v_d=0.4:0.8:2", "--param", "T_step=0.35:0.4:2", "--steps", "3", "--jobs", "2"]
    assert main([*argv, "--html", str(html), "--csv", str(table)]) == 0
    page = html.read_text()
    assert "plotly" in page and "steps walked" in page and "velocity error" in page
    assert len(table.read_text().strip().splitlines()) == 5
    captured = capsys.readouterr()
    assert "4 walks" in captured.out and "4/4 walks" in captured.err


@pytest.mark.parametrize(
    "argv",
    [
        ["--param", "v_x=0:1:2"],
        ["--param", "v_d=0:1:2", "--param", "v_d=0.5"],
        ["--param", "v_d=0.5", "--jobs", "0"],
        ["--param", "v_d=0.5", "--robot", "wheels"],
    ],
)
def test_cli_rejects_bad_sweeps_with_one_line(argv: list[str], tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", *argv, "--html", str(tmp_path / "a.html")])
    assert exit_info.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "a.html").exists()


def test_cli_checks_the_output_folder_before_walking(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "--param", "v_d=0.5", "--html", str(tmp_path / "missing" / "a.html")])
    assert exit_info.value.code == 2
    assert "walks" not in capsys.readouterr().err


@pytest.mark.slow
def test_resume_walks_only_the_missing_and_failed_cells(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    grid = ["sweep", "--param", "v_d=0.4:0.8:3", "--param", "strategy=thesis,regression", "--steps", "3"]
    full, part = tmp_path / "full.csv", tmp_path / "part.csv"
    assert main([*grid, "--jobs", "2", "--html", str(tmp_path / "a.html"), "--csv", str(full)]) == 0
    lines = full.read_bytes().decode().splitlines(keepends=True)
    failed = lines[2].replace(",,,,\r\n", ",,,,RuntimeError: lost\r\n")
    assert failed != lines[2]
    part.write_bytes("".join([lines[0], lines[5], failed, lines[1]]).encode())  # out of order, one failed walk
    capsys.readouterr()
    assert main([*grid, "--jobs", "1", "--html", str(tmp_path / "b.html"), "--resume", str(part)]) == 0
    assert part.read_bytes() == full.read_bytes()
    out = capsys.readouterr()
    assert "6 walks" in out.out and "2 read from" in out.out and "4/4 walks" in out.err


def test_resume_walks_a_line_cut_short_again_and_rejects_extra_cells(
    tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = ["sweep", "--param", "v_d=0.4,0.5", "--steps", "2", "--jobs", "1", "--html", str(tmp_path / "a.html")]
    full = tmp_path / "full.csv"
    assert main([*grid, "--csv", str(full)]) == 0
    header, first, second = full.read_text().splitlines()
    cut = tmp_path / "cut.csv"
    cut.write_text(f"{header}\n{first}\n{second[:8]}\n")  # an append interrupted halfway through its line
    capsys.readouterr()
    assert main([*grid, "--resume", str(cut)]) == 0
    assert cut.read_text() == full.read_text() and "1/1 walks" in capsys.readouterr().err
    cut.write_text(f"{header}\n{first},extra\n")
    with pytest.raises(SystemExit) as exit_info:
        main([*grid, "--resume", str(cut)])
    assert exit_info.value.code == 2 and "more cells than its columns" in capsys.readouterr().err


def test_resume_rejects_another_sweeps_csv(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    other = tmp_path / "other.csv"
    other.write_text("h_c,steps\n1.0,3\n")
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "--param", "v_d=0.4", "--html", str(tmp_path / "a.html"), "--resume", str(other)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "this sweep writes v_d, steps" in err[0]


def test_read_rows_gives_back_the_rows_written() -> None:
    axes = [("v_d", [0.4]), ("strategy", ["thesis"])]
    rows = [
        {"v_d": 0.4, "strategy": "thesis", **dict.fromkeys(RESULT_FIELDS), "steps": 3, "fell": False},
        {"v_d": 0.1 + 0.2, "strategy": "raibert", **dict.fromkeys(RESULT_FIELDS), "error": "ValueError: x, y"},
    ]
    rows[0]["mean_velocity_mps"] = 1 / 3
    assert read_rows(rows_csv(rows, csv_fields(axes)), axes) == rows


def test_a_third_axis_gets_a_slider_over_its_values() -> None:
    axes = [("v_d", [0.4, 0.8]), ("T_step", [0.35, 0.4]), ("strategy", ["thesis", "regression", "raibert"])]
    rows = [{**point, **dict.fromkeys(RESULT_FIELDS), "steps": 3} for point in grid_points(axes)]
    figure = atlas_figure(rows, axes, 3)
    (slider,) = figure.layout.sliders
    assert [step.label for step in slider.steps] == ["strategy=thesis", "strategy=regression", "strategy=raibert"]
    # each slice: a heatmap and its impossible cells' crosses in each panel
    assert [trace.visible for trace in figure.data] == [True] * 4 + [False] * 8
    assert slider.steps[2].args[0]["visible"] == [False] * 8 + [True] * 4
