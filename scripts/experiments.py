"""Regenerate docs/experiments.md: the thesis's robot versions run headless on both engines beside its
reported numbers, and the thesis's final robot with each candidate cause of its overshoot switched on or off.

Usage: python scripts/experiments.py [--steps N] [--out docs/experiments.md] [--jobs N]
"""

from __future__ import annotations

import argparse
import json
import statistics
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments_terrain import HEADING as TERRAIN_HEADING

from biped.files import write_atomic
from biped.params import ENGINE_DEFAULTS, resolve, thesis_gains
from biped.telemetry import SUMMARY_FROM_STEP
from biped.walk import walk

# The thesis's controller as its equations read most literally: the ideal hand-over and a
# posture integral restarted at every leg exchange (the `thesis` strategy's defaults are the
# measured hand-over and one running integral).
AS_WRITTEN: tuple[tuple[str, str], ...] = (("handover", "ideal"), ("posture_reset", "exchange"))
# Biped Lab's joint servo: the PD output as a torque every 1 ms physics step, the planner every 10 ms.
SERVO_1MS: tuple[tuple[str, float | str], ...] = (("motor", "torque"), ("dt", 0.001), ("substeps", 10))
PYMUNK = "pymunk"
BOX2D = "box2d"
SPEED = "speed"
SETUPS: dict[str, tuple[str, str, tuple[tuple[str, float | str], ...]]] = {
    PYMUNK: ("pymunk", "pymunk", ()),
    BOX2D: ("Box2D at 50 Hz, its speed motor, gains tuned in Box2D", "box2d", ()),
    SPEED: ("Box2D at 50 Hz, its speed motor, the thesis's gains", "box2d", ()),
    "gym": ("Box2D at 50 Hz, its torque-cap motor, the thesis's gains", "box2d", (("motor", "box2d"),)),
    "servo": ("Box2D, 1 ms torque servo", "box2d", SERVO_1MS),
    "servo-mu": ("Box2D, 1 ms torque servo, mu_part = 2.5", "box2d", (*SERVO_1MS, ("mu_part", 2.5))),
    "motor-1ms": (
        "Box2D, its torque-cap motor at 1 ms",
        "box2d",
        (("motor", "box2d"), ("dt", 0.001), ("substeps", 10)),
    ),
}
"""Engine set-ups by key: label, engine and overrides (`params.resolve`: an engine or motor brings its
defaults). Every Box2D set-up but `box2d`, Box2D's own defaults, runs the thesis's gains of the robot
version: a motor other than the speed motor brings them, and `speed` asks for them."""


@dataclass(frozen=True)
class Experiment:
    """One row: a thesis robot version with overrides, and what the thesis reported for it."""

    name: str
    variant: str
    overrides: tuple[tuple[str, float | str], ...]
    thesis_steps: str
    thesis_velocity: str
    setup: str = PYMUNK
    why: str = ""  # why the row differs from the thesis, in one line


@dataclass(frozen=True)
class Candidate:
    """One row of the overshoot table: overrides of the final robot and the thesis lines behind them."""

    name: str
    lines: str
    overrides: tuple[tuple[str, float | str], ...]


X0_025: tuple[tuple[str, float | str], ...] = (("x0", 0.25),)
X0_0173: tuple[tuple[str, float | str], ...] = (("x0", 0.173),)
# Every version runs from both of the thesis's initial positions: the earlier versions' own start
# is the set-up's 0.25 (l. 618), the final robot's 0.173 (l. 1092).
EARLIER_X0 = ((), X0_0173)
FINAL_X0 = ((), X0_025)
# The version without ankle control with its ankle over the foot's centre, as on the final robot.
CENTRED: tuple[tuple[str, float | str], ...] = (("ankle_at", 0.5),)
NO_ANKLE_SPEED = "not given; below the final robot's (l. 1167)"  # the thesis without ankle control
# The thesis's robot versions, each run on every engine set-up.
VERSIONS: tuple[tuple[str, str, tuple[tuple[str, float | str], ...], str, str], ...] = (
    (
        "Point feet (four joints), theta_d = 0.3, x0 = 0.25 (its start, l. 618)",
        "point-feet",
        (),
        "4, then falls",
        "rising until the fall",
    ),
    (
        "Point feet, x0 = 0.173 (the final robot's start)",
        "point-feet",
        X0_0173,
        "4, then falls",
        "rising until the fall",
    ),
    (
        "Feet, no ankle control (feet held at 0.71 rad, the ankle at the heel), x0 = 0.25 (its start)",
        "feet-no-ankle-control",
        (),
        "256 (end of terrain)",
        NO_ANKLE_SPEED,
    ),
    ("Feet, no ankle control, x0 = 0.173", "feet-no-ankle-control", X0_0173, "256 (end of terrain)", NO_ANKLE_SPEED),
    (
        "Feet, no ankle control, the ankle over the foot's centre (ankle_at = 0.5), x0 = 0.25",
        "feet-no-ankle-control",
        CENTRED,
        "256 (end of terrain)",
        NO_ANKLE_SPEED,
    ),
    (
        "Feet with ankle control, x0 = 0.173 (final)",
        "feet-ankle-control",
        (),
        "203 (end of terrain)",
        "about 1.0, peaks 1.5",
    ),
    (
        "Feet with ankle control, x0 = 0.25",
        "feet-ankle-control",
        X0_025,
        "210 (end of terrain)",
        "about 1.0",
    ),
)

