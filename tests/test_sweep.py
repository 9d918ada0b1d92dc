"""The stability atlas: grid parsing, a tiny parallel grid, its files, and bad input."""

import csv
import io

import pytest

from biped.cli import main
from biped.params import ParamError, Params
from biped.parallel import parallel_map
from biped.sweep import RESULT_FIELDS, grid_points, parse_axis, rows_csv, sweep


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


def test_a_tiny_grid_is_the_same_on_one_or_two_workers() -> None:
    axes = [("v_d", [0.4, 0.8]), ("strategy", ["thesis", "regression"])]
    rows = sweep(Params(), axes, steps=4, jobs=2)
    assert rows == sweep(Params(), axes, steps=4, jobs=1)
    assert [(r["v_d"], r["strategy"]) for r in rows] == [(p["v_d"], p["strategy"]) for p in grid_points(axes)]
    assert all(r["steps"] == 4 and r["fell"] is False for r in rows)
    header = next(csv.reader(io.StringIO(rows_csv(rows))))
    assert header == ["v_d", "strategy", *RESULT_FIELDS]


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
