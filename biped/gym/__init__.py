"""Biped Lab as a Gymnasium environment: importing this module registers `BipedLab-v0`.

`gymnasium.make("BipedLab-v0", robot=..., terrain=..., engine=...)` steps the real
simulation (`biped.engines.make_simulation`) at its control tick; `LipmPolicy` is the
walking controller acting through the same action space. Needs the `gym` extra.
Decisions: docs/design.md, "The Gymnasium environment".
"""

from __future__ import annotations

GYM_MISSING = "biped.gym needs the gym extra: pip install 'biped-lab[gym]'"

try:
    import gymnasium
except ModuleNotFoundError as error:
    if (error.name or "").split(".")[0] != "gymnasium":
        raise
    raise ModuleNotFoundError(GYM_MISSING, name="gymnasium") from None

from .env import ENV_ID, BipedLabEnv  # noqa: E402 (after the extra's check)
from .layout import EnvParams  # noqa: E402 (after the extra's check)
from .policy import LipmPolicy, RandomPolicy  # noqa: E402 (after the extra's check)

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="biped.gym.env:BipedLabEnv")

__all__ = ["ENV_ID", "GYM_MISSING", "BipedLabEnv", "EnvParams", "LipmPolicy", "RandomPolicy"]