# Why a row differs from the thesis, by (variant, overrides, set-up); written from the measured figures.
_GYM = (
    "the motor drives a joint at full speed once the PD output passes about 0.01, so each joint jumps omega dt ="
    " 0.08-0.12 rad a tick; the stance knee's jumps throw the 0.68 kg robot off the ground within 0.1 s"
)
_MOTOR_1MS = (
    "below its speed limit the motor is a PD a hundred times stiffer (torque 100 u): the robot judders,"
    " barely moves forward and falls, as the same model does in pymunk"
)
_HEELS = (
    "0.71 rad levels the foot only with the hip well ahead of it, as at the start; from touchdown to mid-stance it"
    " tips the toes up 0.1-0.3 rad, so the robot rocks on its heels"
)
_FINAL_PYMUNK = (
    "the upright-torso IK lands the foot 5.5 cm short, so it overshoots v_d as the thesis did; the mean"
    " is short of it (+12 % against +67 %): the stance hip lags its LIPM reference"
)
_FINAL_SERVO = "the feet slip at the thesis's friction 0.5 and cost speed, as pymunk at mu = 0.5 (0.43 m/s)"
_FINAL_SAME = (
    "the same robot, servo and contact friction as pymunk give pymunk's walk: the engine is not the gap;"
    " the touchdown speed is the thesis's 1.0, the mean is not"
)
_BOX2D_FINAL = (
    "its gains are tuned for the law's aim, the touchdown speed at v_d; tuned for a mean of 1.0 m/s instead, the"
    " best that holds walks at 0.58-0.67 m/s: the thesis's 1.0 does not come back in its engine"
)
_BOX2D_SPEED = (
    "the speed loop needs K_p dt < 2 and the thesis's knee K_p = 200 gives 4, and its K_d = 4 asks for a"
    " target speed four times the joint's own, against it: the knees oscillate and the robot tips over"
)
_BOX2D_HELD = (
    "walks every step asked (the thesis's ran to its terrain's end), on gains of its own tuned in Box2D: its first"
    " eight steps swing between -0.07 and 0.84 m/s a step as it leans and over-corrects, as the thesis's did"
    " (l. 1044), then it settles; each foot lands within 8 cm of its command; the torso stays near upright"
    " (0.01 rad against theta_d = 0.2), its tuned posture K_p near 0"
)
_HELD_SERVO = (
    "the thesis's gains under a 1 ms torque servo, on either engine: the swing foot lands further short of its"
    " command step by step (to 28-98 cm before the fall, against Box2D's defaults' 8 cm at most) and the speed"
    " runs away forward or back until the torso tips"
)
_BOX2D_CENTRED = (
    "the held foot rocks on a heel 0.19 m behind the ankle the LIPM pivots on: the first foot lands 14 cm short"
    " and the torso tips over at step 1 (at step 2 on the final robot's gains, scaled)"
)
_HELD_ON_PYMUNK = (
    "pymunk's motor, solved in 10 iterations, falls short of its target speed within a 20 ms step, as for the"
    " final robot; with 100 iterations it walks 8 and 11 steps from the two starts"
)
_POINT_BOX2D_0173 = (
    "falls sooner than from its own start: its speed runs to 1.3 m/s within two steps, the second foot lands 35 cm"
    " short of its command, and the torso pitches past 0.9 rad as another part meets the ground"
)
_POINT_ON_PYMUNK = (
    "the thesis's row on pymunk: Box2D's motor, step rate and gains give point feet its few steps and fall, where"
    " pymunk's 1 ms torque servo on the thesis's gains falls within the first step"
)
_BOX2D_ON_PYMUNK = (
    "pymunk's motor, solved in 10 iterations, falls short of its target speed within a 20 ms step where Box2D's"
    " 180 reach it; with 100 iterations the same set-up walks 250 steps at 0.62 m/s"
)
_REGRESSION_SERVO = "meets v_d on Box2D as on pymunk: the law learns each engine's step map"
_REGRESSION_BOX2D = "5 % short of v_d, on gains tuned for the thesis's law (none were tuned for this one)"
_POINT = "falls as the thesis's did, sooner: with no ankle torque the torso's lean theta_d = 0.3 tips it past 1 rad"
_POINT_BOX2D = (
    "falls as the thesis's did, a step later, its speed rising to 1.4 m/s: each foot lands 9-34 cm short of its"
    " command, so the placement cannot brake, and the torso tips over"
)
_POINT_STUMBLE = (
    "falls within its first step, as from 0.173: the torso pitches 0.6 rad forward within 0.2 s, the hip's speed"
    " swings between -2 and +3.6 m/s, and a part other than a foot hits the ground"
)
WHY: dict[tuple[str, tuple[tuple[str, float | str], ...], str], str] = {
    **{(variant, overrides, "gym"): _GYM for _, variant, overrides, _, _ in VERSIONS},
    **{(variant, overrides, SPEED): _BOX2D_SPEED for _, variant, overrides, _, _ in VERSIONS},
    **{("feet-ankle-control", x0, BOX2D): _BOX2D_FINAL for x0 in FINAL_X0},
    **{("feet-no-ankle-control", x0, BOX2D): _BOX2D_HELD for x0 in EARLIER_X0},
    ("feet-no-ankle-control", CENTRED, BOX2D): _BOX2D_CENTRED,
    **{(variant, overrides, "motor-1ms"): _MOTOR_1MS for _, variant, overrides, _, _ in VERSIONS},
    **{("point-feet", x0, setup): _POINT for setup in (PYMUNK, "servo", "servo-mu") for x0 in EARLIER_X0},
    ("point-feet", (), PYMUNK): _POINT_STUMBLE,
    ("point-feet", (), BOX2D): _POINT_BOX2D,
    ("point-feet", X0_0173, BOX2D): _POINT_BOX2D_0173,
    **{
        ("feet-no-ankle-control", x0, setup): _HELD_SERVO
        for setup in (PYMUNK, "servo", "servo-mu")
        for x0 in EARLIER_X0
    },
    **{("feet-no-ankle-control", CENTRED, setup): _HEELS for setup in (PYMUNK, "servo", "servo-mu")},
    **{("feet-ankle-control", x0, PYMUNK): _FINAL_PYMUNK for x0 in FINAL_X0},
    **{("feet-ankle-control", x0, "servo"): _FINAL_SERVO for x0 in FINAL_X0},
    **{("feet-ankle-control", x0, "servo-mu"): _FINAL_SAME for x0 in FINAL_X0},
}


