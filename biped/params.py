"""Parameters of the robot, the gait, the gains and the simulation.

Frozen dataclasses in SI units. Every field carries its unit, its thesis symbol
and its physical range in the field metadata (read through `PARAM_SPECS`), and
the same in a comment. Defaults are the thesis's numbers (tables "System and
Model Parameters", "Robot structure parameters" and the gain table of the final
robot, "feet with correct ankle control"). Names are unique across the
sub-dataclasses, so any value can be overridden by its flat name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from functools import cache
from typing import Any, Literal

from .lipm import time_constant

Applies = Literal["tick", "step", "reset"]

VARIANTS: tuple[str, ...] = ("point-feet", "feet-no-ankle-control", "feet-ankle-control")
MOTORS: tuple[str, ...] = ("torque", "box2d", "box2d-speed")
ENGINES: tuple[str, ...] = ("pymunk", "box2d")
STRATEGIES: tuple[str, ...] = ("regression", "thesis", "deadbeat", "raibert", "capture_point")
SWING_IK: tuple[str, ...] = ("auto", "upright", "measured")
EXCHANGES: tuple[str, ...] = ("clock", "contact")
HANDOVERS: tuple[str, ...] = ("measured", "ideal")
POSTURE_RESETS: tuple[str, ...] = ("auto", "exchange", "never")
TERRAINS: tuple[str, ...] = ("flat", "slope", "stairs", "rough")


class ParamError(ValueError):
    """A parameter name or value that cannot be used; the message names the valid choices."""


def _p(
    default: float,
    unit: str,
    symbol: str,
    lo: float,
    hi: float,
    doc: str,
    applies: Applies = "tick",
) -> Any:
    """A numeric dataclass field with its unit, thesis symbol, range and doc."""
    meta = {"unit": unit, "symbol": symbol, "lo": lo, "hi": hi, "doc": doc, "applies": applies}
    return field(default=default, metadata=meta)


def _choice(default: str, choices: tuple[str, ...], symbol: str, doc: str, applies: Applies) -> Any:
    """A string dataclass field restricted to `choices`."""
    meta = {"unit": "", "symbol": symbol, "choices": choices, "doc": doc, "applies": applies}
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class RobotParams:
    """Robot structure (thesis table "Robot structure parameters") and actuators."""

    torso_l: float = _p(0.29, "m", "-", 0.05, 1.0, "torso width (along x)", "reset")  # m
    torso_h: float = _p(0.29, "m", "-", 0.05, 1.0, "torso height", "reset")  # m
    torso_m: float = _p(0.42, "kg", "-", 0.01, 10.0, "torso mass", "reset")  # kg
    thigh_l: float = _p(0.57, "m", "L", 0.1, 1.5, "thigh length", "reset")  # m, L
    thigh_w: float = _p(0.09, "m", "-", 0.01, 0.3, "thigh width", "reset")  # m
    thigh_m: float = _p(0.05, "kg", "-", 0.001, 5.0, "thigh mass", "reset")  # kg
    shin_l: float = _p(0.57, "m", "L", 0.1, 1.5, "shin length", "reset")  # m, L
    shin_w: float = _p(0.07, "m", "-", 0.01, 0.3, "shin width", "reset")  # m
    shin_m: float = _p(0.04, "kg", "-", 0.001, 5.0, "shin mass", "reset")  # kg
    foot_l: float = _p(0.38, "m", "-", 0.05, 1.0, "foot length (along x)", "reset")  # m
    foot_h: float = _p(0.10, "m", "h_f", 0.01, 0.3, "foot height: the ankle sits on top", "reset")  # m, h_f
    foot_m: float = _p(0.038, "kg", "-", 0.001, 5.0, "foot mass", "reset")  # kg
    mu: float = _p(2.5, "-", "mu", 0.0, 10.0, "ground friction coefficient", "reset")  # 1, ground friction
    mu_part: float = _p(
        0.1, "-", "-", 0.0, 10.0, "robot parts' friction coefficient (box2d mixes sqrt(mu mu_part))", "reset"
    )  # 1, thesis table "Robot structure parameters"; pymunk gives the contact mu itself
    omega_hip: float = _p(4.0, "rad/s", "omega_hip", 0.1, 50.0, "hip motor speed (box2d motor)")  # rad/s
    omega_knee: float = _p(6.0, "rad/s", "omega_knee", 0.1, 50.0, "knee motor speed (box2d motor)")  # rad/s
    omega_ankle: float = _p(4.0, "rad/s", "omega_ankle", 0.1, 50.0, "ankle motor speed (box2d motor)")  # rad/s
    tau_max: float = _p(100.0, "N m", "tau", 0.1, 1000.0, "joint torque limit")  # N m, tau
    xi_fixed: float = _p(
        0.71, "rad", "xi", -1.5, 1.5, "ankle angle held by feet-no-ankle-control", "reset"
    )  # rad, ankle to shin
    ankle_at: float = _p(
        0.5, "-", "-", 0.0, 1.0, "the ankle's place along the foot, a share of its length from the heel", "reset"
    )  # 1, 0.5: over the foot's centre; the thesis does not say
    g: float = _p(9.81, "m/s^2", "g", 0.1, 30.0, "gravity", "reset")  # m/s^2


@dataclass(frozen=True)
class GaitParams:
    """LIPM gait (thesis table "Model Parameters") and initial state."""

    h_c: float = _p(1.11, "m", "h_c", 0.5, 1.3, "constant LIPM height of the hip (CoM)", "step")  # m
    T_step: float = _p(0.4, "s", "T_step", 0.15, 1.0, "duration of one step", "step")  # s
    v_d: float = _p(
        0.6,
        "m/s",
        "v_d",
        -1.5,
        1.5,
        "desired forward speed: mean speed, or touchdown speed under strategy=thesis",
        "step",
    )  # m/s
    x0: float = _p(0.173, "m", "x(0)", -0.4, 0.4, "initial hip (LIPM point) ahead of the stance foot", "reset")  # m
    xdot0: float = _p(0.0, "m/s", "xdot(0)", -2.0, 2.0, "initial CoM velocity", "reset")  # m/s
    strategy: str = _choice(
        "regression", STRATEGIES, "p", "foot-placement law (biped.placement); thesis: v_d is touchdown speed", "step"
    )
    k_raibert: float = _p(0.03, "s", "k", 0.0, 0.5, "speed gain k of the raibert law", "step")  # s
    rls_forgetting: float = _p(
        0.9, "-", "lambda", 0.5, 1.0, "RLS forgetting factor of the regression law", "step"
    )  # 1, memory of about 1 / (1 - lambda) steps
    p_max: float = _p(0.4, "m", "p_max", 0.05, 1.0, "largest |p| a law may command (not thesis)", "step")  # m
    swing_ik: str = _choice(
        "auto",
        SWING_IK,
        "-",
        "swing-leg IK torso angle: upright (thesis), measured, auto (upright for thesis only)",
        "tick",
    )
    exchange: str = _choice(
        "clock",
        EXCHANGES,
        "-",
        "leg exchange: clock (after T_step) or contact (at the swing foot's touchdown, thesis l. 406)",
        "step",
    )
    handover: str = _choice(
        "measured",
        HANDOVERS,
        "x(0), xdot(0)",
        "LIPM state at leg exchange: measured hip (thesis l. 420) or ideal x0' = -p, xdot0' = v_s (l. 466)",
        "step",
    )

    @property
    def T_m(self) -> float:
        """Time of the swing foot's peak height (s): T_m = T_step / 2."""
        return self.T_step / 2.0

    @property
    def z_fm(self) -> float:
        """Peak swing-foot height (m): z_fm = h_c / 5."""
        return self.h_c / 5.0


