"""The tracking benchmark, and the default strategy tracking mean speed where the thesis law does not."""

import json

import pytest

from biped.cli import main
from biped.params import Params
from biped.track import track


@pytest.fixture(scope="module")
def rows() -> list[dict]:
    return track(Params(), ("regression", "thesis"), (0.3, 1.0), steps=60, jobs=2)


def test_default_strategy_tracks_mean_speed_at_both_ends(rows: list[dict]) -> None:
    for row in rows[:2]:
        assert row["strategy"] == "regression" and row["fell"] is False and row["steps"] == 60
        assert abs(row["velocity_error_pct"]) < 5.0


def test_thesis_law_overshoots_as_the_thesis_robot_did(rows: list[dict]) -> None:
    slow = rows[2]  # v_d = 0.3: the law regulates touchdown speed, and the leaning torso lands the foot short.
    assert slow["strategy"] == "thesis" and slow["fell"] is False
    assert slow["velocity_error_pct"] > 30.0 and slow["touchdown_speed_mps"] > 1.3 * 0.3


def test_cli_prints_json_for_each_strategy_and_speed(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["track", "--json", "--steps", "22", "--speeds", "0.6", "--strategy", "deadbeat"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["from_step"] == 20
    (row,) = out["results"]
    assert {"strategy", "v_d", "steps", "fell", "velocity_error_pct"} <= set(row)
    assert row["strategy"] == "deadbeat" and row["steps"] == 22


def test_cli_rejects_an_unknown_strategy_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["track", "--strategy", "fastest"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "regression" in err
