"""Walking envelope: what the robot does at its base law, section by section, each figure next to its target.

Sections (`SECTIONS`): `atlas`, a v_d x T_step x h_c grid on flat ground whose cells the
robot cannot physically do (`reach.limits`) are listed with their reason and not walked;
`rough`, rough ground over profile seeds; `stairs`, over rise and run; `slopes`; `pushes`,
the largest push survived each way (`track.largest_push`); `versions`, every robot
version on every engine; `track`, the mean speed at `track.TRACK_SPEEDS`; `real_time`,
`bench.bench`. The walks of all sections go through one `sweep.run_walks` call.
`Grids` holds every grid and step budget (`QUICK`: a few cells of each, for tests);
`envelope` returns one JSON-ready dict, `envelope_html` a self-contained page of it.
"""

from __future__ import annotations

import html
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any, TextIO

import plotly.graph_objects as go
from plotly.offline import get_plotlyjs
from plotly.subplots import make_subplots

from .bench import bench
from .engines import EngineMissingError, simulation_class
from .params import ENGINES, VARIANTS, ParamError, Params, resolve
from .reach import limits
from .sweep import FROM_STEP, Row, WalkTask, run_walks
from .track import TRACK_SPEEDS, largest_push

SECTIONS: tuple[str, ...] = ("atlas", "rough", "stairs", "slopes", "pushes", "versions", "track", "real_time")
ATLAS_PASS_PCT = 95.0  # % of the possible atlas cells that must pass
VELOCITY_BAND_PCT = 5.0  # %, the largest |velocity error| of a passing atlas cell or slope
TRACK_BAND_PCT = 1.0  # %, the largest |velocity error| of a passing track speed
PUSH_TARGET_MPS = 1.0  # m/s, the velocity change to survive at every phase, each way
REAL_TIME_RATIO = 0.6  # the full stack's speed over physics alone (`bench`'s full_over_physics_ratio)
STATUSES: tuple[str, ...] = ("pass", "slow-or-fast", "stalled", "fall", "error", "impossible", "skipped")
"""A cell's status: passed; walked every step too slow or too fast; fewer steps in the time limit without a
fall; fell; the walk raised; the robot cannot do it (not walked); its engine is not installed (not walked)."""


def _linspace(lo: float, hi: float, count: int) -> tuple[float, ...]:
    return tuple(round(lo + (hi - lo) * i / (count - 1), 12) for i in range(count))


@dataclass(frozen=True)
class Grids:
    """Every grid and step budget of the envelope; the defaults are the full benchmark.

    rough_min_shares: for each of rough_amps, the share of the seeds that must walk every step.
    push_step, push_resolution, push_limit: `track.largest_push`'s search (m/s).
    """

    name: str = "full"
    atlas_v_d: tuple[float, ...] = _linspace(0.3, 1.0, 6)
    atlas_T_step: tuple[float, ...] = _linspace(0.3, 0.55, 6)
    atlas_h_c: tuple[float, ...] = (0.9, 1.0, 1.1, 1.2)
    atlas_steps: int = 200
    rough_amps: tuple[float, ...] = (0.03, 0.04)
    rough_min_shares: tuple[float, ...] = (1.0, 0.9)
    rough_seeds: tuple[int, ...] = tuple(range(1, 21))
    rough_steps: int = 150
    stair_rises: tuple[float, ...] = tuple(round(0.01 * i, 2) for i in range(-5, 7) if i)
    stair_runs: tuple[float, ...] = (0.35, 0.45, 0.5, 0.6, 0.8)
    stairs_steps: int = 100
    slopes_deg: tuple[float, ...] = (-12.0, -6.0, 6.0, 12.0)
    slopes_steps: int = 150
    push_v_d: float = 0.6
    push_phases: int = 10
    push_step: float = 0.25
    push_resolution: float = 0.025
    push_limit: float = 3.0
    versions: tuple[str, ...] = VARIANTS
    engines: tuple[str, ...] = ENGINES
    versions_steps: int = 250
    track_speeds: tuple[float, ...] = TRACK_SPEEDS
    track_steps: int = 200
    bench_seconds: float = 10.0
    bench_rounds: int = 3

    def __post_init__(self) -> None:
        if len(self.rough_amps) != len(self.rough_min_shares):
            raise ParamError("rough_amps and rough_min_shares must have one entry each per amplitude")


