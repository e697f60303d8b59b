"""S2RL: an agent's observation followed by those of its neighbours (thesis 4.2)."""

from __future__ import annotations

import functools

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper


def neighbour_map(env: ParallelEnv) -> dict[str, list[str]]:
    """The ``neighbours`` mapping of ``env`` (found through any wrappers)."""
    neighbours = getattr(env, "neighbours", None)
    if neighbours is None:
        raise TypeError("the wrapped environment has no 'neighbours' mapping (agent -> list of neighbour agents)")
    return neighbours


class SharedObservations(BaseParallelWrapper):
    """Concatenate each agent's observation with its neighbours', in the env's neighbour order.

    On the grid the env lists neighbours clockwise from north, so an inner agent's 55 values are
    self, north, east, south, west (11 each); corners have 33 values and edges 44.
    """

    scheme = "s2rl"

    def __init__(self, env: ParallelEnv) -> None:
        super().__init__(env)
        self.neighbours = {a: list(n) for a, n in neighbour_map(env).items()}
        for agent in env.possible_agents:
            space = env.observation_space(agent)
            if not isinstance(space, gymnasium.spaces.Box) or len(space.shape) != 1:
                raise TypeError(f"SharedObservations needs flat Box observations; agent '{agent}' has {space}")

    def _group(self, agent: str) -> list[str]:
        return [agent, *self.neighbours[agent]]

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        spaces = [self.env.observation_space(a) for a in self._group(agent)]
        low = np.concatenate([s.low for s in spaces])
        high = np.concatenate([s.high for s in spaces])
        return gymnasium.spaces.Box(low=low, high=high, dtype=spaces[0].dtype)

    def _share(self, obs: dict) -> dict:
        # neighbours that already left the episode contribute their last observation
        self._last.update(obs)
        return {a: np.concatenate([self._last[b] for b in self._group(a)]) for a in obs}

    def reset(self, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self._last = {}
        return self._share(obs), infos

    def step(self, actions):
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        return self._share(obs), rewards, terms, truncs, infos
