"""The parameters' schema: frozen dataclasses in SI units, one field per flat name.

Each field is one `_p(default, unit, symbol, lo, hi, doc, applies)` (or `_choice`) call: its
documentation, read through `PARAM_SPECS`. A trailing comment adds only what the call does
not say (a thesis table, a reading). Defaults are the thesis's final robot's (tables "System
and Model Parameters", "Robot structure parameters" and its gain table). Names are unique
across the groups, so any value is read (`Params.get`) and replaced (`with_overrides`) by it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Literal

from ..lipm import time_constant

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

    torso_l: float = _p(0.29, "m", "-", 0.05, 1.0, "torso width (along x)", "reset")
    torso_h: float = _p(0.29, "m", "-", 0.05, 1.0, "torso height", "reset")
    torso_m: float = _p(0.42, "kg", "-", 0.01, 10.0, "torso mass", "reset")
    thigh_l: float = _p(0.57, "m", "L", 0.1, 1.5, "thigh length", "reset")
    thigh_w: float = _p(0.09, "m", "-", 0.01, 0.3, "thigh width", "reset")
    thigh_m: float = _p(0.05, "kg", "-", 0.001, 5.0, "thigh mass", "reset")
    shin_l: float = _p(0.57, "m", "L", 0.1, 1.5, "shin length", "reset")
    shin_w: float = _p(0.07, "m", "-", 0.01, 0.3, "shin width", "reset")
    shin_m: float = _p(0.04, "kg", "-", 0.001, 5.0, "shin mass", "reset")
    foot_l: float = _p(0.38, "m", "-", 0.05, 1.0, "foot length (along x)", "reset")
    foot_h: float = _p(0.10, "m", "h_f", 0.01, 0.3, "foot height: the ankle sits on top", "reset")
    foot_m: float = _p(0.038, "kg", "-", 0.001, 5.0, "foot mass", "reset")
    mu: float = _p(2.5, "-", "mu", 0.0, 10.0, "ground friction coefficient", "reset")
    # thesis table "Robot structure parameters"; pymunk gives the contact mu itself
    mu_part: float = _p(
        0.1, "-", "-", 0.0, 10.0, "robot parts' friction coefficient (box2d mixes sqrt(mu mu_part))", "reset"
    )
    omega_hip: float = _p(4.0, "rad/s", "omega_hip", 0.1, 50.0, "hip motor speed (box2d motor)")
    omega_knee: float = _p(6.0, "rad/s", "omega_knee", 0.1, 50.0, "knee motor speed (box2d motor)")
    omega_ankle: float = _p(4.0, "rad/s", "omega_ankle", 0.1, 50.0, "ankle motor speed (box2d motor)")
    tau_max: float = _p(100.0, "N m", "tau", 0.1, 1000.0, "joint torque limit")
    # the ankle's angle to the shin
    xi_fixed: float = _p(0.71, "rad", "xi", -1.5, 1.5, "ankle angle held by feet-no-ankle-control", "reset")
    # 0.5: over the foot's centre; the thesis does not say
    ankle_at: float = _p(
        0.5, "-", "-", 0.0, 1.0, "the ankle's place along the foot, a share of its length from the heel", "reset"
    )
    g: float = _p(9.81, "m/s^2", "g", 0.1, 30.0, "gravity", "reset")


@dataclass(frozen=True)
class GaitParams:
    """LIPM gait (thesis table "Model Parameters") and initial state."""

    h_c: float = _p(1.11, "m", "h_c", 0.5, 1.3, "constant LIPM height of the hip (CoM)", "step")
    T_step: float = _p(0.4, "s", "T_step", 0.15, 1.0, "duration of one step", "step")
    v_d: float = _p(
        0.6,
        "m/s",
        "v_d",
        -1.5,
        1.5,
        "desired forward speed: mean speed, or touchdown speed under strategy=thesis",
        "step",
    )
    x0: float = _p(0.173, "m", "x(0)", -0.4, 0.4, "initial hip (LIPM point) ahead of the stance foot", "reset")
    xdot0: float = _p(0.0, "m/s", "xdot(0)", -2.0, 2.0, "initial CoM velocity", "reset")
    strategy: str = _choice(
        "regression", STRATEGIES, "p", "foot-placement law (biped.placement); thesis: v_d is touchdown speed", "step"
    )
    k_raibert: float = _p(0.03, "s", "k", 0.0, 0.5, "speed gain k of the raibert law", "step")
    # memory of about 1 / (1 - lambda) steps
    rls_forgetting: float = _p(0.9, "-", "lambda", 0.5, 1.0, "RLS forgetting factor of the regression law", "step")
    p_max: float = _p(0.4, "m", "p_max", 0.05, 1.0, "largest |p| a law may command (not thesis)", "step")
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
    """Joint PD gains and the posture PD's gains (thesis final robot)."""

    kp_hip: float = _p(48.5, "N m/rad", "K_p hip", 0.0, 1000.0, "hip stiffness")
    kd_hip: float = _p(0.85, "N m s/rad", "K_d hip", 0.0, 50.0, "hip damping")
    kp_knee: float = _p(200.0, "N m/rad", "K_p knee", 0.0, 1000.0, "knee stiffness")
    kd_knee: float = _p(4.0, "N m s/rad", "K_d knee", 0.0, 50.0, "knee damping")
    kp_ankle: float = _p(20.0, "N m/rad", "K_p ankle", 0.0, 1000.0, "ankle stiffness")
    kd_ankle: float = _p(1.2, "N m s/rad", "K_d ankle", 0.0, 50.0, "ankle damping")
    kp_posture: float = _p(1.5, "1/s", "K_p posture", 0.0, 50.0, "torso-angle gain")
    kd_posture: float = _p(0.1, "-", "K_d posture", 0.0, 10.0, "torso-rate gain")