QUICK = Grids(
    name="quick",
    atlas_v_d=(0.6,),
    atlas_T_step=(0.4,),
    atlas_h_c=(1.1, 1.3),
    atlas_steps=40,
    rough_amps=(0.03,),
    rough_min_shares=(1.0,),
    rough_seeds=(1,),
    rough_steps=40,
    stair_rises=(0.04,),
    stair_runs=(0.45,),
    stairs_steps=30,
    slopes_deg=(6.0,),
    slopes_steps=40,
    push_phases=2,
    push_step=0.5,
    push_resolution=0.5,
    push_limit=1.0,
    versions_steps=40,
    track_speeds=(0.6,),
    track_steps=40,
    bench_seconds=1.0,
    bench_rounds=1,
)
"""A few cells of every grid and short walks: the whole envelope in well under a minute, for tests."""


def parse_sections(text: str) -> tuple[str, ...]:
    """NAME[,NAME...] of SECTIONS, in SECTIONS order; ParamError naming the valid sections."""
    names = [name.strip() for name in text.split(",")]
    unknown = [name for name in names if name not in SECTIONS]
    if unknown or not names:
        raise ParamError(f"unknown section {', '.join(map(repr, unknown))}; choose from {', '.join(SECTIONS)}")
    return tuple(name for name in SECTIONS if name in names)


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


def _walk_fields(row: Row | None) -> dict[str, Any]:
    keys = ("steps", "fell", "fall_reason", "velocity_error_pct")
    return {key: None if row is None else row[key] for key in keys}


def _passed(rows: Sequence[Row]) -> int:
    return sum(row["status"] == "pass" for row in rows)


def _failing(rows: Sequence[Row]) -> list[Row]:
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
                rows.append({**label, **_walk_fields(None), "status": "impossible", "reason": "; ".join(reasons)})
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
            failing = [
                {k: row[k] for k in ("rough_seed", "steps", "fell", "fall_reason", "reason")} for row in _failing(mine)
            ]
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
        "failing": _failing(rows),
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
                rows.append({**label, **_walk_fields(None), "status": "skipped", "reason": missing[label["engine"]]})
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
            "failing": _failing(rows),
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


def _run_longest_first(
    tasks: list[WalkTask], jobs: int | None, progress: TextIO | None, scheduler: str | None
) -> list[Row]:
    """`run_walks` of `tasks`, the longest planned walks handed out first so that no core idles at the end;
    the rows come back in task order."""
    if not tasks:
        return []
    cost = [task.steps * resolve(dict(task.overrides), task.base).gait.T_step for task in tasks]
    order = sorted(range(len(tasks)), key=lambda i: -cost[i])
    rows: list[Row] = [{}] * len(tasks)
    for i, row in zip(order, run_walks([tasks[i] for i in order], jobs, progress, scheduler)):
        rows[i] = row
    return rows


def _base_info(base: Params) -> dict[str, Any]:
    """The base's robot version, engine and law, and every value that differs from that version on that engine."""
    defaults = resolve({"variant": base.variant, "engine": base.sim.engine}).flat()
    changed = {name: value for name, value in base.flat().items() if value != defaults[name]}
    return {"robot": base.variant, "engine": base.sim.engine, "strategy": base.gait.strategy, "changed": changed}


