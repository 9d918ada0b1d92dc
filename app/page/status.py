"""The status panel: a snapshot of one session's run, and its Markdown as a pure function of it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from html import escape

from app.page.biped_texts import biped_text
from app.page.language import N_, Translate
from app.page.scene_rate import SLOW_HZ
from app.sim.mirror import SimMirror
from biped.analysis import hip_energy, v_d_meaning
from biped.engines.core import Fall
from biped.params import MOTOR_GAIN_UNITS, PARAM_SPECS, Params
from biped.reach import limits

MOTOR_TEXT = {
    "torque": N_("the PD output as a torque"),
    "box2d": N_("BipedalWalker's torque-cap motor (each K_p in {kp}, each K_d in {kd})"),
    "box2d-speed": N_("BipedalWalker's speed motor (each K_p in {kp}, each K_d a pure number)"),
}
"""What each joint motor model (`biped.params.MOTORS`) is, for the status (``{kp}``, ``{kd}``: its gains' units)."""


@dataclass(frozen=True)
class Status:
    """What the status panel says about one run (SI units)."""

    time: float  # s, simulated
    steps: int
    distance: float  # m, of the CoM since the start
    paused: bool
    real_time_factor: float | None  # None until measured
    speed: float  # the speed slider (1 = real time)
    overload: str | None  # the server's capacity line, when it cannot keep up
    lost: float  # s of wall time this run did not simulate because the server was too busy (0: none lately)
    v_d: float  # m/s
    v_d_meaning: str  # what v_d stands for under the running law
    terrain: str | None  # the ground's spec; None on flat ground
    climb: float  # m, height climbed
    last_step: tuple[float, float] | None  # m/s, (mean, touchdown) speed of the last step
    energy: float | None  # J/kg, orbital energy of the hip over the stance ankle (`biped.analysis.hip_energy`)
    fall: Fall | None
    auto_reset: bool
    error: str | None  # a simulation error, shown until Reset
    pending: tuple[str, ...]  # "symbol = value" of settings that apply at the next Reset
    notice: str | None  # the last message for the user (an ignored value, a recording's files)
    engine: str | None = None  # what runs the robot when it is not pymunk (`engine_line`)
    limits: tuple[str, ...] = ()  # what the setting asks that the robot cannot do (`biped.reach.limits`)
    scene_hz: float | None = None  # scene frames a second the tab's browser is sent (`app.page.scene_rate`)

    @property
    def mean_velocity(self) -> float:
        """Mean forward CoM velocity since the start (m/s)."""
        return self.distance / self.time if self.time > 0 else 0.0


def run_status(
    mirror: SimMirror,
    *,
    paused: bool,
    real_time_factor: float | None,
    speed: float,
    overload: str | None,
    lost: float,
    auto_reset: bool,
    error: str | None,
    pending: tuple[str, ...],
    notice: str | None,
    scene_hz: float | None = None,
    texts: Translate = N_,
) -> Status:
    """The status of the run ``mirror`` shows, with what the session adds to it (its engine line in
    ``texts``' language)."""
    tick, params = mirror.last_tick, mirror.params
    energy = None
    if tick is not None and mirror.view is not None:
        energy = hip_energy(tick.x_hip, tick.vx_hip, mirror.view.stance_x, params)
    return Status(
        time=mirror.time,
        steps=mirror.step_count,
        distance=tick.x_com - mirror.start_x if tick is not None else 0.0,
        paused=paused,
        real_time_factor=real_time_factor,
        speed=speed,
        overload=overload,
        lost=lost,
        v_d=params.gait.v_d,
        v_d_meaning=v_d_meaning(params),
        terrain=None if mirror.terrain.flat else mirror.terrain.spec,
        climb=mirror.climb(),
        last_step=(mirror.steps[-1].v_mean, mirror.steps[-1].v_touchdown) if mirror.steps else None,
        energy=energy,
        fall=mirror.fall,
        auto_reset=auto_reset,
        error=error,
        pending=pending,
        notice=notice,
        engine=engine_line(params, texts),
        limits=limits(params),
        scene_hz=scene_hz,
    )


def pending_settings(values: Mapping[str, float | str], running: Params) -> tuple[str, ...]:
    """``symbol = value`` of each panel value that applies at the next Reset and differs from the run's."""
    return tuple(
        _assignment(name, value)
        for name, value in values.items()
        if PARAM_SPECS[name].applies == "reset" and value != running.get(name)
    )


def _assignment(name: str, value: float | str) -> str:
    """``symbol = value`` of a parameter (its name where it has no symbol)."""
    symbol = PARAM_SPECS[name].symbol
    return f"{name if symbol == '-' else symbol} = {value:g}" if isinstance(value, float) else f"{name} = {value}"


def engine_line(params: Params, t: Translate = N_) -> str | None:
    """The status line of a run on Box2D, the thesis's engine: its control rate and motor (None on pymunk)."""
    sim = params.sim
    if sim.engine == "pymunk":
        return None
    units = MOTOR_GAIN_UNITS.get(sim.motor, {})
    motor = t(MOTOR_TEXT[sim.motor]).format(kp=units.get("kp_hip"), kd=units.get("kd_hip"))
    return t("engine **Box2D**, the thesis's: {rate} Hz control ticks, {motor}").format(
        rate=f"{1.0 / sim.control_dt:.0f}", motor=motor
    )


LOST_SHOWN = 0.5
"""Seconds a run must have lost to a busy server before its status says so."""


def status_text(s: Status, t: Translate = N_) -> str:
    """The status panel's Markdown, in ``t``'s language."""
    if s.paused:
        pace = t("**paused** (Step advances one control tick)")
    else:
        pace = (
            t("real-time factor **{rtf:.2f}** at speed {speed}x").format(rtf=s.real_time_factor, speed=f"{s.speed:g}")
            if s.real_time_factor is not None
            else t("real-time factor – at speed {speed}x").format(speed=f"{s.speed:g}")
        )
    overload = biped_text(s.overload, t) if s.overload else None
    lines = [t("**{overload}**: every robot walks in slow motion.").format(overload=overload)] if overload else []
    if not s.overload and s.lost >= LOST_SHOWN:
        lines.append(
            t("**server at capacity: this run lost {lost:.1f} s** of real time while the server was busy.").format(
                lost=s.lost
            )
        )
    if s.scene_hz is not None and s.scene_hz < SLOW_HZ:
        lines.append(
            t("**server at capacity: this view shows {hz:.0f} frames a second**, so the robot moves in jumps.").format(
                hz=math.floor(s.scene_hz)  # below 20, never rounded up to it
            )
        )
    lines += [
        t(
            "**t = {time:.2f} s** · **{steps}** steps · distance **{distance:.2f} m** · "
            "mean velocity **{mean:.2f} m/s**"
        ).format(time=s.time, steps=s.steps, distance=s.distance, mean=s.mean_velocity),
        pace,
        f"v_d = {s.v_d:.2f} m/s: {biped_text(s.v_d_meaning, t)}",
    ]
    if s.limits:
        limits = "; ".join(biped_text(limit, t) for limit in s.limits)
        lines.append(t("**Not possible for this robot:** {limits}.").format(limits=limits))
    if s.engine is not None:
        lines.append(s.engine)
    if s.terrain is not None:
        lines.append(
            t("ground `{terrain}` · height climbed **{climb:+.2f} m**").format(terrain=s.terrain, climb=s.climb)
        )
    if s.last_step is not None:
        mean, touchdown = s.last_step
        lines.append(
            t("last step: mean speed **{mean:.2f} m/s**, touchdown speed **{touchdown:.2f} m/s**").format(
                mean=mean, touchdown=touchdown
            )
        )
    if s.energy is not None:
        lines.append(
            t("orbital energy of the hip over the stance ankle E = **{energy:.3f} J/kg**").format(energy=s.energy)
        )
    if s.fall is not None:
        fell = t("**The robot fell at step {steps}** (t = {time:.2f} s): {reason}.").format(
            steps=s.fall.steps, time=s.fall.time, reason=biped_text(s.fall.reason, t)
        )
        lines.append(
            fell + " " + (t("Auto-reset restarts it.") if s.auto_reset else t("Press **Reset** (R) to restart."))
        )
    if s.error is not None:
        lines.append(t("**Simulation error:** `{error}`. Press **Reset** to start again.").format(error=s.error))
    if s.pending:
        lines.append(t("{settings} applies at the next **Reset**.").format(settings=", ".join(s.pending)))
    if s.notice:
        lines.append(escape(s.notice, quote=False))  # It may quote a link or a hostile client: no markup of theirs.
    return "\n\n".join(lines)