@dataclass(frozen=True)
class GainParams:
    """Joint PD gains, posture PD and the velocity filter (thesis final robot)."""

    kp_hip: float = _p(48.5, "N m/rad", "K_p hip", 0.0, 1000.0, "hip stiffness")  # N m/rad
    kd_hip: float = _p(0.85, "N m s/rad", "K_d hip", 0.0, 50.0, "hip damping")  # N m s/rad
    kp_knee: float = _p(200.0, "N m/rad", "K_p knee", 0.0, 1000.0, "knee stiffness")  # N m/rad
    kd_knee: float = _p(4.0, "N m s/rad", "K_d knee", 0.0, 50.0, "knee damping")  # N m s/rad
    kp_ankle: float = _p(20.0, "N m/rad", "K_p ankle", 0.0, 1000.0, "ankle stiffness")  # N m/rad
    kd_ankle: float = _p(1.2, "N m s/rad", "K_d ankle", 0.0, 50.0, "ankle damping")  # N m s/rad
    kp_posture: float = _p(1.5, "1/s", "K_p posture", 0.0, 50.0, "torso-angle gain")  # 1/s
    kd_posture: float = _p(0.1, "-", "K_d posture", 0.0, 10.0, "torso-rate gain")  # 1
    theta_d: float = _p(0.1, "rad", "theta_d", -0.5, 0.5, "desired forward torso lean")  # rad
    a: float = _p(0.075, "-", "a", 0.001, 1.0, "low-pass filter weight per servo step")  # 1
    posture_reset: str = _choice(
        "auto",
        POSTURE_RESETS,
        "q_hip",
        "posture integral: restarted at each leg exchange, or never (one running integral, thesis l. 503);"
        " auto: never for strategy=thesis",
        "step",
    )


