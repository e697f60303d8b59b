"""Acting: the epsilon-greedy rule (the one place it is written) and greedy actions of a shared network.

Every way a learner acts goes through :func:`epsilon_greedy`: SB3's ``learn`` (through
:meth:`PrioritizedDQN.predict <sb3_tsc.learners.dqn.PrioritizedDQN.predict>`) and the lockstep
runner (through :class:`~sb3_tsc.learners.batched.BatchedGreedy`). One draw of numpy's global
generator decides for a whole batch, as SB3's ``DQN.predict`` does; the random actions come from
the action space's own generator, so a seeded learner explores reproducibly.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces


def epsilon_greedy(greedy_actions: np.ndarray, exploration_rate: float, action_space: spaces.Space) -> np.ndarray:
    """``greedy_actions`` (a batch), or with probability ``exploration_rate`` uniformly random ones.

    Parameters
    ----------
    greedy_actions:
        The greedy action of each observation of the batch.
    exploration_rate:
        epsilon.
    action_space:
        Where random actions are drawn from.
    """
    if np.random.rand() < exploration_rate:
        return np.array([action_space.sample() for _ in range(len(greedy_actions))])
    return greedy_actions


class SharedGreedy:
    """Greedy stage requests of several agents that share one learner (dropout off).

    Parameters
    ----------
    learner:
        The shared learner (anything with ``q_values``).
    agents:
        Agent ids, in the order their observations are stacked.
    """

    def __init__(self, learner: Any, agents: list[str]) -> None:
        self.learner = learner
        self.agents = list(agents)

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        q = self.learner.q_values(np.stack([observations[a] for a in self.agents]))
        return {a: int(q[k].argmax()) for k, a in enumerate(self.agents)}
