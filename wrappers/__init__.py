"""Communication schemes as PettingZoo ``ParallelEnv`` wrappers (thesis chapter 4).

* IDQL: each agent sees its own observation and reward (:class:`LocalScheme`, no change).
* S2RL: each agent's observation is followed by its neighbours' (:class:`SharedObservations`).
* S2R2L: S2RL's observation and the weighted reward
  ``(n r_i + sum_j r_j) / (n + |J(i)|)`` (:class:`SharedRewards` on top of ``SharedObservations``).

The wrappers need only the wrapped env's ``neighbours`` mapping (agent -> ordered neighbour
list), so they compose with each other, with SuperSuit and with any ParallelEnv that has one.
:class:`ScaledRewards` multiplies every reward by a constant (the training stack's reward scale).

The folder ``wrappers/`` is installed as the subpackage ``sb3_tsc.wrappers`` (see
``pyproject.toml``), so it cannot clash with another top-level package called ``wrappers``.
"""

from __future__ import annotations

from pettingzoo import ParallelEnv

from sb3_tsc.errors import ConfigError
from sb3_tsc.wrappers.idql import LocalScheme
from sb3_tsc.wrappers.reward_scale import ScaledRewards
from sb3_tsc.wrappers.s2r2l import DEFAULT_SELF_WEIGHT, SharedRewards, weighted_reward
from sb3_tsc.wrappers.s2rl import SharedObservations

SCHEMES = ("idql", "s2rl", "s2r2l")


def apply_scheme(env: ParallelEnv, scheme: str, self_weight: float = DEFAULT_SELF_WEIGHT) -> ParallelEnv:
    """Wrap ``env`` for a communication scheme.

    Parameters
    ----------
    env:
        A ParallelEnv with a ``neighbours`` mapping.
    scheme:
        ``"idql"``, ``"s2rl"`` or ``"s2r2l"``.
    self_weight:
        S2R2L's weight n of the agent's own reward (thesis: 2). Ignored by the other schemes.
    """
    if scheme == "idql":
        return LocalScheme(env)
    if scheme == "s2rl":
        return SharedObservations(env)
    if scheme == "s2r2l":
        return SharedRewards(SharedObservations(env), self_weight=self_weight)
    raise ConfigError(f"unknown scheme '{scheme}'; choose one of {', '.join(SCHEMES)}")


__all__ = ["SCHEMES", "DEFAULT_SELF_WEIGHT", "apply_scheme", "LocalScheme", "ScaledRewards", "SharedObservations", "SharedRewards", "weighted_reward"]
