"""Rewards multiplied by a constant, as the learners see them (``TrainConfig.reward_scale``)."""

from __future__ import annotations

from typing import Any

from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper


class ScaledRewards(BaseParallelWrapper):
    """Every reward times ``scale``; observations, terminations and infos pass through unchanged.

    A parallel wrapper on purpose: SuperSuit's ``reward_lambda_v0`` steps a parallel env through
    PettingZoo's AEC conversion and back, one agent at a time, which cost about 7 % of a training
    env's wall time on the 16-light grid for the same result (the same products, in the same order).

    Parameters
    ----------
    env:
        Any ParallelEnv.
    scale:
        The factor (finite; 1 leaves the rewards as they are).
    """

    def __init__(self, env: ParallelEnv, scale: float) -> None:
        super().__init__(env)
        self.scale = float(scale)

    def step(self, actions: dict[str, Any]):
        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        return obs, {a: r * self.scale for a, r in rewards.items()}, terminations, truncations, infos
