"""Pushes: queued on the torso for the next tick, from the CLI, survived and taken out by the default strategy."""

import json

import pytest

from biped import pushes
from biped.cli import main
from biped.engines.pymunk import Simulation
from biped.params import Params
from biped.pushes import PushTrial, largest_push, push_summary, push_trial, recovery
from biped.robot import total_mass
from biped.walk import TimedPush, walk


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
    pushed = walk(Params(), seconds=6.0, pushes=(TimedPush(time=3.0, impulse=-0.3),)).telemetry.ticks[-1].x_com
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


@pytest.mark.parametrize(("dv", "phase"), [(0.5, 0.0), (0.5, 0.4), (0.5, 0.85), (-0.5, 0.3), (-0.5, 0.75), (-0.5, 0.9)])
def test_default_strategy_takes_half_a_metre_per_second_out_within_five_steps(dv: float, phase: float) -> None:
    result = push_trial(PushTrial(Params(), dv, phase))
    assert result["impulse_Ns"] == pytest.approx(dv * total_mass(Params()))
    assert result["fell"] is False
    assert 1 <= result["first_in_band_steps"] <= result["recovery_steps"] <= 5
    assert len(result["step_means_mps"]) == pushes.PUSH_WATCH_STEPS + 1


def test_recovery_counts_the_first_step_back_and_the_step_it_stays_from() -> None:
    v_d = 0.6
    assert recovery([0.9, 1.0, 0.61, 0.7, 0.6, 0.59, 0.6, 0.6], v_d) == (2, 4)
    assert recovery([0.6, 0.61, 0.59, 0.6, 0.6], v_d) == (0, 0)  # never out of the band
    assert recovery([0.9, 0.6, 0.6, 0.6], v_d) == (1, None)  # too few steps left to call it settled
    assert recovery([0.9, 0.8, 0.7, 0.66], v_d) == (None, None)


def test_push_summary_counts_falls_and_recovery() -> None:
    rows = [
        {"dv_mps": 0.5, "impulse_Ns": 0.34, "phase": 0.0, "fell": False, "first_in_band_steps": 2, "recovery_steps": 4},
        {"dv_mps": 0.5, "impulse_Ns": 0.34, "phase": 0.5, "fell": False, "first_in_band_steps": 3, "recovery_steps": 6},
        {
            "dv_mps": -0.9,
            "impulse_Ns": -0.61,
            "phase": 0.0,
            "fell": True,
            "first_in_band_steps": None,
            "recovery_steps": None,
        },
    ]
    forward, backward = push_summary(rows)
    assert forward == {
        "dv_mps": 0.5,
        "impulse_Ns": 0.34,
        "phases": 2,
        "falls": 0,
        "worst_first_in_band_steps": 3,
        "mean_first_in_band_steps": 2.5,
        "worst_recovery_steps": 6,
        "mean_recovery_steps": 5.0,
    }
    assert backward["falls"] == 1 and backward["worst_recovery_steps"] is None


def _fake_trial(limit: float):
    """A push trial without physics: the robot falls beyond `limit` m/s, else settles in 3 steps."""

    def trial(t: PushTrial) -> dict:
        fell = abs(t.dv) > limit
        steps = None if fell else 3
        row = {"dv_mps": t.dv, "impulse_Ns": t.dv, "phase": t.phase, "fell": fell}
        return row | {"first_in_band_steps": steps, "recovery_steps": steps}

    return trial


def test_largest_push_brackets_the_first_fall(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pushes, "push_trial", _fake_trial(0.83))
    forward = largest_push(Params(), 1, phases=3, jobs=1, step=0.25, resolution=0.025)
    assert 0.83 - 0.025 <= forward["dv_mps"] <= 0.83 < forward["felled_at_dv_mps"] <= forward["dv_mps"] + 0.025
    assert forward["impulse_Ns"] == pytest.approx(forward["dv_mps"] * total_mass(Params()))
    backward = largest_push(Params(), -1, phases=3, jobs=1)
    assert backward["direction"] == "backward" and -0.83 <= backward["dv_mps"] < 0.0
    monkeypatch.setattr(pushes, "push_trial", _fake_trial(10.0))
    assert largest_push(Params(), 1, jobs=1, limit=1.0)["felled_at_dv_mps"] is None


def test_cli_pushes_reports_the_largest_push(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(pushes, "push_trial", _fake_trial(0.6))
    assert main(["pushes", "--dv", "0.5,-0.5", "--phases", "2", "--jobs", "1", "--largest", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [row["falls"] for row in out["summary"]] == [0, 0]
    assert [row["direction"] for row in out["largest"]] == ["forward", "backward"]
    assert 0.575 <= out["largest"][0]["dv_mps"] <= 0.6


@pytest.mark.parametrize("phase", [0.0, 0.3, 0.9])
def test_a_forward_push_of_0_9_mps_is_caught_early_mid_and_late_in_a_step(phase: float) -> None:
    """Early: the step is planned again (`Controller._push_caught`); late: the next one is cut short."""
    row = push_trial(PushTrial(Params(), 0.9, phase))
    assert row["fell"] is False


def test_a_forward_push_cuts_the_next_step_short_and_the_gait_returns_to_t_step() -> None:
    sim = Simulation()
    while sim.step_count < pushes.PUSH_AFTER_STEPS:
        sim.step()
    T = sim.params.gait.T_step
    while sim.controller.phase < 0.9 * T:
        sim.step()
    sim.push(0.9 * total_mass(sim.params))
    durations = []
    while len(durations) < 8:
        before = sim.controller.plan_
        sim.step()
        if sim.controller.plan_ is not before:
            durations.append(sim.controller.plan_.gait.T_step)
    assert min(durations[:2]) < T
    assert durations[-1] == T
