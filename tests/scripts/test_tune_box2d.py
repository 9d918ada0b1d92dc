"""The Box2D gain search's cost, rounding and search space (scripts/tune_box2d_gains.py)."""

import math
import subprocess
import sys

import pytest
from helpers import ROOT

SCRIPT = ROOT / "scripts" / "tune_box2d_gains.py"
sys.path.insert(0, str(SCRIPT.parent))

import tune_box2d_gains as tune  # noqa: E402


def test_cost_is_the_worst_start_short_of_250_steps_or_off_v_d() -> None:
    assert tune.cost([(250, 0.5, 0.6), (250, 0.5, 0.65)], 0.6) == pytest.approx(0.05)
    assert tune.cost([(250, 0.5, 0.6), (125, 0.5, 0.6)], 0.6) == pytest.approx(6.0)
    assert tune.cost([(0, 0.0, 0.0)], 0.6) > tune.cost([(249, 0.0, 0.0)], 0.6) > tune.cost([(250, 0.0, 0.0)], 0.6)
    assert tune.cost([(250, 0.9, 0.6), (250, 1.05, 0.6)], 0.6, target_mean=1.0) == pytest.approx(0.1)


def test_candidates_are_rounded_to_two_figures_within_their_ranges() -> None:
    keys = tune.gain_names("feet-ankle-control")
    gains = tune.from_log(keys, [math.log(v) for v in (4.349, 0.0401, 14.2, 0.0137, 5.16, 0.089, 1.7, 0.0994, 0.077)])
    assert gains == {
        "kp_hip": 4.3, "kd_hip": 0.04, "kp_knee": 14.0, "kd_knee": 0.014, "kp_ankle": 5.2, "kd_ankle": 0.089,
        "a": 1.0, "kp_posture": 0.099, "kd_posture": 0.077,
    }  # fmt: skip
    assert tune.from_log(("kd_posture", "kp_hip"), [math.log(15.0), math.log(2e3)]) == {
        "kd_posture": 10.0,
        "kp_hip": 1e3,
    }


def test_the_ankle_gains_are_searched_only_where_the_ankles_are_controlled() -> None:
    assert "kp_ankle" in tune.gain_names("feet-ankle-control")
    for variant in ("point-feet", "feet-no-ankle-control"):
        assert not any("ankle" in k for k in tune.gain_names(variant))


def test_without_cma_the_search_exits_2_with_the_install_line() -> None:
    code = f"import sys; sys.modules['cma'] = None; sys.argv = ['x']; exec(open({str(SCRIPT)!r}).read())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [tune.TUNE_EXTRA]


def test_every_searched_k_p_has_its_own_margin_beside_all_together() -> None:
    final, held = tune.starts("feet-ankle-control"), tune.starts("feet-no-ankle-control")
    margins = {(scaled, scale) for _, _, _, scaled, scale in final}
    assert {(name, scale) for name in ("kp", *tune.KP_NAMES) for scale in (0.8, 1.2)} <= margins
    assert len(final) == len(set(final)) == 14
    assert [s for s in final if s[3] != "kp_ankle"] == list(held)