EXPERIMENTS = (
    *(
        Experiment(name, variant, overrides, steps, velocity, setup, WHY.get((variant, overrides, setup), ""))
        for name, variant, overrides, steps, velocity in VERSIONS
        for setup in SETUPS
    ),
    Experiment(
        "Final robot, Box2D's torque-cap motor", "feet-ankle-control", (("motor", "box2d"),), "(a thesis reading)", "-"
    ),
    *(
        Experiment(
            f"{name}, Box2D's defaults (50 Hz, speed motor, its gains)",
            variant,
            tuple(ENGINE_DEFAULTS["box2d"].items()),
            steps,
            velocity,
            PYMUNK,
            why,
        )
        for name, variant, steps, velocity, why in (
            ("Point feet", "point-feet", "4, then falls", "rising until the fall", _POINT_ON_PYMUNK),
            (
                "Feet, no ankle control",
                "feet-no-ankle-control",
                "256 (end of terrain)",
                NO_ANKLE_SPEED,
                _HELD_ON_PYMUNK,
            ),
            ("Final robot", "feet-ankle-control", "203 (end of terrain)", "about 1.0, peaks 1.5", _BOX2D_ON_PYMUNK),
        )
    ),
    *(
        Experiment(
            "Final robot, Biped Lab's default law (online regression)",
            "feet-ankle-control",
            (("strategy", "regression"),),
            "(future work in the thesis)",
            "-",
            setup,
            why,
        )
        for setup, why in ((PYMUNK, ""), ("servo-mu", _REGRESSION_SERVO), (BOX2D, _REGRESSION_BOX2D))
    ),
)

