"""The thesis's three-part walking controller as a plain object (no physics import).

Height: inverse kinematics keeps the hip at the LIPM height h_c. Forward speed:
the stance hip follows the LIPM reference x(t) of the current step, and the swing
foot follows the PTA trajectory to the foot placement p chosen by the strategy's
law (`biped.placement`). Balance: the upright posture PD's output is integrated
into the stance hip's desired angle (`posture_reset`). Joint PD on
low-pass-filtered velocity turns desired angles into motor commands (`servo`),
once per physics step.

`machine` is the state machine (`Controller`), `planner` the plan and timing of a step,
`joints` the joint targets and servo, `plan` what it measures and plans. Decisions where
the thesis is silent or can be read two ways: docs/design.md, "The walking controller".
"""

from .joints import axial_gain_scale, eased_offset
from .machine import Controller
from .plan import Observation, StepPlan
from .planner import bisect

__all__ = ["Controller", "Observation", "StepPlan", "axial_gain_scale", "bisect", "eased_offset"]
