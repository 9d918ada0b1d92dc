"""Telemetry: one record per control tick and one per walking step, and the run summary."""

from __future__ import annotations

import csv
import io
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from .pickling import pickled_by_fields
from .robot import JOINTS

SUMMARY_FROM_STEP = 10  # the mean velocity is averaged from this step to the end


@pickled_by_fields
@dataclass(slots=True)
class Tick:
    """State at the end of one control tick (SI units, angles in rad). Not frozen: one is built every tick
    (docs/design.md, "The control tick's cost")."""

    t: float  # s, simulated time
    x_com: float  # m, whole-body centre of mass
    z_com: float  # m
    vx_com: float  # m/s, forward CoM velocity
    x_hip: float  # m, hip (torso centre), the LIPM point the controller steers
    vx_hip: float  # m/s
    v_d: float  # m/s, desired velocity
    v_ref: float  # m/s, LIPM reference velocity of the hip
    torso_pitch: float  # rad, forward lean theta
    stance: str  # "left" | "right"
    step: int  # walking steps completed
    ik_clamped: bool  # an inverse-kinematics target was out of reach and was clamped
    q_des: tuple[float, ...]  # rad, desired joint angles in JOINTS order
    q: tuple[float, ...]  # rad, measured joint angles
    tau: tuple[float, ...]  # N m, joint torque of the tick's last physics step


@pickled_by_fields
@dataclass(frozen=True, slots=True)
class StepRecord:
    """One walking step, recorded at the leg exchange that ends it."""

    index: int  # 1-based step number
    stance: str  # the leg that was in stance during this step
    t_start: float  # s
    t_end: float  # s, leg exchange
    t_touchdown: float  # s, first ground contact of the swing foot (t_end if none)
    x_touchdown: float  # m, world x of the new stance ankle
    x_target: float  # m, world x the swing ankle was sent to
    p_cmd: float  # m, commanded landing offset of the swing ankle ahead of the hip
    p_act: float  # m, actual offset at the exchange
    v_touchdown: float  # m/s, hip velocity at the exchange
    v_mean: float  # m/s, mean CoM velocity over the step
    v_d: float  # m/s, desired velocity during the step


def _flatten(record: Any) -> dict[str, Any]:
    row = {}
    for key, value in asdict(record).items():
        if isinstance(value, tuple):
            row.update({f"{key}_{joint}": v for joint, v in zip(JOINTS, value)})
        else:
            row[key] = value
    return row


def rows_csv(rows: Iterable[dict[str, Any]], fields: Sequence[str] | None = None) -> str:
    """CSV text of rows: a header of `fields` (default: the first row's keys), then one line per row."""
    rows = list(rows)
    fields = list(fields or (rows[0] if rows else ()))
    out = io.StringIO()
    if fields:
        writer = csv.DictWriter(out, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return out.getvalue()


def to_csv(records: list[Any]) -> str:
    """CSV text of tick or step records, joint tuples spread into one column per joint."""
    return rows_csv(_flatten(r) for r in records)


class Telemetry:
    """Tick and step records; `max_ticks` bounds the tick buffer (None: keep all)."""

    def __init__(self, max_ticks: int | None = None, max_steps: int | None = None) -> None:
        self.ticks: deque[Tick] = deque(maxlen=max_ticks)
        self.steps: deque[StepRecord] = deque(maxlen=max_steps)

    def ticks_csv(self) -> str:
        """All kept ticks as CSV."""
        return to_csv(list(self.ticks))

    def steps_csv(self) -> str:
        """All kept steps as CSV."""
        return to_csv(list(self.steps))


def tracking(
    steps: list[StepRecord], ticks: list[Tick], v_d: float, first_step: int
) -> tuple[float | None, float | None, float | None]:
    """How a walk tracked v_d from step `first_step` on: (mean velocity, its error in %, mean touchdown speed).

    The error is 100 (v_mean - v_d) / |v_d|; None where there is nothing to average (or v_d = 0).
    """
    v_mean = mean_velocity_from(steps, ticks, first_step)
    error = None if v_mean is None or v_d == 0 else 100.0 * (v_mean - v_d) / abs(v_d)
    late = [s.v_touchdown for s in steps if s.index > first_step]
    return v_mean, error, sum(late) / len(late) if late else None


def mean_velocity_from(steps: list[StepRecord], ticks: list[Tick], first_step: int) -> float | None:
    """Mean forward CoM velocity from the end of step `first_step` to the last tick (m/s)."""
    start = next((s for s in steps if s.index == first_step), None)
    if start is None or not ticks:
        return None
    t0 = start.t_end
    tick0 = next((k for k in ticks if k.t >= t0 - 1e-9), None)
    last = ticks[-1]
    if tick0 is None or last.t - tick0.t <= 0.0:
        return None
    return (last.x_com - tick0.x_com) / (last.t - tick0.t)