CANDIDATES = (
    Candidate("As written: ideal hand-over, posture integral restarted each step", "420, 466, 711", AS_WRITTEN),
    Candidate("Measured hand-over only", "420, 468", (("posture_reset", "exchange"),)),
    Candidate("Running posture integral only", "503-506, 711, 1139", (("handover", "ideal"),)),
    Candidate("Both (the `thesis` strategy's defaults, presets thesis-final, thesis-x0-0.25)", "as above", ()),
    Candidate("Both, swing-leg IK on the measured torso angle", "536-556 (upright IK)", (("swing_ik", "measured"),)),
    Candidate("Both, leg exchange at the swing foot's touchdown", "406", (("exchange", "contact"),)),
    Candidate("Both, Box2D's friction sqrt(0.1 x 2.5) = 0.5", "602-611, 742", (("mu", 0.5),)),
    Candidate("Both, Box2D's torque-cap motor", "629, 742-748", (("motor", "box2d"),)),
    Candidate("Both, planner at Gym's 50 Hz (servo at 1 kHz)", "562 (Gym's Box2D)", (("substeps", 20),)),
    Candidate("As written, leg exchange at touchdown", "406", (*AS_WRITTEN, ("exchange", "contact"))),
    Candidate("As written, Box2D's friction 0.5", "602-611, 742", (*AS_WRITTEN, ("mu", 0.5))),
    Candidate("As written, Box2D's torque-cap motor", "629, 742-748", (*AS_WRITTEN, ("motor", "box2d"))),
)


def run(
    variant: str, overrides: tuple[tuple[str, float | str], ...], steps: int, setup: str = PYMUNK
) -> dict[str, Any]:
    """Walk headless with the thesis's foot-placement law on an engine set-up; the summary with the mean lean,
    the peak speed and the landing shortfall."""
    _, engine, setup_overrides = SETUPS[setup]
    gains = thesis_gains(variant) if setup == SPEED else {}  # else the motor's own (`params.MOTOR_GAINS`)
    named = {"variant": variant, "engine": engine, "strategy": "thesis", **dict(setup_overrides), **gains}
    params = resolve({**named, **dict(overrides)})
    result = walk(params, steps=steps)
    ticks = [t for t in result.telemetry.ticks if t.step >= SUMMARY_FROM_STEP]
    late = [s for s in result.telemetry.steps if s.index > SUMMARY_FROM_STEP]
    summary = dict(result.summary)
    summary["torso_lean_rad"] = statistics.mean(t.torso_pitch for t in ticks) if ticks and late else None
    summary["peak_velocity_mps"] = max(t.vx_com for t in ticks) if ticks and late else None
    summary["landing_short_m"] = statistics.mean(s.p_cmd - s.p_act for s in late) if late else None
    return summary


def _fmt(value: float | None, digits: int = 2, scale: float = 1.0) -> str:
    return "-" if value is None else f"{scale * value:.{digits}f}"


def _fell(s: dict[str, Any]) -> str:
    return f"yes, {s['fall_reason']} at {s['fall_time_s']:.2f} s" if s["fell"] else "no"


