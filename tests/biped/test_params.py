"""Parameters: thesis defaults, overrides by name, clear errors."""

import pytest

from biped.params import (
    BOX2D_SPEED_GAINS,
    ENGINE_BOUND,
    PARAM_SPECS,
    PRESETS,
    TORQUE_GAINS_POINT_FEET,
    VARIANTS,
    ParamError,
    Params,
    params_for_preset,
    params_for_variant,
    resolve,
    thesis_gains,
    travelling_values,
    with_overrides,
)


def test_thesis_defaults() -> None:
    p = Params()
    assert (p.gait.h_c, p.gait.T_step, p.gait.v_d, p.gait.x0) == (1.11, 0.4, 0.6, 0.173)
    assert p.gait.T_m == pytest.approx(0.2) and p.gait.z_fm == pytest.approx(0.222)
    g = p.gains
    assert (g.kp_hip, g.kd_hip, g.kp_knee, g.kd_knee, g.kp_ankle, g.kd_ankle) == (48.5, 0.85, 200.0, 4.0, 20.0, 1.2)
    assert (g.kp_posture, g.kd_posture, p.posture.theta_d, p.filter.a) == (1.5, 0.1, 0.1, 0.075)
    r = p.robot
    assert (r.mu, r.omega_hip, r.omega_knee, r.omega_ankle, r.tau_max) == (2.5, 4.0, 6.0, 4.0, 100.0)
    assert p.Tc == pytest.approx(0.3364, abs=1e-4)
    assert p.gait.h_c == pytest.approx(0.9 * (r.thigh_l + r.shin_l + r.foot_h), abs=0.01)  # thesis: 0.9 of the leg


def test_every_field_has_unit_symbol_and_doc() -> None:
    for spec in PARAM_SPECS.values():
        assert spec.doc and spec.symbol  # "-" where the thesis names none
        assert spec.unit or spec.choices  # a number has a unit ("-" when it has none)
        assert spec.choices or (spec.lo is not None and spec.lo <= spec.default <= spec.hi)


def test_override_by_flat_name() -> None:
    p = with_overrides(Params(), {"h_c": "1.0", "kp_hip": 40, "substeps": "5", "motor": "box2d"})
    assert p.gait.h_c == 1.0 and p.gains.kp_hip == 40.0 and p.sim.substeps == 5 and p.sim.motor == "box2d"
    assert p.get("h_c") == 1.0 and p.flat()["kp_hip"] == 40.0


@pytest.mark.parametrize(
    ("name", "value", "needle"),
    [
        ("nope", "1", "valid names"),
        ("h_c", "tall", "not a number"),
        ("h_c", "9", "between 0.5 and 1.3 m"),
        ("h_c", "nan", "out of range"),
        ("h_c", 10**400, "out of range"),
        ("substeps", "2.5", "whole number"),
        ("motor", "jet", "torque, box2d, box2d-speed"),
    ],
)
def test_bad_override_names_the_valid_choices(name: str, value: str, needle: str) -> None:
    with pytest.raises(ParamError, match=needle):
        with_overrides(Params(), {name: value})


def test_variants_and_presets() -> None:
    assert params_for_variant("point-feet").posture.theta_d == 0.3
    assert params_for_variant("feet-no-ankle-control").gains.kp_hip == 45.5
    assert params_for_preset("thesis-x0-0.25").gait.x0 == 0.25
    assert set(VARIANTS) >= {v["variant"] for v in PRESETS.values()}
    with pytest.raises(ParamError, match="point-feet"):
        params_for_variant("wheels")


def test_thesis_gains_are_each_versions_own() -> None:
    assert thesis_gains("feet-ankle-control") == {
        "kp_hip": 48.5, "kd_hip": 0.85, "kp_knee": 200.0, "kd_knee": 4.0, "kp_ankle": 20.0, "kd_ankle": 1.2,
        "kp_posture": 1.5, "kd_posture": 0.1, "a": 0.075,
    }  # fmt: skip
    assert thesis_gains("point-feet")["kp_hip"] == 100.5 and thesis_gains("feet-no-ankle-control")["kp_ankle"] == 0.0


def test_a_law_switch_brings_the_gains_that_depend_on_it() -> None:
    point = resolve({"variant": "point-feet"})
    assert point.gains.kp_knee == TORQUE_GAINS_POINT_FEET["kp_knee"]
    brought = travelling_values(point, {"strategy": "thesis"})
    thesis = thesis_gains("point-feet")
    assert brought == {name: thesis[name] for name in TORQUE_GAINS_POINT_FEET if thesis[name] != point.get(name)}
    assert with_overrides(point, {"strategy": "thesis", **brought}) == resolve({"strategy": "thesis"}, point)
    assert travelling_values(resolve({"strategy": "thesis"}, point), {"strategy": "regression"})["kp_knee"] == 88.0
    assert travelling_values(Params(), {"strategy": "thesis"}) == {}  # the final robot's gains are every law's


def test_an_engine_brings_its_step_rate_motor_and_gains() -> None:
    brought = travelling_values(Params(), {"engine": "box2d"})
    assert (brought["dt"], brought["substeps"], brought["motor"]) == (0.02, 1, "box2d-speed")
    assert all(brought[name] == value for name, value in BOX2D_SPEED_GAINS.items())
    assert set(brought) <= ENGINE_BOUND and "engine" not in brought
    assert travelling_values(Params(), {"v_d": 0.8, "kp_hip": 30.0}) == {}


def test_the_engine_bound_values_are_the_engine_its_motor_step_rate_and_gains() -> None:
    for variant in VARIANTS:
        assert {"engine", "motor", "dt", "substeps", *thesis_gains(variant)} == ENGINE_BOUND
