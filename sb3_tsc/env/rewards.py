"""What an agent is rewarded for, chosen by name (``EnvConfig.reward``).

Each reward is built once for an env (``make_reward(name, env)``), started at every reset, and
gives every live agent its reward after each control step, from the env's reading:

* ``thesis`` (thesis 4.1.2): ``W_{t-1} - W_t``, the drop of the waiting accumulated inside the
  agent's detection zone by the vehicles there (:class:`~sb3_tsc.env.zones.ZoneWaiting`): more
  reward means less waiting, and clearing a queue is rewarded.
* ``queue``: minus the halting vehicles (below 0.1 m/s) in the zones of the agent's incoming lanes.
* ``waiting``: minus ``W_t``, the waiting the vehicles in its zone have accumulated there (s).
* ``pressure``: minus the absolute difference between the vehicles on its incoming edges and those
  on its outgoing edges (the sensed part of each), as Max Pressure reads them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_tsc.errors import ConfigError


class Reward:
    """Base of the rewards.

    Parameters
    ----------
    env:
        The env (its lights and probe are read once here).
    """

    name = ""

    def __init__(self, env: Any) -> None:
        self.index = env.probe.index

    def reset(self, env: Any) -> None:
        """Start an episode (after the env's first reading)."""

    def rewards(self, env: Any) -> dict[str, float]:
        """Every live agent's reward for the step just read."""
        raise NotImplementedError


class ThesisReward(Reward):
    """The drop of the waiting accumulated in the agent's zone (thesis 4.1.2)."""

    name = "thesis"

    def reset(self, env: Any) -> None:
        self.previous = dict(env.zones.wait_s)

    def rewards(self, env: Any) -> dict[str, float]:
        now = env.zones.wait_s
        out = {a: float(self.previous[a] - now[a]) for a in env.agents}
        self.previous = dict(now)
        return out


class QueueReward(Reward):
    """Minus the halting vehicles on the agent's incoming lanes."""

    name = "queue"

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.lanes = {a: np.array([self.index[lane] for lane in s.incoming_lanes]) for a, s in env.lights.items()}

    def rewards(self, env: Any) -> dict[str, float]:
        halting = env.snapshot.lane_halting
        return {a: -float(halting[self.lanes[a]].sum()) for a in env.agents}


class WaitingReward(Reward):
    """Minus the waiting accumulated in the agent's zone."""

    name = "waiting"

    def rewards(self, env: Any) -> dict[str, float]:
        return {a: -float(env.zones.wait_s[a]) for a in env.agents}


class PressureReward(Reward):
    """Minus the absolute pressure: vehicles on the incoming edges minus those on the outgoing ones."""

    name = "pressure"

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.sides = {
            a: (np.array([self.index[ln] for e in s.incoming_edges for ln in s.edge_lanes[e]]), np.array([self.index[ln] for e in s.outgoing_edges for ln in s.edge_lanes[e]]))
            for a, s in env.lights.items()
        }

    def rewards(self, env: Any) -> dict[str, float]:
        count = env.snapshot.lane_count
        return {a: -abs(float(count[ins].sum() - count[outs].sum())) for a, (ins, outs) in ((a, self.sides[a]) for a in env.agents)}


REWARDS: dict[str, type[Reward]] = {cls.name: cls for cls in (ThesisReward, QueueReward, WaitingReward, PressureReward)}
"""The rewards by name."""


def check_reward(name: str) -> None:
    """One-line error for an unknown reward name."""
    if name not in REWARDS:
        raise ConfigError(f"unknown reward '{name}'; choose one of {', '.join(REWARDS)}")


def make_reward(name: str, env: Any) -> Reward:
    """The reward ``name`` built for ``env``."""
    check_reward(name)
    return REWARDS[name](env)
