"""The headless CLI: JSON output, files, and one-line errors with exit status 2."""

import json
import subprocess
import sys
from pathlib import Path

import pytest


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