@dataclass(frozen=True)
class SimParams:
    """Physics and control time steps and the motor model."""

    dt: float = _p(0.001, "s", "dt", 1e-4, 0.02, "physics (and joint servo) time step", "reset")  # s
    substeps: int = _p(10, "-", "-", 1, 50, "physics steps per control tick", "reset")  # 1
    iterations: int = _p(10, "-", "-", 1, 100, "pymunk solver iterations (box2d: Gym's 180 and 60)", "reset")  # 1
    motor: str = _choice(
        "torque", MOTORS, "-", "joint motor: PD torque, or BipedalWalker's torque-cap (box2d) or speed motor", "reset"
    )
    engine: str = _choice("pymunk", ENGINES, "-", "physics engine: pymunk, or box2d (the thesis's)", "reset")
    init_noise: float = _p(0.0, "m/s", "-", 0.0, 0.5, "std. dev. of seeded noise on xdot(0)", "reset")  # m/s

    @property
    def control_dt(self) -> float:
        """Control tick (s): `substeps` physics steps."""
        return self.dt * self.substeps


@dataclass(frozen=True)
class TerrainParams:
    """The ground (`biped.terrain`): its kind and the numbers of each kind, built at reset."""

    terrain: str = _choice("flat", TERRAINS, "-", "ground: flat, slope, stairs or rough (after a flat run-up)", "reset")
    slope_deg: float = _p(5.0, "deg", "atan(k)", -20.0, 20.0, "slope angle, uphill positive", "reset")  # deg
    stair_rise: float = _p(0.04, "m", "-", -0.1, 0.1, "stair riser height, negative for down", "reset")  # m
    stair_run: float = _p(0.45, "m", "-", 0.2, 1.0, "stair tread length", "reset")  # m
    rough_amp: float = _p(0.02, "m", "-", 0.0, 0.1, "rough ground: largest height either way", "reset")  # m
    rough_seed: int = _p(1, "-", "-", 0, 1000, "rough ground: random seed of the profile", "reset")  # 1
    rough_spacing: float = _p(0.4, "m", "-", 0.1, 2.0, "rough ground: distance between heights", "reset")  # m
    run_up: float = _p(2.0, "m", "-", 0.5, 20.0, "flat ground before the terrain starts", "reset")  # m


@dataclass(frozen=True)
class Params:
    """All parameters of one run."""

    robot: RobotParams = RobotParams()
    gait: GaitParams = GaitParams()
    gains: GainParams = GainParams()
    sim: SimParams = SimParams()
    ground: TerrainParams = TerrainParams()
    variant: str = _choice("feet-ankle-control", VARIANTS, "-", "thesis robot version", "reset")

    @property
    def Tc(self) -> float:
        """LIPM time constant (s): Tc = sqrt(h_c / g) (`lipm.time_constant`)."""
        return time_constant(self.gait.h_c, self.robot.g)

    def get(self, name: str) -> Any:
        """The value of a parameter by its flat name."""
        group = _GROUP_OF.get(name)
        if group is None:
            raise ParamError(_unknown(name))
        return getattr(self if group == "" else getattr(self, group), name)

    def flat(self) -> dict[str, Any]:
        """Every parameter by flat name."""
        return {name: self.get(name) for name in PARAM_SPECS}


