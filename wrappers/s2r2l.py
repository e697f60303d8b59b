"""S2R2L's weighted reward (thesis 4.3)."""

from __future__ import annotations

from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from sb3_tsc.errors import ConfigError
from sb3_tsc.wrappers.s2rl import neighbour_map

DEFAULT_SELF_WEIGHT = 2.0
"""The thesis's weight n of an agent's own reward."""


def weighted_reward(own: float, neighbours: list[float], self_weight: float) -> float:
    """``(n * own + sum(neighbours)) / (n + len(neighbours))``.

    An agent with no neighbours and ``n = 0`` has nothing to weigh and keeps its own reward.
    """
    denominator = self_weight + len(neighbours)
    if denominator == 0:
        return float(own)
    return float((self_weight * own + sum(neighbours)) / denominator)


class SharedRewards(BaseParallelWrapper):
    """Replace each agent's reward by the weighted mean of its own and its neighbours' rewards.

    Parameters
    ----------
    env:
        A ParallelEnv with a ``neighbours`` mapping (typically ``SharedObservations(env)``).
    self_weight:
        Weight n of the agent's own reward, neighbours weigh 1 each. ``n = 0`` is fully selfless;
        a very large n approaches the local reward (S2RL). Thesis default: 2.

    The local reward stays available as ``infos[agent]["local_reward"]``.
    """

    scheme = "s2r2l"

    def __init__(self, env: ParallelEnv, self_weight: float = DEFAULT_SELF_WEIGHT) -> None:
        super().__init__(env)
        if not self_weight >= 0:
            raise ConfigError(f"self_weight={self_weight} is invalid; give a non-negative weight (thesis: 2)")
        self.self_weight = float(self_weight)
        self.neighbours = {a: list(n) for a, n in neighbour_map(env).items()}

    def step(self, actions):
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        shared = {
            a: weighted_reward(rewards[a], [rewards[j] for j in self.neighbours[a] if j in rewards], self.self_weight)
            for a in rewards
        }
        for a in shared:
            info = infos.setdefault(a, {})
            info.setdefault("local_reward", rewards[a])
        return obs, shared, terms, truncs, infos
