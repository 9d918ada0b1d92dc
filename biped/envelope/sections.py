"""The envelope's sections: each a plan of walks (`Plan`) and the report of its judged rows, and the
two that are not walks: the push search (`pushes`) and the speed benchmark (`real_time`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..bench import bench
from ..engines import EngineMissingError, simulation_class
from ..params import Params, resolve
from ..pushes import largest_push
from ..reach import limits
from ..sweep import Row, WalkTask
from .grids import (
    ATLAS_PASS_PCT,
    PUSH_TARGET_MPS,
    REAL_TIME_RATIO,
    STATUSES,
    TRACK_BAND_PCT,
    VELOCITY_BAND_PCT,
    Grids,
)


def judge(row: Row, steps: int, band_pct: float | None) -> tuple[str, str | None]:
    """(status, reason) of a walk against a budget of `steps` and, unless None, a velocity band (%).

    The reason is None for a pass; else one line (`STATUSES`).
    """
    if row["error"] is not None:
        return "error", row["error"]
    if row["fell"]:
        return "fall", f"fell at step {row['steps']}: {row['fall_reason']}"
    if row["steps"] < steps:
        return "stalled", f"{row['steps']} of {steps} steps within the time limit, without a fall"
    error = row["velocity_error_pct"]
    if band_pct is not None:
        if error is None or not math.isfinite(error):
            return "slow-or-fast", "no mean velocity to judge"
        if abs(error) > band_pct:
            return "slow-or-fast", f"velocity error {error:+.1f} % is beyond +-{band_pct:g} %"
    return "pass", None


@dataclass(frozen=True)
class Plan:
    """A walking section: its walks, the labels each row shows, the step budget and velocity band they are
    judged on (`judge`), and `report`, which makes the section from the judged rows in task order."""

    tasks: tuple[WalkTask, ...]
    labels: tuple[dict[str, Any], ...]
    steps: int
    band_pct: float | None
    report: Callable[[list[Row]], dict[str, Any]]


def _plan(
    base: Params,
    labels: Sequence[dict[str, Any]],
    extra: dict[str, Any],
    steps: int,
    band_pct: float | None,
    report: Callable[[list[Row]], dict[str, Any]],
) -> Plan:
    """Walks of `base` with each label and `extra` as overrides; a bad value raises ParamError here."""
    tasks = []
    for label in labels:
        overrides = {**extra, **label}
        resolve(overrides, base)
        tasks.append(WalkTask(base, tuple(overrides.items()), steps))
    return Plan(tuple(tasks), tuple(labels), steps, band_pct, report)


def walk_fields(row: Row | None) -> dict[str, Any]:
    keys = ("steps", "fell", "fall_reason", "velocity_error_pct")
    return {key: None if row is None else row[key] for key in keys}


def _passed(rows: Sequence[Row]) -> int:
    return sum(row["status"] == "pass" for row in rows)


def failing_rows(rows: Sequence[Row]) -> list[Row]:
    return [row for row in rows if row["status"] not in ("pass", "impossible", "skipped")]


def plan_atlas(base: Params, grids: Grids) -> Plan:
    """The v_d x T_step x h_c grid on flat ground; only the cells the robot can do (`reach.limits`) are walked."""
    cells = []
    for h_c in grids.atlas_h_c:
        for T_step in grids.atlas_T_step:
            for v_d in grids.atlas_v_d:
                label = {"v_d": v_d, "T_step": T_step, "h_c": h_c}
                cells.append((label, limits(resolve({**label, "terrain": "flat"}, base))))
    possible = [label for label, reasons in cells if not reasons]
    steps = grids.atlas_steps

    def report(walked: list[Row]) -> dict[str, Any]:
        by_label = iter(walked)
        rows = []
        for label, reasons in cells:
            if reasons:
                rows.append({**label, **walk_fields(None), "status": "impossible", "reason": "; ".join(reasons)})
            else:
                rows.append(next(by_label))
        passed = _passed(rows)
        pct = 100.0 * passed / len(possible) if possible else None
        return {
            "steps": steps,
            "grid": {"v_d": list(grids.atlas_v_d), "T_step": list(grids.atlas_T_step), "h_c": list(grids.atlas_h_c)},
            "cells": len(cells),
            "impossible": len(cells) - len(possible),
            "possible": len(possible),
            "passed": passed,
            "pass_pct": pct,
            "statuses": {s: n for s in STATUSES if (n := sum(row["status"] == s for row in rows))},
            "target_pass_pct": ATLAS_PASS_PCT,
            "target_velocity_error_pct": VELOCITY_BAND_PCT,
            "target": f">= {ATLAS_PASS_PCT:g} % of the possible cells walk all {steps} steps without a fall"
            f" within +-{VELOCITY_BAND_PCT:g} % of v_d",
            "result": f"{passed}/{len(possible)} possible cells pass"
            + (f" ({pct:.1f} %)" if pct is not None else "")
            + f"; {len(cells) - len(possible)} of {len(cells)} impossible",
            "pass": pct is not None and pct >= ATLAS_PASS_PCT,
            "rows": rows,
        }

    return _plan(base, possible, {"terrain": "flat"}, steps, VELOCITY_BAND_PCT, report)


def plan_rough(base: Params, grids: Grids) -> Plan:
    """Rough ground at each amplitude over every profile seed."""
    labels = [{"rough_amp": amp, "rough_seed": seed} for amp in grids.rough_amps for seed in grids.rough_seeds]
    steps = grids.rough_steps

    def report(rows: list[Row]) -> dict[str, Any]:
        amplitudes = []
        for amp, share in zip(grids.rough_amps, grids.rough_min_shares):
            mine = [row for row in rows if row["rough_amp"] == amp]
            walked, need = _passed(mine), math.ceil(share * len(mine) - 1e-9)
            keys = ("rough_seed", "steps", "fell", "fall_reason", "reason")
            failing = [{k: row[k] for k in keys} for row in failing_rows(mine)]
            amplitudes.append(
                {"rough_amp": amp, "seeds": len(mine), "walked": walked, "target_walked": need}
                | {"pass": walked >= need, "failing": failing}
            )
        return {
            "steps": steps,
            "seeds": list(grids.rough_seeds),
            "amplitudes": amplitudes,
            "target": "; ".join(
                f"{100 * a['rough_amp']:g} cm: >= {a['target_walked']}/{a['seeds']} seeds walk all {steps} steps"
                for a in amplitudes
            ),
            "result": ", ".join(f"{100 * a['rough_amp']:g} cm {a['walked']}/{a['seeds']}" for a in amplitudes),
            "pass": all(a["pass"] for a in amplitudes),
            "rows": rows,
        }

    return _plan(base, labels, {"terrain": "rough"}, steps, None, report)


def _every_cell(rows: list[Row], steps: int, what: str, target: str, **figures: Any) -> dict[str, Any]:
    """A section that passes when every one of its rows passes."""
    passed = _passed(rows)
    return {
        "steps": steps,
        **figures,
        "cells": len(rows),
        "passed": passed,
        "target": target,
        "result": f"{passed}/{len(rows)} {what} pass",
        "pass": passed == len(rows),
        "failing": failing_rows(rows),
        "rows": rows,
    }


def plan_stairs(base: Params, grids: Grids) -> Plan:
    """Stairs at every rise (negative: down) and run."""
    labels = [{"stair_rise": rise, "stair_run": run} for rise in grids.stair_rises for run in grids.stair_runs]
    steps = grids.stairs_steps

    def report(rows: list[Row]) -> dict[str, Any]:
        target = f"every rise and run walks all {steps} steps without a fall"
        rises, runs = list(grids.stair_rises), list(grids.stair_runs)
        return _every_cell(rows, steps, "cells", target, rises=rises, runs=runs)

    return _plan(base, labels, {"terrain": "stairs"}, steps, None, report)


def plan_slopes(base: Params, grids: Grids) -> Plan:
    """Slopes at every angle (uphill positive)."""
    labels = [{"slope_deg": deg} for deg in grids.slopes_deg]
    steps = grids.slopes_steps

    def report(rows: list[Row]) -> dict[str, Any]:
        target = f"every slope walks all {steps} steps without a fall within +-{VELOCITY_BAND_PCT:g} % of v_d"
        return _every_cell(rows, steps, "slopes", target, target_velocity_error_pct=VELOCITY_BAND_PCT)

    return _plan(base, labels, {"terrain": "slope"}, steps, VELOCITY_BAND_PCT, report)


def plan_versions(base: Params, grids: Grids) -> Plan:
    """Every robot version on every engine, on flat ground; an engine that is not installed is skipped."""
    missing: dict[str, str] = {}
    for engine in grids.engines:
        try:
            simulation_class(engine)
        except EngineMissingError as error:
            missing[engine] = str(error)
    cells = [{"variant": v, "engine": e} for v in grids.versions for e in grids.engines]
    steps = grids.versions_steps

    def report(walked: list[Row]) -> dict[str, Any]:
        by_label = iter(walked)
        rows = []
        for label in cells:
            if label["engine"] in missing:
                rows.append({**label, **walk_fields(None), "status": "skipped", "reason": missing[label["engine"]]})
            else:
                rows.append(next(by_label))
        ran = [row for row in rows if row["status"] != "skipped"]
        passed, skipped = _passed(ran), len(rows) - len(ran)
        return {
            "steps": steps,
            "cells": len(rows),
            "walked": len(ran),
            "skipped": skipped,
            "passed": passed,
            "target": f"every version on every engine walks all {steps} steps without a fall",
            "result": f"{passed}/{len(ran)} walk all {steps} steps" + (f", {skipped} skipped" if skipped else ""),
            "pass": passed == len(ran),
            "failing": failing_rows(rows),
            "rows": rows,
        }

    walk = [label for label in cells if label["engine"] not in missing]
    return _plan(base, walk, {"terrain": "flat"}, steps, None, report)


def plan_track(base: Params, grids: Grids) -> Plan:
    """The base law at every desired speed on flat ground."""
    labels = [{"v_d": v} for v in grids.track_speeds]
    steps = grids.track_steps

    def report(rows: list[Row]) -> dict[str, Any]:
        errors = [abs(row["velocity_error_pct"]) for row in rows if row["velocity_error_pct"] is not None]
        target = f"every speed walks all {steps} steps within +-{TRACK_BAND_PCT:g} % of v_d"
        section = _every_cell(rows, steps, "speeds", target, target_velocity_error_pct=TRACK_BAND_PCT)
        section["worst_abs_velocity_error_pct"] = max(errors) if errors else None
        if errors:
            section["result"] += f", worst |error| {max(errors):.2f} %"
        return section

    return _plan(base, labels, {"terrain": "flat"}, steps, TRACK_BAND_PCT, report)


PLANNERS: dict[str, Callable[[Params, Grids], Plan]] = {
    "atlas": plan_atlas,
    "rough": plan_rough,
    "stairs": plan_stairs,
    "slopes": plan_slopes,
    "versions": plan_versions,
    "track": plan_track,
}
"""The sections made of walks, each run through the one `run_walks` call of `envelope`."""


def pushes(base: Params, grids: Grids, jobs: int | None = None, scheduler: str | None = None) -> dict[str, Any]:
    """The largest velocity change survived at every phase, forward and backward, at v_d = grids.push_v_d."""
    params = resolve({"v_d": grids.push_v_d, "terrain": "flat"}, base)
    section: dict[str, Any] = {"v_d": grids.push_v_d, "phases": grids.push_phases}
    for direction, sign in (("forward", 1), ("backward", -1)):
        found = largest_push(
            params, sign, grids.push_phases, jobs, grids.push_step, grids.push_resolution, grids.push_limit, scheduler
        )
        section[direction] = {**found, "pass": abs(found["dv_mps"]) >= PUSH_TARGET_MPS}
    fwd, back = section["forward"]["dv_mps"], section["backward"]["dv_mps"]
    return section | {
        "target_dv_mps": PUSH_TARGET_MPS,
        "target": f"|dv| >= {PUSH_TARGET_MPS:g} m/s survived at each of {grids.push_phases} phases, both ways",
        "result": f"forward {fwd:.3g} m/s, backward {abs(back):.3g} m/s",
        "pass": section["forward"]["pass"] and section["backward"]["pass"],
    }


def real_time(base: Params, grids: Grids) -> dict[str, Any]:
    """`bench.bench` on the base parameters on flat ground: the full stack's speed against physics alone."""
    figures = bench(resolve({"terrain": "flat"}, base), grids.bench_seconds, grids.bench_rounds)
    ratio = figures["full_over_physics_ratio"]
    keys = ("real_time_factor", "python_servo_real_time_factor", "physics_only_real_time_factor", "compiled_servo")
    return {
        "seconds": grids.bench_seconds,
        "rounds": grids.bench_rounds,
        "full_over_physics_ratio": ratio,
        **{key: figures[key] for key in keys},
        "target_full_over_physics_ratio": REAL_TIME_RATIO,
        "target": f"full stack at >= {REAL_TIME_RATIO:g} of physics alone's speed",
        "result": f"full/physics {ratio:.2f}, real-time factor {figures['real_time_factor']:.1f}",
        "pass": ratio >= REAL_TIME_RATIO,
        "bench": figures,
    }


def row_labels(row: Row) -> dict[str, Any]:
    """A judged row's labels: what comes before its walk's figures."""
    labels = {}
    for key, value in row.items():
        if key == "steps":
            break
        labels[key] = value
    return labels