@dataclass(frozen=True)
class ParamSpec:
    """What is known of one parameter: where it lives, its unit, symbol, range and doc."""

    name: str
    group: str  # "robot" | "gait" | "gains" | "sim" | "ground" | "" (top level)
    unit: str
    symbol: str
    default: Any
    doc: str
    applies: Applies
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None

    @property
    def is_int(self) -> bool:
        """True for whole-number parameters."""
        return isinstance(self.default, int) and self.choices is None


def _collect_specs() -> dict[str, ParamSpec]:
    specs: dict[str, ParamSpec] = {}
    groups = {
        "robot": RobotParams,
        "gait": GaitParams,
        "gains": GainParams,
        "sim": SimParams,
        "ground": TerrainParams,
    }
    for group, cls in groups.items():
        for f in fields(cls):
            specs[f.name] = _spec(group, f)
    for f in fields(Params):
        if f.name not in groups:
            specs[f.name] = _spec("", f)
    return specs


def _spec(group: str, f: Any) -> ParamSpec:
    m = f.metadata
    return ParamSpec(
        name=f.name,
        group=group,
        unit=m["unit"],
        symbol=m["symbol"],
        default=f.default,
        doc=m["doc"],
        applies=m["applies"],
        lo=m.get("lo"),
        hi=m.get("hi"),
        choices=m.get("choices"),
    )


PARAM_SPECS: dict[str, ParamSpec] = _collect_specs()
_GROUP_OF: dict[str, str] = {name: spec.group for name, spec in PARAM_SPECS.items()}


def _unknown(name: str) -> str:
    return f"unknown parameter {name!r}; valid names: {', '.join(sorted(PARAM_SPECS))}"


def parse_value(name: str, value: Any) -> Any:
    """Check and convert one value for parameter `name`; raise ParamError naming the valid range."""
    spec = PARAM_SPECS.get(name)
    if spec is None:
        raise ParamError(_unknown(name))
    if spec.choices is not None:
        if value not in spec.choices:
            raise ParamError(f"{name}={value!r} is not a valid choice; choose one of: {', '.join(spec.choices)}")
        return value
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParamError(f"{name}={value!r} is not a number; {_range(spec)}") from None
    except OverflowError:
        raise ParamError(f"{name}={value!r} is out of range; {_range(spec)}") from None
    if not math.isfinite(number) or not (spec.lo <= number <= spec.hi):
        raise ParamError(f"{name}={value!r} is out of range; {_range(spec)}")
    if spec.is_int:
        if number != int(number):
            raise ParamError(f"{name}={value!r} must be a whole number; {_range(spec)}")
        return int(number)
    return number


def _range(spec: ParamSpec) -> str:
    unit = f" {spec.unit}" if spec.unit and spec.unit != "-" else ""
    return f"{spec.name} must be between {spec.lo:g} and {spec.hi:g}{unit}"


def with_overrides(params: Params, overrides: dict[str, Any]) -> Params:
    """A copy of `params` with values replaced by flat name, each checked by `parse_value`."""
    by_group: dict[str, dict[str, Any]] = {}
    for name, value in overrides.items():
        by_group.setdefault(PARAM_SPECS[name].group if name in PARAM_SPECS else "?", {})[name] = parse_value(
            name, value
        )
    top = by_group.pop("", {})
    parts = {group: replace(getattr(params, group), **values) for group, values in by_group.items()}
    return replace(params, **parts, **top)


def live_params(running: Params, requested: Params) -> Params:
    """`requested` with every parameter that applies only at reset kept from `running`."""
    keep = {name: running.get(name) for name, spec in PARAM_SPECS.items() if spec.applies == "reset"}
    return with_overrides(requested, keep)


