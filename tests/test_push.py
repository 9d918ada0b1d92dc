"""Pushes: queued on the torso for the next tick, from the CLI, and survived by the default strategy."""

import json

import pytest

from biped.cli import main
from biped.params import Params
from biped.robot import total_mass
from biped.simulation import Simulation
from biped.track import PushTrial, push_summary, push_trial
from biped.walk import Push, walk


def test_queued_pushes_add_up_and_act_at_the_next_tick() -> None:
    runs = []
    for impulses in ((0.1, 0.1), (0.2,)):
        sim = Simulation()
        for _ in range(50):
            sim.step()
        for impulse in impulses:
            sim.push(impulse)
        runs.append([sim.step() for _ in range(3)])
    assert runs[0] == runs[1]


def test_a_backward_push_slows_the_walk() -> None:
    free = walk(Params(), seconds=6.0).telemetry.ticks[-1].x_com
    pushed = walk(Params(), seconds=6.0, pushes=(Push(time=3.0, impulse=-0.3),)).telemetry.ticks[-1].x_com
    assert pushed < free - 0.05


def test_cli_takes_repeated_pushes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["walk", "--seconds", "3", "--push", "1.0:0.2", "--push", "2:-0.2", "--json"]) == 0
    with_pushes = json.loads(capsys.readouterr().out)
    main(["walk", "--seconds", "3", "--json"])
    without = json.loads(capsys.readouterr().out)
    assert with_pushes["distance_m"] != without["distance_m"]
    assert with_pushes["fell"] is False


@pytest.mark.parametrize("text", ["1.0", "a:b", "1:", ":0.3"])
def test_cli_rejects_a_bad_push_with_one_line(text: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["walk", "--push", text])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "TIME:IMPULSE" in err


@pytest.mark.parametrize(("dv", "phase"), [(0.5, 0.0), (0.5, 0.6), (-0.5, 0.3), (-0.5, 0.9)])
def test_default_strategy_survives_half_a_metre_per_second(dv: float, phase: float) -> None:
    result = push_trial(PushTrial(Params(), dv, phase))
    assert result["impulse_Ns"] == pytest.approx(dv * total_mass(Params()))
    assert result["fell"] is False
    assert result["recovery_steps"] is not None and result["recovery_steps"] <= 8


def test_push_summary_counts_falls_and_recovery() -> None:
    rows = [
        {"dv_mps": 0.5, "impulse_Ns": 0.34, "phase": 0.0, "fell": False, "recovery_steps": 4},
        {"dv_mps": 0.5, "impulse_Ns": 0.34, "phase": 0.5, "fell": False, "recovery_steps": 6},
        {"dv_mps": -0.9, "impulse_Ns": -0.61, "phase": 0.0, "fell": True, "recovery_steps": None},
    ]
    forward, backward = push_summary(rows)
    assert forward == {
        "dv_mps": 0.5,
        "impulse_Ns": 0.34,
        "phases": 2,
        "falls": 0,
        "worst_recovery_steps": 6,
        "mean_recovery_steps": 5.0,
    }
    assert backward["falls"] == 1 and backward["worst_recovery_steps"] is None
