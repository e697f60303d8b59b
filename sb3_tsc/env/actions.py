"""What an agent chooses, by name (``EnvConfig.actions``).

* ``stages`` (also called ``phases``, the field's word for them): one action per green phase of
  the light's own program (its distinct green signal states, in program order). The env inserts
  the yellow and all-red of every switch and keeps the minimum and maximum green
  (:class:`~sb3_tsc.env.signals.StageTimer`). On the thesis grid these are its 2 stages; on a grid
  with left-turn phases, every one of them.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from sb3_tsc.errors import ConfigError

ACTIONS = ("stages",)
"""The action sets by name."""
SYNONYMS = {"phases": "stages"}
"""Other names users know an action set by."""


def action_set_name(name: str) -> str:
    """The action set ``name`` stands for; one-line error for an unknown one."""
    name = SYNONYMS.get(name, name)
    if name not in ACTIONS:
        raise ConfigError(f"unknown action set '{name}'; choose one of {', '.join([*ACTIONS, *SYNONYMS])}")
    return name


def action_space(name: str, spec: Any) -> gymnasium.spaces.Discrete:
    """The action space of light ``spec`` under action set ``name``."""
    action_set_name(name)
    return gymnasium.spaces.Discrete(spec.n_stages)