# Thesis numbers per robot version (chapter "Experimentation and Results"): the
# point-feet robot used hip Kp 100.5 and theta_d 0.3; the robot with feet held at
# 0.71 rad used hip Kp 45.5, no ankle gains and theta_d 0.2; the final robot is the default.
# Both earlier versions start from the set-up's x0 = 0.25 (l. 618); x0 = 0.173 came with
# the final robot (l. 1092).
# The thesis does not say where the ankle joins the foot: over its centre on the final robot,
# at its heel for the held feet, whose sole then rocks about the ankle the LIPM pivots on
# (docs/design.md, "Where the ankle joins the foot").
_EARLIER = {"kp_ankle": 0.0, "kd_ankle": 0.0, "x0": 0.25}
_VARIANT_OVERRIDES: dict[str, dict[str, Any]] = {
    "point-feet": {**_EARLIER, "kp_hip": 100.5, "theta_d": 0.3},
    "feet-no-ankle-control": {**_EARLIER, "kp_hip": 45.5, "theta_d": 0.2, "ankle_at": 0.0},
    "feet-ankle-control": {},
}

# The thesis's final robot from its two initial positions (section "Feet with correct
# ankle control"): its law on the measured state at each leg exchange (l. 420, 468) and
# one running posture integral (l. 503, 711), so that the torso holds theta_d (l. 1139)
# and the robot walks faster than v_d, as the thesis's did (l. 1090, 1169).
_THESIS_FINAL: dict[str, Any] = {
    "variant": "feet-ankle-control",
    "strategy": "thesis",
    "handover": "measured",
    "posture_reset": "never",
}
_STAIRS = {"variant": "feet-ankle-control", "terrain": "stairs", "stair_run": 0.45}
PRESETS: dict[str, dict[str, Any]] = {
    "thesis-final": {**_THESIS_FINAL, "x0": 0.173},
    "thesis-x0-0.25": {**_THESIS_FINAL, "x0": 0.25},
    "ramp up 5°": {"variant": "feet-ankle-control", "terrain": "slope", "slope_deg": 5.0},
    "ramp down 5°": {"variant": "feet-ankle-control", "terrain": "slope", "slope_deg": -5.0},
    "stairs up 4 cm": {**_STAIRS, "stair_rise": 0.04},
    "stairs down 4 cm": {**_STAIRS, "stair_rise": -0.04, "stair_run": 0.35},  # 0.45 m treads fall going down
    "rough 2 cm": {"variant": "feet-ankle-control", "terrain": "rough", "rough_amp": 0.02, "rough_seed": 1},
}
"""Named runs: the thesis's final robot from its two starts, and the default robot on each terrain."""


# The gains of the thesis's controller for Box2D's speed motor at 50 Hz, on the final robot
# (the earlier versions get them scaled by their own thesis gains, `motor_gains`): tuned in
# Box2D by `python scripts/tune_box2d_gains.py` (40 generations, seed 1), as the thesis tuned
# its own gains in its environment (l. 996).
# With this motor K_p is in (rad/s)/rad and K_d is a pure number (u is a target speed).
BOX2D_SPEED_GAINS: dict[str, float] = {
    "kp_hip": 5.0,
    "kd_hip": 0.00062,
    "kp_knee": 11.0,
    "kd_knee": 0.055,
    "kp_ankle": 4.1,
    "kd_ankle": 0.0037,
    "a": 1.0,
    "kp_posture": 0.03,
    "kd_posture": 0.2,
}

# The same for the version without ankle control (its feet held, the ankle at the heel), where the
# final robot's gains, scaled, do not walk: tuned by `python scripts/tune_box2d_gains.py --robot
# feet-no-ankle-control` (40 generations, seed 1), as the thesis fine-tuned its hip for it (l. 1012).
BOX2D_SPEED_GAINS_HELD_FEET: dict[str, float] = {
    "kp_hip": 25.0,
    "kd_hip": 0.29,
    "kp_knee": 32.0,
    "kd_knee": 0.1,
    "a": 0.11,
    "kp_posture": 0.00067,
    "kd_posture": 0.064,
}

# The same for point feet under every law but the thesis's: searched with CMA-ES (`python
# scripts/tune_point_feet.py`: in log space, seed 1, two significant figures) under the default law
# from the scaled gains, the worst of five walks counting (x0 0.25 and 0.173, 0.05 m/s of noise,
# every K_p 20 % down and up), for 250 steps at the mean speed v_d (docs/experiments.md, "The robot
# versions without a driven ankle").
# The search raised the knee's K_p most (from 11).
# The thesis's law keeps the scaled gains: with them its point feet fall within a few steps, as in
# the thesis, and with these at once.
BOX2D_SPEED_GAINS_POINT_FEET: dict[str, float] = {
    "kp_hip": 15.0,
    "kd_hip": 0.033,
    "kp_knee": 49.0,
    "kd_knee": 0.078,
    "a": 0.39,
    "kp_posture": 0.04,
    "kd_posture": 0.29,
}

