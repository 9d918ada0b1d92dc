"""The teacher's download: one CSV with every student's runs, and their exercises with prediction and verdict."""

from __future__ import annotations

import csv
import io

from app.classroom.results import COLUMNS, results_csv
from app.classroom.room import Row, RunPoint, ShardState
from app.classroom.teacher import shards_html
from app.page.language import language


def test_the_class_csv_has_each_run_and_each_checked_exercise() -> None:
    rows = [
        Row("Bo", "walking", 40, 0.61, 0.6, "regression", "thesis", "pymunk", "joined", 0.0,
            {"speed": True}, {"speed": "about 0.6"}, {"speed": "mean 0.61 m/s against 0.6"}, shard="2"),
        Row("Ann", "fallen", 3, None, 0.9, "thesis", "point-feet", "box2d", "joined", 0.0, {}, shard="1"),
    ]  # fmt: skip
    runs = {
        ("2", 7, 1): RunPoint("Bo", 0.6, 0.61, False, "regression", "thesis", "pymunk", 0.4, shard="2"),
        ("1", 3, 2): RunPoint("Ann", 0.9, None, True, "thesis", "point-feet", "box2d", 0.35, shard="1"),
    }
    table = list(csv.DictReader(io.StringIO(results_csv(rows, runs))))
    assert tuple(table[0]) == COLUMNS
    assert [(r["student"], r["record"], r["run"]) for r in table] == [
        ("Ann", "student", ""), ("Bo", "student", ""), ("Bo", "exercise", ""), ("Ann", "run", "2"), ("Bo", "run", "1"),
    ]  # fmt: skip
    ann_now, bo_now, bo_exercise, ann, bo_run = table
    assert (ann_now["state"], ann_now["steps"], bo_now["mean_speed"]) == ("fallen", "3", "0.61")
    assert (ann["fell"], ann["mean_speed"], ann["engine"], ann["shard"]) == ("1", "", "box2d", "1")
    assert (bo_run["v_d"], bo_run["T_step"], bo_run["mean_speed"]) == ("0.6", "0.4", "0.61")
    assert (bo_exercise["exercise"], bo_exercise["prediction"], bo_exercise["passed"]) == ("speed", "about 0.6", "1")
    assert bo_exercise["verdict"] == "mean 0.61 m/s against 0.6"


def test_the_teacher_is_told_which_shard_was_lost_with_how_many_students() -> None:
    shards = [ShardState("1", "h:8082", 12), ShardState("2", "h:8083", None, lost=3, lost_at=90.0)]
    said = shards_html(shards, now=100.0)
    assert "Shard 1</b> · 12 tabs" in said and "lost 10 s ago with 3 students</b></span>, restarting" in said
    back = shards_html([ShardState("2", "h:8083", 2, lost=3, lost_at=90.0, back_at=95.0)], now=100.0, t=language("de"))
    assert "2 Tabs" in back and "verloren vor 10 s mit 3 Lernenden</b></span>, läuft wieder" in back
    assert shards_html([], now=100.0) == ""
