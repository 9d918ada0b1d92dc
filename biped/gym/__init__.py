"""Biped Lab as a Gymnasium environment: importing this module registers `BipedLab-v0`.

`gymnasium.make("BipedLab-v0", robot=..., terrain=..., engine=...)` steps the real
simulation (`biped.engines.make_simulation`) at its control tick; `LipmPolicy` is the
walking controller acting through the same action space. Needs the `gym` extra.
Decisions: docs/design.md, "The Gymnasium environment".
"""

from __future__ import annotations

from ..extras import require

gymnasium = require("gymnasium", "gym", "biped.gym")

from .env import ENV_ID, BipedLabEnv  # noqa: E402 (after the extra's check)
from .layout import EnvParams  # noqa: E402 (after the extra's check)
from .policy import LipmPolicy, RandomPolicy  # noqa: E402 (after the extra's check)

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="biped.gym.env:BipedLabEnv")

__all__ = ["ENV_ID", "BipedLabEnv", "EnvParams", "LipmPolicy", "RandomPolicy"]