# The same for point feet on pymunk's torque motor, where the thesis's gains throw them over at step 0
# (the swing knee's K_p 200 rings the light shin and kicks the point off the ground, docs/experiments.md):
# `python scripts/tune_point_feet.py --engine pymunk --generations 12`, five walks of 60 steps.
TORQUE_GAINS_POINT_FEET: dict[str, float] = {
    "kp_hip": 21.0,
    "kd_hip": 1.4,
    "kp_knee": 88.0,
    "kd_knee": 2.4,
    "a": 0.098,
    "kp_posture": 0.8,
    "kd_posture": 0.11,
}

_JOINT_GAINS = ("hip", "knee", "ankle")
MOTOR_GAIN_UNITS: dict[str, dict[str, str]] = {
    "box2d-speed": {**{f"kp_{j}": "(rad/s)/rad" for j in _JOINT_GAINS}, **{f"kd_{j}": "-" for j in _JOINT_GAINS}},
    "box2d": {**{f"kp_{j}": "1/rad" for j in _JOINT_GAINS}, **{f"kd_{j}": "s/rad" for j in _JOINT_GAINS}},
}
"""The joint gains' units on BipedalWalker's motors: the speed motor's PD output is a target speed (rad/s),
the torque-cap motor's an action whose size, clipped to 1, scales the torque cap (a pure number)."""

# The gains that go with a joint motor where they are not the thesis's (`profile_defaults`).
MOTOR_GAINS: dict[str, dict[str, float]] = {"box2d-speed": BOX2D_SPEED_GAINS}
VERSION_MOTOR_GAINS: dict[tuple[str, str], dict[str, float]] = {
    ("feet-no-ankle-control", "box2d-speed"): BOX2D_SPEED_GAINS_HELD_FEET
}
"""A robot version's own gains for a motor (by version and motor), where the scaled ones do not walk it."""
LAW_VERSION_MOTOR_GAINS: dict[tuple[str, str], dict[str, float]] = {
    ("point-feet", "box2d-speed"): BOX2D_SPEED_GAINS_POINT_FEET,
    ("point-feet", "torque"): TORQUE_GAINS_POINT_FEET,
}
"""The same under every law but the thesis's (`motor_gains`), which keeps the thesis's version as it was."""

ENGINE_DEFAULTS: dict[str, dict[str, Any]] = {
    "pymunk": {name: PARAM_SPECS[name].default for name in ("dt", "substeps", "motor")},
    "box2d": {"dt": 0.02, "substeps": 1, "motor": "box2d-speed"},
}
"""Each engine's own time step, sub-steps and motor: pymunk's are the defaults; Box2D's are
Gymnasium's BipedalWalker's, one physics step per 50 Hz control tick, and its speed motor."""
PROFILES: tuple[str, ...] = ("variant", "engine", "motor")
"""The parameters that bring defaults of their own for others (`profile_defaults`)."""

_GAIN_NAMES = tuple(f.name for f in fields(GainParams) if f.name not in ("theta_d", "posture_reset"))
_VARIED = tuple(dict.fromkeys(name for values in _VARIANT_OVERRIDES.values() for name in values))
"""Every value some robot version sets for itself (its start, theta_d, gains)."""


def thesis_gains(variant: str) -> dict[str, float]:
    """The thesis's joint and posture gains and filter weight for one robot version, by flat name."""
    version = params_for_variant(variant)
    return {name: version.get(name) for name in _GAIN_NAMES}


def motor_gains(variant: str, motor: str, strategy: str = PARAM_SPECS["strategy"].default) -> dict[str, float]:
    """The gains tuned for `motor` for one robot version: its own (`VERSION_MOTOR_GAINS`, and under a law
    other than `thesis` `LAW_VERSION_MOTOR_GAINS`), else the final robot's.

    The final robot's (`MOTOR_GAINS`) are each scaled by the version's thesis gain over the
    final robot's, as the thesis retuned its hip K_p per version (100.5 with point feet,
    45.5 without ankle control, 48.5 on the final robot), to three significant figures; a
    gain the version does not use (0 in the thesis) stays 0.
    """
    if strategy != "thesis" and (variant, motor) in LAW_VERSION_MOTOR_GAINS:
        return dict(LAW_VERSION_MOTOR_GAINS[variant, motor])
    if (variant, motor) in VERSION_MOTOR_GAINS:
        return dict(VERSION_MOTOR_GAINS[variant, motor])
    own, final = thesis_gains(variant), thesis_gains("feet-ankle-control")
    tuned = MOTOR_GAINS.get(motor, {})
    return {name: float(f"{value * own[name] / final[name]:.3g}") for name, value in tuned.items()}