def render(rows: list[tuple[Experiment, dict]], candidates: list[tuple[Candidate, dict]], steps: int) -> str:
    """The Markdown page."""
    lines = [
        "# Experiments: the thesis's robot versions in pymunk and in Box2D",
        "",
        f"Generated by `python scripts/experiments.py --steps {steps}`; every run is headless and deterministic,"
        " with the thesis's foot-placement law (`strategy=thesis`, its defaults: the measured hand-over and one"
        " running posture integral) unless the row says otherwise, the thesis's gains for each version (on"
        " Box2D's defaults, the gains tuned for its speed motor: the final robot's, scaled per version, and"
        " the version without ankle control's own) and v_d = 0.6 m/s."
        " *Mean velocity* is the forward CoM velocity averaged from step 10 to the end;"
        " *touchdown velocity* is the hip's speed at each leg exchange, averaged over the same steps, which is"
        " the number the thesis's law regulates to v_d. *As written* is the thesis's controller read most"
        " literally: the ideal hand-over and the posture integral restarted at every leg exchange. *Peak* is"
        " the highest forward CoM velocity from step 10 on. Each version runs on every engine set-up: pymunk"
        " (Biped Lab's default: PD torque every 1 ms, contact friction 2.5), and Box2D (`--engine box2d`) at"
        " Gymnasium's BipedalWalker's one step a 50 Hz tick with the friction of the thesis's table mixed as"
        " Box2D mixes it: first its defaults (BipedalWalker's speed motor and gains tuned for it), then its two"
        " motors with the thesis's gains, then under Biped Lab's servo (at that friction and at pymunk's), and"
        " with the torque-cap motor at Biped Lab's 1 ms step.",
        "",
        "| robot version | engine | steps walked (ours) | fell | mean velocity (m/s) | touchdown velocity (m/s)"
        " | peak (m/s) | thesis: steps | thesis: velocity (m/s) | why it differs |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e, s in rows:
        lines.append(
            f"| {e.name} | {SETUPS[e.setup][0]} | {s['steps']} | {_fell(s)} | {_fmt(s['mean_velocity_mps'])} |"
            f" {_fmt(s['mean_touchdown_velocity_mps'])} | {_fmt(s['peak_velocity_mps'])} | {e.thesis_steps} |"
            f" {e.thesis_velocity} | {e.why or '-'} |"
        )
    lines += [
        "",
        "## Where the overshoot comes from: the final robot (x0 = 0.173), one candidate at a time",
        "",
        "Thesis lines refer to `dynamic-walking-thesis.tex`. *Torso lean* is the mean forward pitch from step 10"
        " on (theta_d = 0.1 rad); *landing short* is how far behind its commanded offset p the swing foot"
        " lands, relative to the hip, at each leg exchange.",
        "",
        "| candidate | thesis lines | steps | fell | mean velocity (m/s) | touchdown velocity (m/s)"
        " | torso lean (rad) | landing short (cm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c, s in candidates:
        lines.append(
            f"| {c.name} | {c.lines} | {s['steps']} | {_fell(s)} | {_fmt(s['mean_velocity_mps'])} |"
            f" {_fmt(s['mean_touchdown_velocity_mps'])} | {_fmt(s['torso_lean_rad'], 3)} |"
            f" {_fmt(s['landing_short_m'], 1, 100.0)} |"
        )
    lines += ["", Path(__file__).with_name("experiments_notes.md").read_text().strip(), ""]
    return "\n".join(lines)


def main() -> None:
    """Run every experiment in worker processes and write the page."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=250)
    parser.add_argument("--out", default="docs/experiments.md")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: every core)")
    parser.add_argument("--json", action="store_true", help="also print the summaries as JSON")
    args = parser.parse_args()
    tasks = [(e.variant, e.overrides, e.setup) for e in EXPERIMENTS]
    tasks += [("feet-ankle-control", c.overrides, PYMUNK) for c in CANDIDATES]
    variants, overrides, setups = zip(*tasks)
    with ProcessPoolExecutor(args.jobs) as pool:
        summaries = list(pool.map(run, variants, overrides, [args.steps] * len(tasks), setups))
    rows, candidates = summaries[: len(EXPERIMENTS)], summaries[len(EXPERIMENTS) :]
    page = render(list(zip(EXPERIMENTS, rows)), list(zip(CANDIDATES, candidates)), args.steps)
    old = Path(args.out).read_text(encoding="utf-8") if Path(args.out).exists() else ""
    terrain = old.partition(f"\n{TERRAIN_HEADING}\n")  # scripts/experiments_terrain.py writes that section
    write_atomic(args.out, page + (f"\n{TERRAIN_HEADING}\n{terrain[2]}" if terrain[1] else ""))
    if args.json:
        print(json.dumps([{k: v for k, v in s.items() if k != "params"} for s in summaries], indent=2))


if __name__ == "__main__":
    main()