@dataclass(frozen=True)
class PostureParams:
    """The posture controller's target lean and what becomes of its integral at a leg exchange."""

    theta_d: float = _p(0.1, "rad", "theta_d", -0.5, 0.5, "desired forward torso lean")
    posture_reset: str = _choice(
        "auto",
        POSTURE_RESETS,
        "q_hip",
        "posture integral: restarted at each leg exchange, or never (one running integral, thesis l. 503);"
        " auto: never for strategy=thesis",
        "step",
    )


@dataclass(frozen=True)
class FilterParams:
    """The joint servo's low-pass filter on the joint and torso rates (`pd.low_pass`)."""

    a: float = _p(0.075, "-", "a", 0.001, 1.0, "low-pass filter weight per servo step")


@dataclass(frozen=True)
class SimParams:
    """Physics and control time steps and the motor model."""

    dt: float = _p(0.001, "s", "dt", 1e-4, 0.02, "physics (and joint servo) time step", "reset")
    substeps: int = _p(10, "-", "-", 1, 50, "physics steps per control tick", "reset")
    iterations: int = _p(10, "-", "-", 1, 100, "pymunk solver iterations (box2d: Gym's 180 and 60)", "reset")
    motor: str = _choice(
        "torque", MOTORS, "-", "joint motor: PD torque, or BipedalWalker's torque-cap (box2d) or speed motor", "reset"
    )
    engine: str = _choice("pymunk", ENGINES, "-", "physics engine: pymunk, or box2d (the thesis's)", "reset")
    init_noise: float = _p(0.0, "m/s", "-", 0.0, 0.5, "std. dev. of seeded noise on xdot(0)", "reset")

    @property
    def control_dt(self) -> float:
        """Control tick (s): `substeps` physics steps."""
        return self.dt * self.substeps


@dataclass(frozen=True)
class GroundParams:
    """The ground (`biped.terrain`): its kind (`terrain`) and the numbers of each kind, built at reset."""

    terrain: str = _choice("flat", TERRAINS, "-", "ground: flat, slope, stairs or rough (after a flat run-up)", "reset")
    slope_deg: float = _p(5.0, "deg", "atan(k)", -20.0, 20.0, "slope angle, uphill positive", "reset")
    stair_rise: float = _p(0.04, "m", "-", -0.1, 0.1, "stair riser height, negative for down", "reset")
    stair_run: float = _p(0.45, "m", "-", 0.2, 1.0, "stair tread length", "reset")
    rough_amp: float = _p(0.02, "m", "-", 0.0, 0.1, "rough ground: largest height either way", "reset")
    rough_seed: int = _p(1, "-", "-", 0, 1000, "rough ground: random seed of the profile", "reset")
    rough_spacing: float = _p(0.4, "m", "-", 0.1, 2.0, "rough ground: distance between heights", "reset")
    run_up: float = _p(2.0, "m", "-", 0.5, 20.0, "flat ground before the terrain starts", "reset")


@dataclass(frozen=True)
class Params:
    """All parameters of one run."""

    robot: RobotParams = RobotParams()
    gait: GaitParams = GaitParams()
    gains: GainParams = GainParams()
    posture: PostureParams = PostureParams()
    filter: FilterParams = FilterParams()
    sim: SimParams = SimParams()
    ground: GroundParams = GroundParams()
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


_GROUPS: dict[str, type] = {
    "robot": RobotParams,
    "gait": GaitParams,
    "gains": GainParams,
    "posture": PostureParams,
    "filter": FilterParams,
    "sim": SimParams,
    "ground": GroundParams,
}


@dataclass(frozen=True)
class ParamSpec:
    """What is known of one parameter: where it lives, its unit, symbol, range and doc."""

    name: str
    group: str  # a field of Params holding a group (`_GROUPS`), or "" (top level)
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
    for group, cls in _GROUPS.items():
        for f in fields(cls):
            specs[f.name] = _spec(group, f)
    for f in fields(Params):
        if f.name not in _GROUPS:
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
