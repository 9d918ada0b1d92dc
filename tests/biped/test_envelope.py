"""The envelope benchmark on a tiny grid: its layout, impossible cells left unwalked, and the CLI's one-line errors."""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

import pytest

from biped.cli import main
from biped.engines import EngineMissingError
from biped.envelope import QUICK, SECTIONS, envelope, envelope_html, parse_sections, runner, sections, text_table
from biped.params import ParamError, Params
from biped.sweep import WalkTask

TINY = replace(
    QUICK,
    name="tiny",
    atlas_v_d=(0.6,),
    atlas_T_step=(0.4,),
    atlas_h_c=(1.1, 1.3),  # 1.3 m is above what the leg reaches
    atlas_steps=25,
    rough_seeds=(1,),
    rough_steps=25,
    versions=("feet-ankle-control",),
    versions_steps=25,
)


@pytest.fixture(scope="module")
def walked() -> Iterator[tuple[dict[str, Any], list[WalkTask]]]:
    """The atlas, rough and versions sections on TINY, with Box2D made missing, and every task handed to run_walks."""
    tasks: list[WalkTask] = []
    real = runner.run_walks

    def recording(todo: list[WalkTask], *args: Any) -> list[dict[str, Any]]:
        tasks.extend(todo)
        return real(todo, *args)

    def no_box2d(engine: str) -> Any:
        if engine == "box2d":
            raise EngineMissingError("box2d is not here")
        return object

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(runner, "run_walks", recording)
        patch.setattr(sections, "simulation_class", no_box2d)
        yield envelope(Params(), TINY, ("versions", "atlas", "rough"), jobs=2), tasks


def test_sections_come_in_order_then_the_summary(walked: tuple[dict[str, Any], list[WalkTask]]) -> None:
    result, _ = walked
    assert list(result) == ["atlas", "rough", "versions", "summary"]
    summary = result["summary"]
    assert set(summary["sections"]) == {"atlas", "rough", "versions"}
    for name, section in summary["sections"].items():
        assert section == {k: result[name][k] for k in ("pass", "target", "result")}
    assert summary["grids"]["name"] == "tiny" and summary["grids"]["atlas_h_c"] == (1.1, 1.3)
    assert summary["base"]["changed"] == {} and summary["wall_s"] > 0
    json.dumps(result)


def test_the_impossible_cell_is_not_walked_and_carries_its_reason(
    walked: tuple[dict[str, Any], list[WalkTask]],
) -> None:
    result, tasks = walked
    atlas = result["atlas"]
    assert (atlas["cells"], atlas["impossible"], atlas["possible"]) == (2, 1, 1)
    possible, impossible = atlas["rows"]
    assert impossible["h_c"] == 1.3 and impossible["status"] == "impossible" and "h_c 1.30" in impossible["reason"]
    assert impossible["steps"] is None and impossible["fell"] is None
    assert possible["h_c"] == 1.1 and possible["steps"] is not None
    assert possible["status"] in ("pass", "fall", "slow-or-fast", "stalled")
    assert atlas["passed"] == (possible["status"] == "pass") and atlas["pass_pct"] in (0.0, 100.0)
    assert not any(dict(task.overrides).get("h_c") == 1.3 for task in tasks)
    assert len(tasks) == 1 + 1 + 1  # one possible atlas cell, one rough seed, one version on pymunk


def test_rough_counts_each_amplitude_and_names_its_failing_seeds(
    walked: tuple[dict[str, Any], list[WalkTask]],
) -> None:
    rough = walked[0]["rough"]
    (amp,) = rough["amplitudes"]
    (row,) = rough["rows"]
    assert amp["rough_amp"] == 0.03 and amp["seeds"] == 1 and amp["target_walked"] == 1
    assert amp["walked"] == (row["status"] == "pass") and amp["pass"] == (amp["walked"] >= 1)
    assert [f["rough_seed"] for f in amp["failing"]] == ([] if amp["pass"] else [1])


def test_a_missing_engine_is_skipped_with_its_message(walked: tuple[dict[str, Any], list[WalkTask]]) -> None:
    versions = walked[0]["versions"]
    pymunk, box2d = versions["rows"]
    assert box2d["engine"] == "box2d" and box2d["status"] == "skipped" and box2d["reason"] == "box2d is not here"
    assert pymunk["engine"] == "pymunk" and pymunk["steps"] is not None
    assert (versions["cells"], versions["walked"], versions["skipped"]) == (2, 1, 1)


def test_the_table_and_the_page(walked: tuple[dict[str, Any], list[WalkTask]]) -> None:
    result, _ = walked
    table = text_table(result)
    assert table.splitlines()[1].startswith("atlas") and "wall" in table.splitlines()[-1]
    page = envelope_html(result)
    assert page.startswith("<!DOCTYPE html>") and "<script src" not in page
    assert all(f"envelope-{name}" in page for name in ("atlas", "rough", "versions"))


def test_sections_parse_in_their_own_order() -> None:
    assert parse_sections("track,atlas") == ("atlas", "track")
    with pytest.raises(ParamError, match="walls"):
        parse_sections("atlas,walls")


def test_cli_rejects_an_unknown_section_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["envelope", "--only", "atlas,walls"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "walls" in err
    assert all(name in err for name in SECTIONS)