def envelope(
    base: Params,
    grids: Grids = Grids(),
    sections: Sequence[str] = SECTIONS,
    jobs: int | None = None,
    progress: TextIO | None = None,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Every section in `sections` (`SECTIONS`) by name, then `summary`: each section's pass against its target,
    the grids and base used, and the wall seconds.

    The walks of every walking section run in one `run_walks` call on `jobs` local processes or the
    Dask `scheduler`; then the push search; then the speed benchmark, locally with nothing else running.
    A bad grid value raises ParamError before any walk.
    """
    started = time.perf_counter()
    plans = {name: PLANNERS[name](base, grids) for name in SECTIONS if name in sections and name in PLANNERS}
    rows = _run_longest_first([task for plan in plans.values() for task in plan.tasks], jobs, progress, scheduler)
    out: dict[str, Any] = {}
    at = 0
    for name, plan in plans.items():
        mine = rows[at : at + len(plan.tasks)]
        at += len(plan.tasks)
        judged = []
        for label, row in zip(plan.labels, mine):
            status, reason = judge(row, plan.steps, plan.band_pct)
            judged.append({**label, **_walk_fields(row), "status": status, "reason": reason})
        out[name] = plan.report(judged)
    if "pushes" in sections:
        _say(progress, "pushes: searching the largest push survived, forward then backward")
        out["pushes"] = pushes(base, grids, jobs, scheduler)
    if "real_time" in sections:
        _say(progress, f"real_time: timing {grids.bench_seconds:g} s of walking, {grids.bench_rounds} rounds")
        out["real_time"] = real_time(base, grids)
    out = {name: out[name] for name in SECTIONS if name in out}
    out["summary"] = {
        "pass": all(section["pass"] for section in out.values()),
        "sections": {name: {k: s[k] for k in ("pass", "target", "result")} for name, s in out.items()},
        "grids": asdict(grids),
        "from_step": FROM_STEP,
        "base": _base_info(base),
        "wall_s": time.perf_counter() - started,
    }
    return out


def _say(progress: TextIO | None, line: str) -> None:
    if progress is not None:
        progress.write(line + "\n")
        progress.flush()


def text_table(result: dict[str, Any], failing: int = 6) -> str:
    """A short readable report: one line per section (pass, result, target), then up to `failing` failing
    cells of each section."""
    sections = result["summary"]["sections"]
    lines = [f"{'section':<10} {'':<4}  {'result':<52}  target"]
    for name, s in sections.items():
        lines.append(f"{name:<10} {'PASS' if s['pass'] else 'FAIL':<4}  {s['result']:<52}  {s['target']}")
    for name in sections:
        bad = _failing(result[name].get("rows", []))
        for row in bad[:failing]:
            cell = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in _label(row).items())
            lines.append(f"  {name}: {cell}: {row['status']}: {row['reason']}")
        if len(bad) > failing:
            lines.append(f"  {name}: and {len(bad) - failing} more")
    summary = result["summary"]
    lines.append(f"{'all PASS' if summary['pass'] else 'not all pass'}; {summary['wall_s']:.1f} s wall")
    return "\n".join(lines)


def _label(row: Row) -> dict[str, Any]:
    """A judged row's labels: what comes before its walk's figures."""
    labels = {}
    for key, value in row.items():
        if key == "steps":
            break
        labels[key] = value
    return labels


COLOURS = {
    "pass": "#2ca02c",
    "slow-or-fast": "#ff7f0e",
    "stalled": "#bcbd22",
    "fall": "#d62728",
    "error": "#7f7f7f",
    "impossible": "#d9d9d9",
    "skipped": "#aec7e8",
}


def _hover(row: Row) -> str:
    parts = [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in _label(row).items()]
    parts.append(f"status: {row['status']}")
    if row["steps"] is not None:
        parts.append(f"steps: {row['steps']}")
    if row["velocity_error_pct"] is not None:
        parts.append(f"velocity error: {row['velocity_error_pct']:+.2f} %")
    if row["reason"]:
        parts.append(html.escape(row["reason"]))
    return "<br>".join(parts)


def _fmt(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def atlas_figure(section: dict[str, Any]) -> go.Figure:
    """A status map per h_c: T_step across, v_d up, each cell coloured by its status."""
    grid = section["grid"]
    cells = {(row["v_d"], row["T_step"], row["h_c"]): row for row in section["rows"]}
    codes = {status: i for i, status in enumerate(STATUSES)}
    n = len(STATUSES)
    scale = [[edge, COLOURS[s]] for i, s in enumerate(STATUSES) for edge in (i / n, (i + 1) / n)]
    fig = make_subplots(rows=1, cols=len(grid["h_c"]), subplot_titles=[f"h_c = {h:g} m" for h in grid["h_c"]])
    for col, h_c in enumerate(grid["h_c"], start=1):
        rows = [[cells.get((v, t, h_c)) for t in grid["T_step"]] for v in grid["v_d"]]
        fig.add_heatmap(
            x=[_fmt(t) for t in grid["T_step"]],
            y=[_fmt(v) for v in grid["v_d"]],
            z=[[None if r is None else codes[r["status"]] for r in line] for line in rows],
            text=[["" if r is None else _hover(r) for r in line] for line in rows],
            hovertemplate="%{text}<extra></extra>",
            colorscale=scale,
            zmin=-0.5,
            zmax=n - 0.5,
            showscale=col == 1,
            colorbar={"tickvals": list(range(n)), "ticktext": list(STATUSES)},
            xgap=2,
            ygap=2,
            row=1,
            col=col,
        )
        fig.update_xaxes(title_text="T_step (s)", row=1, col=col)
    fig.update_yaxes(title_text="v_d (m/s)", row=1, col=1)
    return fig.update_layout(height=420)


def rough_figure(section: dict[str, Any]) -> go.Figure:
    """Steps walked on each profile seed, a bar group per seed, one colour per amplitude."""
    fig = go.Figure()
    for amp in section["amplitudes"]:
        mine = [row for row in section["rows"] if row["rough_amp"] == amp["rough_amp"]]
        fig.add_bar(
            x=[row["rough_seed"] for row in mine],
            y=[row["steps"] for row in mine],
            name=f"{100 * amp['rough_amp']:g} cm",
            hovertext=[_hover(row) for row in mine],
            hoverinfo="text",
        )
    fig.add_hline(y=section["steps"], line_dash="dot", annotation_text="budget")
    return fig.update_layout(
        barmode="group", xaxis_title="profile seed", xaxis_type="category", yaxis_title="steps walked", height=380
    )


def stairs_figure(section: dict[str, Any]) -> go.Figure:
    """Steps walked at each stair rise (up) and run (across)."""
    cells = {(row["stair_rise"], row["stair_run"]): row for row in section["rows"]}
    rows = [[cells.get((rise, run)) for run in section["runs"]] for rise in section["rises"]]
    fig = go.Figure(
        go.Heatmap(
            x=[_fmt(run) for run in section["runs"]],
            y=[_fmt(rise) for rise in section["rises"]],
            z=[[None if r is None else r["steps"] for r in line] for line in rows],
            text=[["" if r is None else _hover(r) for r in line] for line in rows],
            hovertemplate="%{text}<extra></extra>",
            colorscale="Viridis",
            zmin=0,
            zmax=section["steps"],
            colorbar={"title": {"text": "steps"}},
            xgap=2,
            ygap=2,
        )
    )
    return fig.update_layout(xaxis_title="stair_run (m)", yaxis_title="stair_rise (m)", height=420)


def _error_figure(section: dict[str, Any], x_key: str, x_title: str, band: float) -> go.Figure:
    """Velocity error of each row against its band, each bar coloured by its status."""
    rows = section["rows"]
    fig = go.Figure(
        go.Bar(
            x=[_fmt(row[x_key]) for row in rows],
            y=[row["velocity_error_pct"] for row in rows],
            marker_color=[COLOURS[row["status"]] for row in rows],
            hovertext=[_hover(row) for row in rows],
            hoverinfo="text",
        )
    )
    for y in (-band, band):
        fig.add_hline(y=y, line_dash="dot")
    return fig.update_layout(xaxis_title=x_title, yaxis_title="velocity error (%)", height=360)


def pushes_figure(section: dict[str, Any]) -> go.Figure:
    """The largest |dv| survived each way against the target."""
    ways = ("forward", "backward")
    fig = go.Figure(
        go.Bar(
            x=list(ways),
            y=[abs(section[w]["dv_mps"]) for w in ways],
            marker_color=[COLOURS["pass" if section[w]["pass"] else "fall"] for w in ways],
        )
    )
    fig.add_hline(y=section["target_dv_mps"], line_dash="dot", annotation_text="target")
    return fig.update_layout(yaxis_title="largest |dv| survived (m/s)", height=340)


def versions_figure(section: dict[str, Any]) -> go.Figure:
    """Steps walked by each robot version, one bar per engine."""
    fig = go.Figure()
    for engine in dict.fromkeys(row["engine"] for row in section["rows"]):
        mine = [row for row in section["rows"] if row["engine"] == engine]
        fig.add_bar(
            x=[row["variant"] for row in mine],
            y=[row["steps"] for row in mine],
            name=engine,
            hovertext=[_hover(row) for row in mine],
            hoverinfo="text",
        )
    fig.add_hline(y=section["steps"], line_dash="dot", annotation_text="budget")
    return fig.update_layout(barmode="group", yaxis_title="steps walked", height=360)


def real_time_figure(section: dict[str, Any]) -> go.Figure:
    """The full stack's speed over physics alone, against the target."""
    ratio = section["full_over_physics_ratio"]
    fig = go.Figure(
        go.Bar(x=["full / physics"], y=[ratio], marker_color=COLOURS["pass" if section["pass"] else "fall"])
    )
    fig.add_hline(y=section["target_full_over_physics_ratio"], line_dash="dot", annotation_text="target")
    return fig.update_layout(yaxis_title="speed ratio", height=320, width=420)


FIGURES: dict[str, Callable[[dict[str, Any]], go.Figure]] = {
    "atlas": atlas_figure,
    "rough": rough_figure,
    "stairs": stairs_figure,
    "slopes": lambda s: _error_figure(s, "slope_deg", "slope (deg, uphill positive)", s["target_velocity_error_pct"]),
    "pushes": pushes_figure,
    "versions": versions_figure,
    "track": lambda s: _error_figure(s, "v_d", "v_d (m/s)", s["target_velocity_error_pct"]),
    "real_time": real_time_figure,
}


def envelope_html(result: dict[str, Any]) -> str:
    """A self-contained HTML page of an `envelope` result: the summary table, then a chart per section
    (plotly.js inlined, from plotly's own bundle)."""
    summary = result["summary"]
    rows = "".join(
        f"<tr><td>{name}</td><td class={'pass' if s['pass'] else 'fail'}>{'PASS' if s['pass'] else 'FAIL'}</td>"
        f"<td>{html.escape(s['result'])}</td><td>{html.escape(s['target'])}</td></tr>"
        for name, s in summary["sections"].items()
    )
    base = summary["base"]
    changed = ", ".join(f"{k}={v}" for k, v in base["changed"].items()) or "none"
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>Walking envelope</title>",
        f"<script type='text/javascript'>{get_plotlyjs()}</script>",
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:4px 8px;text-align:left}.pass{color:#2ca02c}.fail{color:#d62728}"
        "</style></head><body>",
        "<h1>Walking envelope</h1>",
        f"<p>{html.escape(base['robot'])} on {html.escape(base['engine'])}, law {html.escape(base['strategy'])};"
        f" changed parameters: {html.escape(changed)}; grids: {html.escape(summary['grids']['name'])};"
        f" {'every section passes' if summary['pass'] else 'not every section passes'};"
        f" {summary['wall_s']:.0f} s wall.</p>",
        f"<table><tr><th>section</th><th></th><th>result</th><th>target</th></tr>{rows}</table>",
    ]
    for name, section in result.items():
        if name in FIGURES:
            figure = FIGURES[name](section).update_layout(margin={"t": 40})
            parts.append(f"<h2>{name}</h2><p>{html.escape(section['result'])}</p>")
            parts.append(figure.to_html(full_html=False, include_plotlyjs=False, div_id=f"envelope-{name}"))
    parts.append("</body></html>")
    return "\n".join(parts)
