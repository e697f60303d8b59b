"""Reward scaling for the learners (a tuning knob; the thesis uses unscaled rewards)."""

from __future__ import annotations

from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper


class ScaledRewards(BaseParallelWrapper):
    """Multiply every reward by ``scale``.

    Parameters
    ----------
    env:
        Any ParallelEnv.
    scale:
        Factor applied to each agent's reward.
    """

    def __init__(self, env: ParallelEnv, scale: float) -> None:
        super().__init__(env)
        self.scale = float(scale)

    def step(self, actions):
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        return obs, {a: r * self.scale for a, r in rewards.items()}, terms, truncs, infos
