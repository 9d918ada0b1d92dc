"""The headless CLI: JSON output, files, and one-line errors with exit status 2."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from biped.cli import build_parser, joined_lists, main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "biped", *args], capture_output=True, text=True, timeout=120)


def test_walk_json_has_the_promised_fields(tmp_path: Path) -> None:
    csv, steps, report = tmp_path / "t.csv", tmp_path / "s.csv", tmp_path / "r.html"
    out = run("walk", "--steps", "12", "--json", "--csv", str(csv), "--steps-csv", str(steps), "--report", str(report))
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    for key in (
        "steps",
        "fell",
        "fall_time_s",
        "sim_time_s",
        "distance_m",
        "mean_velocity_mps",
        "v_d",
        "velocity_error_pct",
        "wall_time_s",
        "real_time_factor",
        "robot",
        "params",
    ):
        assert key in summary
    assert summary["steps"] == 12 and summary["params"]["h_c"] == 1.11
    assert csv.read_text().startswith("t,x_com") and len(csv.read_text().splitlines()) > 100
    assert len(steps.read_text().splitlines()) == 13
    assert "Forward CoM velocity" in report.read_text()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["walk", "--param", "bogus=1"], "valid names"),
        (["walk", "--param", "h_c=abc"], "not a number"),
        (["walk", "--param", "h_c=5"], "between"),
        (["walk", "--param", "h_c"], "NAME=VALUE"),
        (["walk", "--robot", "wheels"], "point-feet"),
        (["walk", "--steps", "-3"], "whole number"),
        (["walk", "--push", "1.0"], "TIME:IMPULSE"),
        (["fly"], "walk"),
        (["bench", "--seconds", "0"], "number > 0"),
    ],
)
def test_bad_input_exits_2_with_one_line(args: list[str], needle: str) -> None:
    out = run(*args)
    assert out.returncode == 2
    assert needle in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert "Traceback" not in out.stderr


def test_bench_json() -> None:
    out = run("bench", "--seconds", "1", "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["sim_time_s"] == pytest.approx(1.0)
    assert result["physics_steps"] == 1000
    assert result["real_time_factor"] > 0 and result["full_over_physics_ratio"] > 0
    assert result["compiled_servo"] is True  # numba is a dependency: the kernel runs


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["walk", "--seed", "-1"], "0 or more"),
        (["walk", "--foo"], "the options of biped walk are --help, --robot"),
        (["bench", "--seconds", "0.001"], "at least one control tick"),
        (["bench", "--seconds", "1e300"], "at most 3600"),
        (["walk", "--push", "nan:1"], "both finite"),
        (["walk", "--push=-1:1"], "a time >= 0"),
        (["walk", "--csv", ""], "empty"),
        (["track", "--speeds", "5"], "v_d must be between -1.5 and 1.5"),
        (["track", "--scheduler", "foo"], "tcp://HOST:8786"),
        (["walk", "--csv", "{tmp}/missing/x.csv"], "no folder"),
        (["walk", "--report", "{tmp}"], "it is a folder"),
        (["walk", "--csv", "{tmp}/a", "--report", "{tmp}/a"], "its own file"),
        (["sweep", "--param", "v_d=0.5", "--html", "{tmp}/a", "--csv", "{tmp}/a"], "its own file"),
        (["sweep", "--param", "v_d=0.5", "--html", "{tmp}/a", "--csv", "{tmp}/b", "--resume", "{tmp}/c"], "--resume"),
        (["sweep", "--param", "kp_hip=1:inf:2", "--html", "{tmp}/a"], "finite"),
        (["sweep", "--param", "strategy=thesis:deadbeat:2", "--html", "{tmp}/a"], "strategy=A,B,... of regression"),
        (["sweep", "--param", "kp_hip=1:1:3", "--html", "{tmp}/a"], "once"),
        (["sweep", "--param", "kp_hip=1:2:100000000", "--html", "{tmp}/a"], "COUNT"),
        (["sweep", "--param", "kp_hip=1:2:1000", "--param", "kd_hip=1:2:1000", "--html", "{tmp}/a"], "at most"),
    ],
)
def test_hostile_input_exits_2_with_one_line_before_any_walk(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([a.replace("{tmp}", str(tmp_path)) for a in args])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and len(err.strip().splitlines()) == 1 and needle in err
    assert list(tmp_path.iterdir()) == []  # nothing written, nothing walked


def test_a_resumed_sweep_that_is_not_text_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    table = tmp_path / "t.csv"
    table.write_bytes(bytes(range(128, 256)))
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "--param", "v_d=0.5", "--html", str(tmp_path / "a.html"), "--resume", str(table)])
    assert exit_info.value.code == 2 and "not a UTF-8 text file" in capsys.readouterr().err


def test_a_list_value_may_start_with_a_minus_sign() -> None:
    assert joined_lists(["pushes", "--dv", "-0.5,0.5", "--push", "-1:2"]) == ["pushes", "--dv=-0.5,0.5", "--push=-1:2"]
    assert build_parser().parse_args(joined_lists(["track", "--speeds", "-0.3,0.3"])).speeds == (-0.3, 0.3)
    assert joined_lists(["walk", "--param", "-x"]) == ["walk", "--param", "-x"]


def test_an_output_that_cannot_be_written_is_one_line() -> None:
    with open("/dev/full", "w") as full:
        out = subprocess.run(
            [sys.executable, "-m", "biped", "walk", "--steps", "1"], stdout=full, stderr=subprocess.PIPE, text=True
        )
    assert out.returncode == 2
    assert out.stderr.strip() == "biped: error: cannot write the output: No space left on device"
