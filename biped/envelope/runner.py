"""The envelope run: every section's walks in one `sweep.run_walks` call, then the push search and the
speed benchmark; `text_table`, its short readable report."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict
from typing import Any, TextIO

from ..params import Params, resolve
from ..sweep import FROM_STEP, Row, WalkTask, run_walks
from .grids import FULL, SECTIONS, Grids
from .sections import PLANNERS, failing_rows, judge, pushes, real_time, row_labels, walk_fields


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
    grids: Grids = FULL,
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
            judged.append({**label, **walk_fields(row), "status": status, "reason": reason})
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
        bad = failing_rows(result[name].get("rows", []))
        for row in bad[:failing]:
            cell = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in row_labels(row).items())
            lines.append(f"  {name}: {cell}: {row['status']}: {row['reason']}")
        if len(bad) > failing:
            lines.append(f"  {name}: and {len(bad) - failing} more")
    summary = result["summary"]
    lines.append(f"{'all PASS' if summary['pass'] else 'not all pass'}; {summary['wall_s']:.1f} s wall")
    return "\n".join(lines)