def profile_defaults(
    variant: str, engine: str, motor: str | None = None, strategy: str = PARAM_SPECS["strategy"].default
) -> dict[str, Any]:
    """Every value a run's robot version, engine and motor choose, by flat name.

    The version's thesis numbers (its start x0, theta_d and gains); the engine's time step,
    sub-steps and motor (`motor` instead when given); then the gains tuned for that motor,
    if it has its own (`motor_gains`: gains go with the motor, docs/design.md).
    """
    if engine not in ENGINE_DEFAULTS:
        raise ParamError(f"unknown engine {engine!r}; choose one of: {', '.join(ENGINES)}")
    sim = {"engine": engine, **ENGINE_DEFAULTS[engine]}
    if motor is not None:
        sim["motor"] = parse_value("motor", motor)
    version = params_for_variant(variant)
    own = {name: version.get(name) for name in ("variant", *_VARIED, *_GAIN_NAMES)}
    return {**own, **sim, **motor_gains(variant, sim["motor"], strategy)}


def resolve(overrides: dict[str, Any], base: Params | None = None) -> Params:
    """`base` (default: all defaults) with `overrides` by flat name, each checked.

    When `overrides` name a robot version, engine or motor (`PROFILES`), their defaults
    (`profile_defaults`, with `base`'s version and engine, and its motor unless the engine
    is named) come first, so that `engine=box2d` brings Box2D's step rate and `motor=box2d`
    the thesis's gains back. The step rate is the engine's: without `engine` named, `base`'s
    time step and sub-steps stay. A law named alone brings the gains that depend on it (`law_gains`).
    """
    base = base or Params()
    if not overrides.keys() & set(PROFILES):
        return with_overrides(base, {**law_gains(base, overrides), **overrides})
    variant = parse_value("variant", overrides.get("variant", base.variant))
    engine = parse_value("engine", overrides.get("engine", base.sim.engine))
    motor = overrides.get("motor", None if "engine" in overrides else base.sim.motor)
    strategy = parse_value("strategy", overrides.get("strategy", base.gait.strategy))
    defaults = profile_defaults(variant, engine, motor, strategy)
    if "engine" not in overrides:
        defaults.update(dt=base.sim.dt, substeps=base.sim.substeps)
    return with_overrides(base, {**defaults, **overrides})


def law_gains(base: Params, overrides: dict[str, Any]) -> dict[str, float]:
    """The gains a change of law in `overrides` brings where the version's gains depend on the law
    (`LAW_VERSION_MOTOR_GAINS`: to or from `thesis`), as `profile_defaults` gives them; {} otherwise."""
    key = (base.variant, base.sim.motor)
    if "strategy" not in overrides or key not in LAW_VERSION_MOTOR_GAINS:
        return {}
    new = parse_value("strategy", overrides["strategy"])
    if (new == "thesis") == (base.gait.strategy == "thesis"):
        return {}
    return {**thesis_gains(base.variant), **motor_gains(*key, new)}


@cache
def params_for_variant(variant: str) -> Params:
    """The thesis's parameters for one robot version on pymunk (any engine: `resolve`), built once."""
    if variant not in _VARIANT_OVERRIDES:
        raise ParamError(f"unknown robot variant {variant!r}; choose one of: {', '.join(VARIANTS)}")
    return with_overrides(Params(), {"variant": variant, **_VARIANT_OVERRIDES[variant]})


def params_for_preset(name: str, engine: str = "pymunk") -> Params:
    """The parameters of a named preset on `engine`, with that engine's defaults (`resolve`)."""
    if name not in PRESETS:
        raise ParamError(f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}")
    return resolve({**PRESETS[name], "engine": engine})
