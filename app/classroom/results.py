"""The class's results as one CSV: every student's runs, and their exercises with the prediction and the verdict."""

from __future__ import annotations

import csv
import io

from app.classroom.room import EXERCISE_KEYS, Row, RunPoint

COLUMNS = (
    "shard", "student", "record", "state", "steps", "run", "law", "robot", "engine", "v_d", "T_step", "mean_speed",
    "fell", "exercise", "prediction", "passed", "verdict",
)  # fmt: skip
"""A row a student as the table shows them now (record "student"), a run ("run"), or an exercise they checked
("exercise"); SI units (m/s, s)."""


def _number(value: float | None) -> str:
    return "" if value is None else f"{value:.4g}"


def results_csv(rows: list[Row], runs: dict[tuple, RunPoint]) -> str:
    """The teacher's download: each student's row, their exercises checked (in the lesson's order), and every run
    (``runs`` keyed by (..., run number), as `Classroom.snapshot` gives them)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in sorted(rows, key=lambda r: (r.shard, r.name.lower())):
        robot = (row.law, row.variant, row.engine, _number(row.v_d))
        writer.writerow((row.shard, row.name, "student", row.state, row.steps, "", *robot, "", _number(row.mean_speed),
                         "", "", "", "", ""))  # fmt: skip
        for exercise in (k for k in EXERCISE_KEYS if k in row.exercises):
            writer.writerow((row.shard, row.name, "exercise", "", "", "", *robot, "", "", "", exercise,
                             row.predictions.get(exercise, ""), int(row.exercises[exercise]),
                             row.details.get(exercise, "")))  # fmt: skip
    for key, p in sorted(runs.items(), key=lambda item: (item[1].shard, item[1].name.lower(), item[0])):
        writer.writerow((p.shard, p.name, "run", "", "", key[-1], p.law, p.variant, p.engine, _number(p.v_d),
                         _number(p.T_step), _number(p.mean_speed), int(p.fell), "", "", "", ""))  # fmt: skip
    return out.getvalue()
