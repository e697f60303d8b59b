"""What an agent chooses, by name (``EnvConfig.actions``).

* ``stages`` (also called ``phases``, the field's word for them): one action per green phase of
  the light's own program (its distinct green signal states, in program order). The env inserts
  the yellow and all-red of every switch and keeps the minimum and maximum green
  (:class:`~sb3_tsc.env.signals.StageTimer`). On the thesis grid these are its 2 stages; on a grid
  with left-turn phases, every one of them.
"""

from __future__ import annotations

from typing import Any, Callable

import gymnasium
import numpy as np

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


def check_actions(
    actions: dict[str, Any],
    n_stages: dict[str, int],
    live_agents: list[str],
    released: bool,
    space_of: Callable[[str], gymnasium.spaces.Space],
    known: Callable[[str], Any],
) -> dict[str, int]:
    """Each agent's requested stage index, or a one-line error for an action outside its space or
    a live agent without one.

    Parameters
    ----------
    actions:
        Agent -> action, as given to ``step``.
    n_stages:
        Agent -> its number of stages.
    live_agents:
        The agents that must act.
    released:
        True when the lights run their own programs (no action is needed).
    space_of, known:
        The env's ``action_space`` and its check of an agent's name (raises for an unknown one).
    """
    requests: dict[str, int] = {}
    for agent, action in actions.items():
        n = n_stages.get(agent)
        if n is None:
            known(agent)  # the one-line error naming the agents
        if type(action) is int or isinstance(action, np.integer):
            value = int(action)
        elif isinstance(action, np.ndarray) and action.size == 1 and np.issubdtype(action.dtype, np.integer):
            value = int(action.item())
        else:
            value = None
        if value is None or not 0 <= value < n:
            raise ConfigError(f"action {action!r} for agent '{agent}' is outside its action space {space_of(agent)}; give an integer stage index 0..{n - 1}")
        requests[agent] = value
    missing = [a for a in live_agents if a not in requests]
    if missing and not released:
        raise ConfigError(f"no action for agent(s) {', '.join(missing)}; give every live agent a stage index")
    return requests
